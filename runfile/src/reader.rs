//! Reading a run file back, a cut or damaged one too.

use super::error::McapLogError;
use super::records::*;
use std::{
    collections::{BTreeMap, HashMap},
    fs::File,
    io::{self, BufReader, Read, Seek, SeekFrom},
    path::{Path, PathBuf},
};

use mcap::{
    records::Record,
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Everything a run file holds, as read by [`read_run`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    /// The `run` metadata.
    pub meta: RunMeta,
    /// Every metadata record by name (`run` included, raw); a later record of the same name
    /// replaces an earlier one.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The committed units, in file order.
    pub units: Vec<UnitRecord>,
    /// The ensemble series, sorted by (point, observable).
    pub ensembles: Vec<EnsembleSeries>,
    /// The traces, in file order.
    pub traces: Vec<TraceRecord>,
    /// The trace axes, one per trace channel, in file order.
    pub trace_axes: Vec<TraceAxis>,
    /// Per-step records and blobs, in file order.
    pub records: Vec<RecordMessage>,
    /// The exact sums (empty for a file cut short before the run's end).
    pub sums: Vec<SumsRecord>,
    /// The committed units' exact sums, in file order.
    pub unit_sums: Vec<UnitSumsRecord>,
    /// Checkpoints of realizations in progress, in file order.
    pub checkpoints: Vec<crate::records::CheckpointRecord>,
    /// Progress of units not yet committed, in file order.
    pub unit_progress: Vec<crate::records::UnitProgress>,
    /// Workers that stalled or died, in file order.
    pub worker_events: Vec<WorkerEvent>,
    /// Where each point of a `--target-sem` run stopped (empty for other runs, and for a
    /// target run cut short before its end).
    pub target: Vec<TargetRecord>,
    /// Whether the file was finished (data end, summary and end magic all present); false for
    /// a file cut short, of which everything up to the last whole chunk was read.
    pub complete: bool,
}

impl RunFile {
    /// The document `python -m granular --json` prints and `granular inspect --json` extends
    /// (see [`RunDocument`]).
    pub fn inspect_json(&self) -> RunDocument {
        RunDocument {
            config: self.meta.config.clone(),
            points: self
                .ensembles
                .iter()
                .map(|s| SeriesDocument {
                    axis: s.rows.iter().map(|r| finite(r.axis)).collect(),
                    axis_name: s.axis_name.clone(),
                    label: s.label.clone(),
                    mean: s.rows.iter().map(|r| finite(r.mean)).collect(),
                    n: s.rows.iter().map(|r| r.n).collect(),
                    observable: s.observable.clone(),
                    point: s.point,
                    sem: s.rows.iter().map(|r| finite(r.sem)).collect(),
                })
                .collect(),
        }
    }
}

/// The JSON document `python -m granular --json` prints (and `granular inspect --json`
/// shares): `{"config": …, "points": [{"axis", "axis_name", "label", "mean", "n",
/// "observable", "point", "sem"}]}`. Fields are declared in alphabetical order, the order
/// the document has always had (it was a sorted JSON map), so the output stays
/// byte-identical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunDocument {
    /// The run's validated config (the `run` metadata's `config`).
    pub config: Value,
    /// One entry per ensemble series, sorted by (point, observable).
    pub points: Vec<SeriesDocument>,
}

/// One ensemble series of a [`RunDocument`]: the bins in written order; a non-finite float is
/// `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeriesDocument {
    /// The bin positions.
    pub axis: Vec<Option<f64>>,
    /// The axis' name: `t`, `theta` or `tap`.
    pub axis_name: String,
    /// The point's label.
    pub label: String,
    /// The ensemble mean per bin (in the observable's physical unit).
    pub mean: Vec<Option<f64>>,
    /// Realizations that contributed, per bin.
    pub n: Vec<u64>,
    /// The observable's name.
    pub observable: String,
    /// The parameter point.
    pub point: u32,
    /// The standard error of the mean per bin.
    pub sem: Vec<Option<f64>>,
}

/// What a channel is, from its topic and metadata.
enum ChannelKind {
    Units,
    Sums,
    UnitSums,
    Checkpoint,
    UnitProgress,
    Workers,
    Target,
    Record { point: u32, kind: String },
    Trace { point: u32 },
    Ensemble { series: usize, axis_name: String },
    Other,
}

struct Scan {
    path: PathBuf,
    channels: HashMap<u16, ChannelKind>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    units: Vec<UnitRecord>,
    ensembles: Vec<EnsembleSeries>,
    traces: Vec<TraceRecord>,
    trace_axes: Vec<TraceAxis>,
    records: Vec<RecordMessage>,
    sums: Vec<SumsRecord>,
    unit_sums: Vec<UnitSumsRecord>,
    checkpoints: Vec<crate::records::CheckpointRecord>,
    unit_progress: Vec<crate::records::UnitProgress>,
    worker_events: Vec<WorkerEvent>,
    target: Vec<TargetRecord>,
    data_end: bool,
}

