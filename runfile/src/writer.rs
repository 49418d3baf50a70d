//! Writing a run file while the run goes.

use super::error::McapLogError;
use super::reader::RunFile;
use super::records::*;
use super::schema::message_schema;
use std::{
    collections::{BTreeMap, HashMap},
    fs::File,
    io::{self, BufWriter},
    path::{Path, PathBuf},
};

use mcap::{
    WriteOptions, Writer,
    records::{MessageHeader, Metadata},
};
use schemars::JsonSchema;

/// Target uncompressed chunk size in bytes. Units end their chunk early anyway.
const CHUNK_SIZE: u64 = 256 * 1024;

/// The trace channel of a point, as last used.
struct TraceChannel {
    label: String,
    axis_name: String,
    axis_bits: Vec<u64>,
    id: u16,
}

/// Writes one run file. Create it with [`RunWriter::create`], end it with
/// [`RunWriter::finish`]; dropped unfinished, it still writes the summary (best effort).
pub struct RunWriter {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    units_channel: u16,
    trace_schema: u16,
    ensemble_schemas: HashMap<String, u16>,
    trace_channels: HashMap<u32, TraceChannel>,
    ensemble_channels: HashMap<(u32, String, String, String), u16>,
    record_channels: HashMap<String, u16>,
    /// Per (point, observable): its unit and long name ([`Self::write_observables`]), put on
    /// its ensemble channel and on the point's step channel.
    attributes: HashMap<(u32, String), (String, String)>,
    /// Channels of one fixed topic each (`/sums`, `/unit_sums`, `/checkpoint`,
    /// `/unit_progress`), by topic, created on first use.
    fixed_channels: HashMap<&'static str, u16>,
    sequences: HashMap<u16, u32>,
}

impl RunWriter {
    /// Writes the header, the schemas, the units channel and the `run` record into `file`
    /// and flushes them; returns the writer, the units channel and the trace schema.
    fn start(
        path: &Path,
        file: File,
        run: &RunMeta,
    ) -> Result<(Writer<BufWriter<File>>, u16, u16), McapLogError> {
        let mcap_err = |source: mcap::McapError| McapLogError::Mcap {
            path: path.to_owned(),
            source,
        };
        let opts = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE))
            .compression_threads(0);
        let mut writer = opts.create(BufWriter::new(file)).map_err(mcap_err)?;
        let units_schema = writer
            .add_schema(
                "granular.Unit",
                "jsonschema",
                &serde_json::to_vec(&message_schema::<UnitRecord>())?,
            )
            .map_err(mcap_err)?;
        let trace_schema = writer
            .add_schema(
                "granular.Trace",
                "jsonschema",
                &serde_json::to_vec(&message_schema::<TraceMessage>())?,
            )
            .map_err(mcap_err)?;
        let units_channel = writer
            .add_channel(units_schema, UNITS_TOPIC, "json", &BTreeMap::new())
            .map_err(mcap_err)?;
        let fields = run.to_fields()?;
        writer
            .write_metadata(&Metadata {
                name: RUN_METADATA.into(),
                metadata: fields,
            })
            .map_err(mcap_err)?;
        writer.flush().map_err(mcap_err)?;
        Ok((writer, units_channel, trace_schema))
    }

    /// Creates the run file at `path` (failing with [`McapLogError::Exists`] if it exists) and
    /// writes the `run` metadata record, flushed so the file is readable from now on.
    ///
    /// The file appears whole or not at all: the header, schemas and `run` record are written
    /// and flushed under a staging name beside it ([`staging_path`]), which is then linked to
    /// `path` (refusing, as `create_new` would, if `path` exists meanwhile). A kill at any
    /// moment leaves either no `path` or a `path` that reads as a run file; a staging file
    /// left by a kill is overwritten by the next create.
    pub fn create(path: &Path, run: &RunMeta) -> Result<RunWriter, McapLogError> {
        let io_err = |source: io::Error| McapLogError::Io {
            path: path.to_owned(),
            source,
        };
        if path.symlink_metadata().is_ok() {
            return Err(McapLogError::Exists(path.to_owned()));
        }
        let staging = staging_path(path);
        let file = File::create(&staging).map_err(io_err)?;
        let started = Self::start(path, file, run).and_then(|(writer, units, trace)| {
            publish(&staging, path)?;
            Ok((writer, units, trace))
        });
        let (writer, units_channel, trace_schema) = match started {
            Ok(w) => w,
            Err(e) => {
                let _ = std::fs::remove_file(&staging);
                return Err(e);
            }
        };
        Ok(RunWriter {
            path: path.to_owned(),
            writer,
            units_channel,
            trace_schema,
            ensemble_schemas: HashMap::new(),
            trace_channels: HashMap::new(),
            ensemble_channels: HashMap::new(),
            record_channels: HashMap::new(),
            attributes: HashMap::new(),
            fixed_channels: HashMap::new(),
            sequences: HashMap::new(),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_err(&self, source: mcap::McapError) -> McapLogError {
        McapLogError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    fn next_sequence(&mut self, channel: u16) -> u32 {
        let s = self.sequences.entry(channel).or_insert(0);
        let now = *s;
        *s += 1;
        now
    }

    fn write_json(&mut self, channel: u16, log_time: u64, data: &[u8]) -> Result<(), McapLogError> {
        let sequence = self.next_sequence(channel);
        let header = MessageHeader {
            channel_id: channel,
            sequence,
            log_time,
            publish_time: log_time,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.mcap_err(e))
    }

    /// Logs a committed unit on `/units` at `log_time_ns` (nanoseconds since the run started),
    /// then ends the chunk and flushes the file, so the unit survives a kill from here on.
    /// `u.digests` must hold one digest per realization.
    pub fn write_unit(&mut self, u: &UnitRecord, log_time_ns: u64) -> Result<(), McapLogError> {
        if u.digests.len() as u64 != u.realizations {
            return Err(McapLogError::InvalidArgument(format!(
                "unit {} has {} realizations but {} digests",
                u.unit,
                u.realizations,
                u.digests.len()
            )));
        }
        let data = serde_json::to_vec(u)?;
        self.write_json(self.units_channel, log_time_ns, &data)?;
        self.flush()
    }

    /// Logs one realization's binned values on `/trace/p<point>`; `axis` (named `axis_name`)
    /// goes into the channel's metadata, `values` must be as long as `axis`. log_time is the
    /// realization index. Not flushed by itself: the next unit (or [`Self::flush`]) does.
    pub fn write_trace(
        &mut self,
        point: u32,
        label: &str,
        realization: u64,
        axis_name: &str,
        axis: &[f64],
        values: &[f64],
    ) -> Result<(), McapLogError> {
        if axis.len() != values.len() {
            return Err(McapLogError::InvalidArgument(format!(
                "trace of point {point} realization {realization}: {} values for {} bins",
                values.len(),
                axis.len()
            )));
        }
        let same = |c: &TraceChannel| {
            c.label == label
                && c.axis_name == axis_name
                && c.axis_bits.len() == axis.len()
                && c.axis_bits.iter().zip(axis).all(|(b, x)| *b == x.to_bits())
        };
        let id = match self.trace_channels.get(&point) {
            Some(c) if same(c) => c.id,
            _ => {
                let mut md = BTreeMap::new();
                md.insert("point".to_string(), point.to_string());
                md.insert("label".to_string(), label.to_string());
                md.insert("axis_name".to_string(), axis_name.to_string());
                md.insert(
                    "axis".to_string(),
                    serde_json::to_string(&finite_slice(axis))?,
                );
                let topic = format!("/trace/p{point}");
                let id = self
                    .writer
                    .add_channel(self.trace_schema, &topic, "json", &md)
                    .map_err(|e| self.mcap_err(e))?;
                self.trace_channels.insert(
                    point,
                    TraceChannel {
                        label: label.to_string(),
                        axis_name: axis_name.to_string(),
                        axis_bits: axis.iter().map(|x| x.to_bits()).collect(),
                        id,
                    },
                );
                id
            }
        };
        let data = serde_json::to_vec(&TraceMessage {
            realization,
            values: finite_slice(values),
        })?;
        self.write_json(id, realization, &data)
    }

    /// Logs an observable's ensemble at one point on `/ensemble/p<point>/<observable>`, one
    /// message `{"<axis_name>": x, "mean", "sem", "n"}` per bin; log_time is the bin's index in
    /// the channel (counting on if the same channel is written again). `axis_name` is `t` or
    /// `theta` (any name but `mean`, `sem`, `n` is accepted).
    pub fn write_ensemble(
        &mut self,
        point: u32,
        label: &str,
        observable: &str,
        axis_name: &str,
        rows: &[EnsembleRow],
    ) -> Result<(), McapLogError> {
        if axis_name.is_empty() || ["mean", "sem", "n"].contains(&axis_name) {
            return Err(McapLogError::InvalidArgument(format!(
                "axis name {axis_name:?}"
            )));
        }
        if observable.is_empty() || observable.contains('/') {
            return Err(McapLogError::InvalidArgument(format!(
                "observable name {observable:?}"
            )));
        }
        let schema = match self.ensemble_schemas.get(axis_name) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(
                        &format!("granular.EnsembleBin.{axis_name}"),
                        "jsonschema",
                        &serde_json::to_vec(&ensemble_schema(axis_name))?,
                    )
                    .map_err(|e| self.mcap_err(e))?;
                self.ensemble_schemas.insert(axis_name.to_string(), id);
                id
            }
        };
        let key = (
            point,
            label.to_string(),
            observable.to_string(),
            axis_name.to_string(),
        );
        let id = match self.ensemble_channels.get(&key) {
            Some(&id) => id,
            None => {
                let mut md = BTreeMap::new();
                md.insert("point".to_string(), point.to_string());
                md.insert("label".to_string(), label.to_string());
                md.insert("observable".to_string(), observable.to_string());
                md.insert("axis_name".to_string(), axis_name.to_string());
                if let Some((unit, long_name)) =
                    self.attributes.get(&(point, observable.to_string()))
                {
                    md.insert("units".to_string(), unit.clone());
                    md.insert("long_name".to_string(), long_name.clone());
                }
                let topic = format!("/ensemble/p{point}/{observable}");
                let id = self
                    .writer
                    .add_channel(schema, &topic, "json", &md)
                    .map_err(|e| self.mcap_err(e))?;
                self.ensemble_channels.insert(key, id);
                id
            }
        };
        for r in rows {
            let data = serde_json::to_vec(&EnsembleBinMessage {
                axis: BTreeMap::from([(axis_name.to_string(), finite(r.axis))]),
                mean: finite(r.mean),
                sem: finite(r.sem),
                n: r.n,
            })?;
            let bin = u64::from(*self.sequences.get(&id).unwrap_or(&0));
            self.write_json(id, bin, &data)?;
        }
        Ok(())
    }

    /// Logs one record (kind `step` or `snapshot`: [`PointRecord::kind`]) of a point of
    /// model `model` on `/<model>/p<point>/<kind>` (channel metadata `point`, `label`,
    /// `record_kind`), with `log_time` the record's step index. A step channel's schema names
    /// the observables of its first record.
    pub fn write_record(
        &mut self,
        model: &str,
        point: u32,
        label: &str,
        log_time: u64,
        record: &PointRecord,
    ) -> Result<(), McapLogError> {
        let kind = record.kind();
        let topic = format!("/{model}/p{point}/{kind}");
        let id = match self.record_channels.get(&topic) {
            Some(&id) => id,
            None => {
                let schema = serde_json::to_vec(&record.schema(model))?;
                let schema_id = self
                    .writer
                    .add_schema(&format!("granular.{model}.{kind}"), "jsonschema", &schema)
                    .map_err(|e| self.mcap_err(e))?;
                let mut md = BTreeMap::new();
                md.insert("point".to_string(), point.to_string());
                md.insert("label".to_string(), label.to_string());
                md.insert("record_kind".to_string(), kind.to_string());
                // a step record's fields: their units and long names, as JSON objects
                let mut units = serde_json::Map::new();
                let mut long_names = serde_json::Map::new();
                for ((p, name), (unit, long_name)) in &self.attributes {
                    if *p == point && kind == "step" {
                        units.insert(name.clone(), unit.clone().into());
                        long_names.insert(name.clone(), long_name.clone().into());
                    }
                }
                if !units.is_empty() {
                    md.insert(
                        "units".to_string(),
                        serde_json::Value::Object(units).to_string(),
                    );
                    md.insert(
                        "long_names".to_string(),
                        serde_json::Value::Object(long_names).to_string(),
                    );
                }
                let id = self
                    .writer
                    .add_channel(schema_id, &topic, "json", &md)
                    .map_err(|e| self.mcap_err(e))?;
                self.record_channels.insert(topic, id);
                id
            }
        };
        let data = record.to_json()?;
        self.write_json(id, log_time, &data)
    }

    /// Copies the step records, snapshots and traces of `file` (read from `path`, run with
    /// `plan`) into this file, those of the realizations `(point, realization)` that `keep`
    /// accepts: what `merge` takes from each shard (all of them) and `resume` from the killed
    /// run (those of its committed units: a unit whose records were written but not its sums
    /// when the run was killed runs again and writes them again).
    pub fn copy_records(
        &mut self,
        file: &RunFile,
        plan: &worker::models::Plan,
        path: &Path,
        keep: &dyn Fn(u32, u64) -> bool,
    ) -> Result<(), McapLogError> {
        let malformed = |what: String| McapLogError::Malformed {
            path: path.to_owned(),
            what,
        };
        for r in &file.records {
            let point = plan.points.get(r.point as usize).ok_or_else(|| {
                malformed(format!("a record of point {}, not in the plan", r.point))
            })?;
            let record =
                PointRecord::from_message(r, point.model.blob_schema()).map_err(malformed)?;
            if !keep(r.point, record.realization()) {
                continue;
            }
            self.write_record(
                point.model.name(),
                r.point,
                &point.label,
                r.log_time,
                &record,
            )?;
        }
        for t in file.traces.iter().filter(|t| keep(t.point, t.realization)) {
            let axis = file
                .trace_axes
                .iter()
                .find(|a| a.point == t.point)
                .ok_or_else(|| malformed("a trace without its axis".into()))?;
            self.write_trace(
                t.point,
                &axis.label,
                t.realization,
                &axis.axis_name,
                &axis.axis,
                &t.values,
            )?;
        }
        Ok(())
    }

    /// The channel of `topic`, whose messages are `T` (schema `schema_name`, derived from
    /// `T`), created on first use.
    fn fixed_channel<T: JsonSchema>(
        &mut self,
        topic: &'static str,
        schema_name: &str,
    ) -> Result<u16, McapLogError> {
        if let Some(&id) = self.fixed_channels.get(topic) {
            return Ok(id);
        }
        let schema = self
            .writer
            .add_schema(
                schema_name,
                "jsonschema",
                &serde_json::to_vec(&message_schema::<T>())?,
            )
            .map_err(|e| self.mcap_err(e))?;
        let id = self
            .writer
            .add_channel(schema, topic, "json", &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))?;
        self.fixed_channels.insert(topic, id);
        Ok(id)
    }

    /// Logs the exact sums of one observable at one point on [`SUMS_TOPIC`].
    pub fn write_sums(&mut self, sums: &SumsRecord) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<SumsRecord>(SUMS_TOPIC, "granular.Sums")?;
        let data = serde_json::to_vec(sums)?;
        let index = u64::from(*self.sequences.get(&id).unwrap_or(&0));
        self.write_json(id, index, &data)
    }

    /// Logs where a point of a `--target-sem` run stopped on [`TARGET_TOPIC`] (at the end).
    pub fn write_target(&mut self, t: &TargetRecord) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<TargetRecord>(TARGET_TOPIC, "granular.Target")?;
        let data = serde_json::to_vec(t)?;
        let index = u64::from(*self.sequences.get(&id).unwrap_or(&0));
        self.write_json(id, index, &data)
    }

    /// Logs a committed unit's exact sums on [`UNIT_SUMS_TOPIC`] (call it just before
    /// [`Self::write_unit`]: a unit record is only trusted with its sums before it).
    pub fn write_unit_sums(
        &mut self,
        sums: &UnitSumsRecord,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<UnitSumsRecord>(UNIT_SUMS_TOPIC, "granular.UnitSums")?;
        let data = serde_json::to_vec(sums)?;
        self.write_json(id, log_time_ns, &data)
    }

    /// Logs a checkpoint on [`CHECKPOINT_TOPIC`] and flushes, so that it survives a kill.
    pub fn write_checkpoint(
        &mut self,
        c: &crate::records::CheckpointRecord,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<crate::records::CheckpointRecord>(
            CHECKPOINT_TOPIC,
            "granular.Checkpoint",
        )?;
        let data = serde_json::to_vec(c)?;
        self.write_json(id, log_time_ns, &data)?;
        self.flush()
    }

    /// Logs a unit's progress on [`UNIT_PROGRESS_TOPIC`] and flushes, so that it survives a
    /// kill.
    pub fn write_unit_progress(
        &mut self,
        u: &crate::records::UnitProgress,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<crate::records::UnitProgress>(
            UNIT_PROGRESS_TOPIC,
            "granular.UnitProgress",
        )?;
        let data = serde_json::to_vec(u)?;
        self.write_json(id, log_time_ns, &data)?;
        self.flush()
    }

    /// Logs a worker's stall or death on [`WORKERS_TOPIC`] and flushes (`watch` shows it).
    pub fn write_worker_event(
        &mut self,
        e: &crate::records::WorkerEvent,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self
            .fixed_channel::<crate::records::WorkerEvent>(WORKERS_TOPIC, "granular.WorkerEvent")?;
        let data = serde_json::to_vec(e)?;
        self.write_json(id, log_time_ns, &data)?;
        self.flush()
    }

    /// Writes the [`OBSERVABLES_METADATA`] record of `plan` and flushes: per
    /// `p<point>/<observable>`, `{axis, axis_name, edges, index, long_name, offset, quantum, units}` as JSON (`index`: its place in
    /// the model's list, which indexes the sums of `/unit_sums`), from which a
    /// reader turns exact sums into physical curves (the committed units' curves of a run not
    /// finished, `crate::view`), as the coordinator does.
    pub fn write_observables(&mut self, plan: &worker::models::Plan) -> Result<(), McapLogError> {
        let mut fields = BTreeMap::new();
        for (p, point) in plan.points.iter().enumerate() {
            for (index, o) in worker::models::observables(point).into_iter().enumerate() {
                let finite = |v: &[f64]| {
                    v.iter()
                        .map(|&x| crate::records::finite(x))
                        .collect::<Vec<_>>()
                };
                let v = serde_json::json!({
                    "axis": finite(&o.axis),
                    "axis_name": o.axis_name,
                    "edges": finite(&o.edges),
                    "index": index,
                    "long_name": o.long_name,
                    "offset": o.offset,
                    "quantum": o.quantum,
                    "units": o.unit,
                });
                self.attributes.insert(
                    (p as u32, o.name.to_string()),
                    (o.unit.to_string(), o.long_name.to_string()),
                );
                fields.insert(format!("p{p}/{}", o.name), v.to_string());
            }
        }
        self.write_metadata(OBSERVABLES_METADATA, fields)?;
        self.write_metadata(PARAMETERS_METADATA, parameter_fields(plan))
    }

    /// Writes a metadata record (e.g. `timing`, `fits`) and flushes. The name `run` is
    /// reserved for the record [`Self::create`] writes.
    pub fn write_metadata(
        &mut self,
        name: &str,
        fields: BTreeMap<String, String>,
    ) -> Result<(), McapLogError> {
        if name == RUN_METADATA {
            return Err(McapLogError::InvalidArgument(
                "the `run` metadata record is written by RunWriter::create".into(),
            ));
        }
        self.writer
            .write_metadata(&Metadata {
                name: name.to_string(),
                metadata: fields,
            })
            .map_err(|e| self.mcap_err(e))?;
        self.flush()
    }

    /// Ends the current chunk and flushes everything written so far to the file.
    pub fn flush(&mut self) -> Result<(), McapLogError> {
        self.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Writes the summary, index and footer, and syncs the file to disk.
    pub fn finish(mut self) -> Result<(), McapLogError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        let path = self.path.clone();
        let io_err = |source: io::Error| McapLogError::Io {
            path: path.clone(),
            source,
        };
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)
    }
}