impl Scan {
    fn malformed(&self, what: impl Into<String>) -> McapLogError {
        McapLogError::Malformed {
            path: self.path.clone(),
            what: what.into(),
        }
    }

    fn md_point(&self, md: &BTreeMap<String, String>, topic: &str) -> Result<u32, McapLogError> {
        md.get("point")
            .and_then(|p| p.parse().ok())
            .ok_or_else(|| self.malformed(format!("channel {topic} lacks a numeric `point`")))
    }

    fn md_str(
        &self,
        md: &BTreeMap<String, String>,
        k: &str,
        topic: &str,
    ) -> Result<String, McapLogError> {
        md.get(k)
            .cloned()
            .ok_or_else(|| self.malformed(format!("channel {topic} lacks `{k}`")))
    }

    fn record(&mut self, rec: Record<'_>) -> Result<(), McapLogError> {
        if self.data_end {
            // The summary section repeats schemas and channels: nothing new in it.
            return Ok(());
        }
        match rec {
            Record::DataEnd(_) => self.data_end = true,
            Record::Metadata(m) => {
                self.metadata.insert(m.name, m.metadata);
            }
            Record::Channel(c) => {
                let md = &c.metadata;
                let kind = if c.topic == UNITS_TOPIC {
                    ChannelKind::Units
                } else if c.topic == SUMS_TOPIC {
                    ChannelKind::Sums
                } else if c.topic == UNIT_SUMS_TOPIC {
                    ChannelKind::UnitSums
                } else if c.topic == CHECKPOINT_TOPIC {
                    ChannelKind::Checkpoint
                } else if c.topic == UNIT_PROGRESS_TOPIC {
                    ChannelKind::UnitProgress
                } else if c.topic == WORKERS_TOPIC {
                    ChannelKind::Workers
                } else if c.topic == TARGET_TOPIC {
                    ChannelKind::Target
                } else if let Some(kind) = md.get("record_kind") {
                    ChannelKind::Record {
                        point: self.md_point(md, &c.topic)?,
                        kind: kind.clone(),
                    }
                } else if c.topic.starts_with("/trace/") {
                    let point = self.md_point(md, &c.topic)?;
                    let axis_json = self.md_str(md, "axis", &c.topic)?;
                    let axis: Vec<Value> = serde_json::from_str(&axis_json)
                        .map_err(|e| self.malformed(format!("channel {} axis: {e}", c.topic)))?;
                    let axis = axis
                        .iter()
                        .map(|v| jf_from(Some(v)))
                        .collect::<Option<Vec<f64>>>()
                        .ok_or_else(|| self.malformed(format!("channel {} axis", c.topic)))?;
                    self.trace_axes.push(TraceAxis {
                        point,
                        label: self.md_str(md, "label", &c.topic)?,
                        axis_name: self.md_str(md, "axis_name", &c.topic)?,
                        axis,
                    });
                    ChannelKind::Trace { point }
                } else if c.topic.starts_with("/ensemble/") {
                    let s = EnsembleSeries {
                        point: self.md_point(md, &c.topic)?,
                        label: self.md_str(md, "label", &c.topic)?,
                        observable: self.md_str(md, "observable", &c.topic)?,
                        axis_name: self.md_str(md, "axis_name", &c.topic)?,
                        rows: Vec::new(),
                    };
                    let axis_name = s.axis_name.clone();
                    self.ensembles.push(s);
                    ChannelKind::Ensemble {
                        series: self.ensembles.len() - 1,
                        axis_name,
                    }
                } else {
                    ChannelKind::Other
                };
                self.channels.insert(c.id, kind);
            }
            Record::Message { header, data } => {
                let id = header.channel_id;
                match self.channels.get(&id) {
                    None => return Err(self.malformed(format!("message on unknown channel {id}"))),
                    Some(ChannelKind::Other) => {}
                    Some(ChannelKind::Record { point, kind }) => {
                        let (point, kind) = (*point, kind.clone());
                        let value: Value = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("{kind} record: {e}")))?;
                        self.records.push(RecordMessage {
                            point,
                            kind,
                            log_time: header.log_time,
                            value,
                        });
                    }
                    Some(ChannelKind::Sums) => {
                        let v: SumsRecord = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("sums message: {e}")))?;
                        self.sums.push(v);
                    }
                    Some(ChannelKind::UnitSums) => {
                        let v: UnitSumsRecord = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("unit sums message: {e}")))?;
                        self.unit_sums.push(v);
                    }
                    Some(ChannelKind::Checkpoint) => {
                        let v = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("checkpoint message: {e}")))?;
                        self.checkpoints.push(v);
                    }
                    Some(ChannelKind::UnitProgress) => {
                        let v = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("unit progress message: {e}")))?;
                        self.unit_progress.push(v);
                    }
                    Some(ChannelKind::Workers) => {
                        let v = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("worker event message: {e}")))?;
                        self.worker_events.push(v);
                    }
                    Some(ChannelKind::Target) => {
                        let v = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("target message: {e}")))?;
                        self.target.push(v);
                    }
                    Some(ChannelKind::Units) => {
                        let u: UnitRecord = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("unit message: {e}")))?;
                        self.units.push(u);
                    }
                    Some(&ChannelKind::Trace { point }) => {
                        let v: Value = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("trace message: {e}")))?;
                        let realization = v.get("realization").and_then(Value::as_u64);
                        let values = v.get("values").and_then(Value::as_array).and_then(|a| {
                            a.iter()
                                .map(|x| jf_from(Some(x)))
                                .collect::<Option<Vec<f64>>>()
                        });
                        match (realization, values) {
                            (Some(realization), Some(values)) => self.traces.push(TraceRecord {
                                point,
                                realization,
                                values,
                            }),
                            _ => return Err(self.malformed("trace message lacks fields")),
                        }
                    }
                    Some(ChannelKind::Ensemble { series, axis_name }) => {
                        let series = *series;
                        let v: Value = serde_json::from_slice(&data)
                            .map_err(|e| self.malformed(format!("ensemble message: {e}")))?;
                        let row = (|| {
                            Some(EnsembleRow {
                                axis: jf_from(v.get(axis_name.as_str()))?,
                                mean: jf_from(v.get("mean"))?,
                                sem: jf_from(v.get("sem"))?,
                                n: v.get("n")?.as_u64()?,
                            })
                        })()
                        .ok_or_else(|| self.malformed("ensemble message lacks fields"))?;
                        self.ensembles[series].rows.push(row);
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Whether the file ends with the MCAP magic (as a finished file does).
fn ends_with_magic(path: &Path) -> io::Result<bool> {
    let mut f = File::open(path)?;
    let len = f.metadata()?.len();
    if len < 16 {
        return Ok(false);
    }
    f.seek(SeekFrom::End(-8))?;
    let mut tail = [0u8; 8];
    f.read_exact(&mut tail)?;
    Ok(&tail == MAGIC)
}

/// Reads a run file: finished, or cut short by a kill (then everything up to the last whole
/// chunk, and [`RunFile::complete`] is false). The file is scanned linearly, in bounded memory
/// (the largest chunk), without the summary. An unreadable record in a file that ends with the
/// end magic is corruption, not truncation, and is an error.
pub fn read_run(path: &Path) -> Result<RunFile, McapLogError> {
    let io_err = |source: io::Error| McapLogError::Io {
        path: path.to_owned(),
        source,
    };
    let file = File::open(path).map_err(io_err)?;
    let len = file.metadata().map_err(io_err)?.len();
    let mut input = BufReader::new(file);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            // A chunk's decompressed length may exceed the file's length (zstd): bound records
            // by the larger of the file size and 256 MiB (chunks are written at ≤ 256 KiB).
            .with_record_length_limit(usize::try_from(len).unwrap_or(usize::MAX).max(256 << 20)),
    );
    let mut scan = Scan {
        path: path.to_owned(),
        channels: HashMap::new(),
        metadata: BTreeMap::new(),
        units: Vec::new(),
        ensembles: Vec::new(),
        traces: Vec::new(),
        trace_axes: Vec::new(),
        records: Vec::new(),
        sums: Vec::new(),
        unit_sums: Vec::new(),
        checkpoints: Vec::new(),
        unit_progress: Vec::new(),
        worker_events: Vec::new(),
        target: Vec::new(),
        data_end: false,
    };
    let mut cut_short: Option<mcap::McapError> = None;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = input.read(reader.insert(need)).map_err(io_err)?;
                reader.notify_read(n);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(rec) => scan.record(rec)?,
                    Err(e) => {
                        cut_short = Some(e);
                        break;
                    }
                }
            }
            Err(e) => {
                cut_short = Some(e);
                break;
            }
        }
    }
    if let Some(source) = &cut_short {
        // A file cut short does not end with the magic; one that does is damaged inside.
        if ends_with_magic(path).map_err(io_err)? {
            return Err(McapLogError::Damaged {
                path: path.to_owned(),
                what: match source {
                    mcap::McapError::Io(e) => e.to_string(),
                    e => e.to_string(),
                },
            });
        }
    }
    let run_fields = scan
        .metadata
        .get(RUN_METADATA)
        .ok_or_else(|| McapLogError::NotARun(path.to_owned()))?;
    let meta = RunMeta::from_fields(run_fields).map_err(|what| scan.malformed(what))?;
    let mut ensembles = scan.ensembles;
    ensembles.sort_by(|a, b| (a.point, &a.observable).cmp(&(b.point, &b.observable)));
    Ok(RunFile {
        meta,
        metadata: scan.metadata,
        units: scan.units,
        ensembles,
        traces: scan.traces,
        trace_axes: scan.trace_axes,
        records: scan.records,
        sums: scan.sums,
        unit_sums: scan.unit_sums,
        checkpoints: scan.checkpoints,
        unit_progress: scan.unit_progress,
        worker_events: scan.worker_events,
        target: scan.target,
        complete: cut_short.is_none() && scan.data_end,
    })
}