/// The [`PARAMETERS_METADATA`] record of `plan`: per point its label, realizations and every
/// model parameter as a plain field, `p<point>/<dotted path>` = the value (strings as they
/// are, numbers and booleans as JSON prints them, `null` for none), so that a tool reads a
/// sweep's parameters without parsing the `config` JSON.
pub fn parameter_fields(plan: &worker::models::Plan) -> BTreeMap<String, String> {
    fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    flatten(&format!("{prefix}.{k}"), x, out);
                }
            }
            serde_json::Value::String(s) => {
                out.insert(prefix.to_string(), s.clone());
            }
            x => {
                out.insert(prefix.to_string(), x.to_string());
            }
        }
    }
    let mut out = BTreeMap::new();
    for (p, point) in plan.points.iter().enumerate() {
        out.insert(format!("p{p}/label"), point.label.clone());
        out.insert(format!("p{p}/realizations"), point.realizations.to_string());
        if let Ok(serde_json::Value::Object(m)) = serde_json::to_value(&point.model) {
            for (model, params) in m {
                flatten(&format!("p{p}/{model}"), &params, &mut out);
            }
        }
    }
    out
}

/// The name a run file is written under until its `run` record is flushed: `path` with
/// `.creating` appended, in the same directory (so that linking it to `path` is one step of
/// the same file system).
pub fn staging_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".creating");
    PathBuf::from(name)
}

/// Gives the flushed staging file its final name: a hard link, which fails if `path` exists,
/// then the staging name is removed. Where the file system has no hard links, a rename (the
/// caller holds the run's lock, so no other granular process creates `path` meanwhile).
fn publish(staging: &Path, path: &Path) -> Result<(), McapLogError> {
    let io_err = |source: io::Error| McapLogError::Io {
        path: path.to_owned(),
        source,
    };
    match std::fs::hard_link(staging, path) {
        Ok(()) => std::fs::remove_file(staging).map_err(io_err),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
            Err(McapLogError::Exists(path.to_owned()))
        }
        Err(_) if path.symlink_metadata().is_err() => {
            std::fs::rename(staging, path).map_err(io_err)
        }
        Err(_) => Err(McapLogError::Exists(path.to_owned())),
    }
}
