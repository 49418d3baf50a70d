//! The MCAP run log: one file per run segment, written while the run goes and readable even
//! when the run was killed half way.
//!
//! # Layout
//!
//! Every file starts with a metadata record named [`RUN_METADATA`] (`run`) whose string fields
//! are `config` (the full validated config as compact JSON), `master_seed` (decimal),
//! `program_version`, `protocol_version` (decimal), `run_id`, `started` and `command_line`.
//! All messages are JSON (`message_encoding` `json`) in zstd chunks. Each message is one Rust
//! type that derives both `Serialize` and `schemars::JsonSchema`, and its channel's
//! `jsonschema` schema (draft 2020-12) is derived from that type ([`message_schema`]), so the
//! schema cannot drift from the messages; where a channel names its own fields (an ensemble's
//! axis, a step record's observables) they are added to the derived schema by name. Schema
//! names: `granular.Unit`, `granular.Trace`, `granular.EnsembleBin.<axis_name>`,
//! `granular.Sums`, `granular.UnitSums`, `granular.<model>.<kind>`.
//!
//! | topic | one message per | message | log_time |
//! | --- | --- | --- | --- |
//! | `/units` | committed unit | [`UnitRecord`] (digests as 16-digit lowercase hex strings) | ns since run start, from the caller |
//! | `/trace/p<point>` | realization | [`TraceMessage`] `{"realization": r, "values": [..]}` | realization index |
//! | `/ensemble/p<point>/<observable>` | bin | [`EnsembleBinMessage`] `{"<axis_name>": x, "mean": m, "sem": s, "n": n}` | bin index (the channel's message count) |
//! | `/<model>/p<point>/step` | step of a realization | [`StepRecord`] `{"realization", "step", "<observable>": x, …}` | step index |
//! | `/<model>/p<point>/snapshot` | stored blob | [`SnapshotRecord`] `{"realization", …the model's fields}` | step index |
//! | `/sums` | (point, observable), at the end | [`SumsRecord`]: the exact integer sums of the ensemble and of its 16 batches (`n`, `sum`, `sum_sq` per bin, JSON integers of any size) | message index |
//! | `/unit_sums` | committed unit, just before its `/units` record | [`UnitSumsRecord`]: the unit's exact sums per observable and batch | ns since run start |
//!
//! | `/checkpoint` | checkpoint of a realization in progress (flushed at once) | [`crate::ledger::CheckpointRecord`]: the realization's samples and blobs since its previous checkpoint, and the model state (hex) | ns since run start |
//!
//! | `/unit_progress` | every K completed realizations of a unit not yet committed (`--checkpoint-every K`; flushed) | [`crate::ledger::UnitProgress`]: the unit's exact sums, digests, traces and blobs so far | ns since run start |
//!
//! `/checkpoint` is what `granular resume` continues a killed run's realizations in progress
//! from (a realization's records from step 0 on, chained by their steps, hold all it sent
//! before its last checkpoint). It is in the run file itself, not beside it: one file is the
//! whole run (copied, merged and resumed as one), a checkpoint is durable once its chunk is
//! flushed, exactly as a unit is, and a kill at any moment leaves a file whose checkpoints up
//! to the last whole chunk read back. Every checkpoint is kept (no rewriting in place): for
//! N = 1000 disks a checkpoint is ≈ 16 kB after compression (the centres do not compress), so
//! at the tapping default of one per 20 taps it adds about half to the step records' size
//! (`scripts/bench_checkpoint.sh`).
//!
//! `/unit_sums` is what `granular resume` keeps of a killed run's committed units; `/sums` is
//! what `granular merge` adds up: means and errors are derived from it, so a merge
//! of shard files is bit-identical to the run they split.
//!
//! Channel metadata: `/trace/…` carries `point`, `label`, `axis_name` and `axis` (the bin axis
//! as a JSON array, stored once instead of in every message); `/ensemble/…` carries `point`,
//! `label`, `observable` and `axis_name`. In Foxglove's plot panel, plot
//! `/ensemble/p0/density.mean` against the x-axis path `/ensemble/p0/density.t`
//! ("path (accumulated)"). An ensemble's log_time is its bin index, so its messages sit at
//! the very start of the timeline: they are not events in time, and this keeps their order
//! fixed and unique within the channel.
//!
//! JSON has no NaN or infinity: a non-finite float is written as `null` and read back as NaN.
//! Finite floats survive exactly (shortest round-trip printing, exact parsing).
//!
//! Later metadata records (e.g. `timing`, `fits`) are written with
//! [`RunWriter::write_metadata`].
//!
//! # Truncation
//!
//! [`RunWriter::write_unit`] ends the current chunk and flushes the file after each unit, so a
//! file cut short by a kill holds every unit whose `write_unit` returned. [`read_run`] scans
//! the file linearly (it does not need the summary), validates each chunk's CRC before using
//! anything in it, and stops cleanly where the file ends early: a partial chunk is dropped
//! whole. [`RunFile::complete`] tells whether the file was finished.

use std::{
    collections::{BTreeMap, HashMap},
    fs::{File, OpenOptions},
    io::{self, BufReader, BufWriter, Read, Seek, SeekFrom},
    path::{Path, PathBuf},
};

use mcap::{
    WriteOptions, Writer,
    records::{MessageHeader, Metadata, Record},
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};
use schemars::{JsonSchema, Schema};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;
#[cfg(test)]
use serde_json::json;

/// Name of the metadata record that describes the run.
pub const RUN_METADATA: &str = "run";
/// Topic of the exact sums ([`SumsRecord`]).
pub const SUMS_TOPIC: &str = "/sums";

/// The exact sums of one observable at one point, as logged on [`SUMS_TOPIC`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular exact sums")]
pub struct SumsRecord {
    /// The parameter point.
    pub point: u32,
    /// The observable's name.
    pub observable: String,
    /// Sums over every realization.
    pub ensemble: crate::accumulate::BinSums,
    /// Sums per batch (realization r in batch r mod 16).
    pub batches: Vec<crate::accumulate::BinSums>,
}

/// Topic of the per-unit exact sums ([`UnitSumsRecord`]).
pub const UNIT_SUMS_TOPIC: &str = "/unit_sums";

/// Topic of the checkpoints of realizations in progress ([`crate::ledger::CheckpointRecord`]).
pub const CHECKPOINT_TOPIC: &str = "/checkpoint";

/// Topic of the progress of units not yet committed ([`crate::ledger::UnitProgress`]).
pub const UNIT_PROGRESS_TOPIC: &str = "/unit_progress";

/// The exact sums of one committed unit, as logged on [`UNIT_SUMS_TOPIC`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular unit sums")]
pub struct UnitSumsRecord {
    /// The parameter point.
    pub point: u32,
    /// Its first realization index.
    pub first_realization: u64,
    /// How many realizations it holds.
    pub realizations: u64,
    /// Per observable, per batch: the sums of the unit's realizations in that batch (`null`
    /// where it has none).
    pub sums: Vec<Vec<Option<crate::accumulate::BinSums>>>,
}

/// Topic of the per-unit records.
pub const UNITS_TOPIC: &str = "/units";
/// Target uncompressed chunk size in bytes. Units end their chunk early anyway.
const CHUNK_SIZE: u64 = 256 * 1024;
/// The MCAP file magic, which also ends a finished file.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Errors of the run log.
#[derive(Debug, thiserror::Error)]
pub enum McapLogError {
    /// The file to create exists already (remove it first to overwrite).
    #[error("run file {0} already exists")]
    Exists(PathBuf),
    /// Opening, reading or writing the file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The MCAP library refused to write or could not read a record.
    #[error("mcap error on {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// A value could not be encoded as JSON.
    #[error("json encoding: {0}")]
    Encode(#[from] serde_json::Error),
    /// An argument breaks the layout (e.g. digests not one per realization).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The file has no `run` metadata record: it is not a granular run file.
    #[error("{0} is not a granular run file (no `run` metadata record)")]
    NotARun(PathBuf),
    /// A record was read whole but does not have the layout's form.
    #[error("malformed run file {path}: {what}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// What the `run` metadata record says about a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeta {
    /// The full validated config, stored as compact JSON.
    pub config: Value,
    /// The master seed all realizations derive from.
    pub master_seed: u64,
    /// The program's version.
    pub program_version: String,
    /// The coordinator/worker protocol version.
    pub protocol_version: u32,
    /// The run's identifier.
    pub run_id: String,
    /// When the run started (RFC 3339 or unix seconds, as the caller chose).
    pub started: String,
    /// The command line that started the run.
    pub command_line: String,
}

impl RunMeta {
    fn to_fields(&self) -> Result<BTreeMap<String, String>, McapLogError> {
        let mut m = BTreeMap::new();
        m.insert("config".into(), serde_json::to_string(&self.config)?);
        m.insert("master_seed".into(), self.master_seed.to_string());
        m.insert("program_version".into(), self.program_version.clone());
        m.insert("protocol_version".into(), self.protocol_version.to_string());
        m.insert("run_id".into(), self.run_id.clone());
        m.insert("started".into(), self.started.clone());
        m.insert("command_line".into(), self.command_line.clone());
        Ok(m)
    }

    fn from_fields(f: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |k: &str| {
            f.get(k)
                .ok_or_else(|| format!("`run` metadata lacks `{k}`"))
        };
        Ok(Self {
            config: serde_json::from_str(get("config")?)
                .map_err(|e| format!("`run` metadata `config` is not JSON: {e}"))?,
            master_seed: get("master_seed")?
                .parse()
                .map_err(|e| format!("`run` metadata `master_seed`: {e}"))?,
            program_version: get("program_version")?.clone(),
            protocol_version: get("protocol_version")?
                .parse()
                .map_err(|e| format!("`run` metadata `protocol_version`: {e}"))?,
            run_id: get("run_id")?.clone(),
            started: get("started")?.clone(),
            command_line: get("command_line")?.clone(),
        })
    }
}

/// One committed unit of work, as logged on `/units`.
///
/// Its serde form is the JSON message: digests are 16-digit lowercase hex strings, so that
/// JavaScript tools (which read JSON numbers as doubles) show them exactly.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular unit")]
pub struct UnitRecord {
    /// The unit's index in the plan.
    pub unit: u64,
    /// The parameter point it belongs to.
    pub point: u32,
    /// The point's label.
    pub label: String,
    /// Its first realization index.
    pub first_realization: u64,
    /// How many realizations it holds.
    pub realizations: u64,
    /// The worker that ran it.
    pub worker: u32,
    /// The lease it ran under.
    pub lease: u64,
    /// Wall time the worker spent, in nanoseconds.
    pub wall_ns: u64,
    /// One digest per realization, in realization order.
    #[serde(with = "hex_digests")]
    #[schemars(with = "Vec<String>", inner(pattern(r"^[0-9a-f]{16}$")))]
    pub digests: Vec<u64>,
}

/// Serde of bytes as one lowercase hex string.
pub mod hex_bytes {
    use super::*;

    /// Serialises as hex.
    pub fn serialize<S: Serializer>(b: &[u8], s: S) -> Result<S::Ok, S::Error> {
        use std::fmt::Write;
        let mut h = String::with_capacity(2 * b.len());
        for x in b {
            let _ = write!(h, "{x:02x}");
        }
        s.serialize_str(&h)
    }

    /// Parses [`serialize`]'s hex.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        let h = String::deserialize(d)?;
        if h.len() % 2 != 0 || !h.is_ascii() {
            return Err(serde::de::Error::custom("odd-length or non-ASCII hex"));
        }
        (0..h.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&h[i..i + 2], 16).map_err(serde::de::Error::custom))
            .collect()
    }
}

/// Serde of a `u64` as 16 hex digits (digests).
pub mod hex_u64 {
    use super::*;

    /// Serialises as 16 hex digits.
    pub fn serialize<S: Serializer>(x: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{x:016x}"))
    }

    /// Parses [`serialize`]'s hex.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let h = String::deserialize(d)?;
        u64::from_str_radix(&h, 16).map_err(serde::de::Error::custom)
    }
}

/// Serde of digests as 16-digit lowercase hex strings.
pub mod hex_digests {
    use super::*;

    /// Serialises as hex strings.
    pub fn serialize<S: Serializer>(d: &[u64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(d.iter().map(|x| format!("{x:016x}")))
    }

    /// Parses [`serialize`]'s strings.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u64>, D::Error> {
        let v: Vec<String> = Vec::deserialize(d)?;
        v.iter()
            .map(|h| u64::from_str_radix(h, 16).map_err(serde::de::Error::custom))
            .collect()
    }
}

/// One bin of an ensemble observable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnsembleRow {
    /// The bin's position on the axis (`t` or `theta`).
    pub axis: f64,
    /// The ensemble mean.
    pub mean: f64,
    /// The standard error of the mean.
    pub sem: f64,
    /// How many realizations contributed.
    pub n: u64,
}

/// All bins of one observable at one point, as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleSeries {
    /// The parameter point.
    pub point: u32,
    /// The point's label.
    pub label: String,
    /// The observable's name.
    pub observable: String,
    /// The axis' name (`t` or `theta`).
    pub axis_name: String,
    /// The bins, in the order written.
    pub rows: Vec<EnsembleRow>,
}

/// One realization's binned values, as read back.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRecord {
    /// The parameter point.
    pub point: u32,
    /// The realization index.
    pub realization: u64,
    /// Its values, one per bin of the point's [`TraceAxis`].
    pub values: Vec<f64>,
}

/// The bin axis of a point's traces (from the trace channel's metadata).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceAxis {
    /// The parameter point.
    pub point: u32,
    /// The point's label.
    pub label: String,
    /// The axis' name.
    pub axis_name: String,
    /// The bin positions.
    pub axis: Vec<f64>,
}

/// A per-step record or a blob of one realization (`/<model>/p<point>/<kind>`, e.g. the
/// tapping model's `step` records and packing `snapshot`s).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordMessage {
    /// The parameter point.
    pub point: u32,
    /// The record kind (the topic's last part): `step` or `snapshot`.
    pub kind: String,
    /// The message's log time (the record's step index).
    pub log_time: u64,
    /// The message.
    pub value: Value,
}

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
    pub checkpoints: Vec<crate::ledger::CheckpointRecord>,
    /// Progress of units not yet committed, in file order.
    pub unit_progress: Vec<crate::ledger::UnitProgress>,
    /// Whether the file was finished (data end, summary and end magic all present); false for
    /// a file cut short, of which everything up to the last whole chunk was read.
    pub complete: bool,
}

impl RunFile {
    /// The document `scripts/read_run.py --json` prints and `granular inspect --json` extends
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

/// The JSON document `scripts/read_run.py --json` prints (and `granular inspect --json`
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

/// `Some(x)` for a finite `x`, else `None` (JSON `null`: JSON has no NaN or infinity).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn finite_slice(xs: &[f64]) -> Vec<Option<f64>> {
    xs.iter().map(|&x| finite(x)).collect()
}

fn jf_from(v: Option<&Value>) -> Option<f64> {
    match v? {
        Value::Null => Some(f64::NAN),
        v => v.as_f64(),
    }
}

/// One message of `/trace/p<point>`: a realization's binned values (the bin axis is in the
/// channel's metadata).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular trace")]
pub struct TraceMessage {
    /// The realization index.
    pub realization: u64,
    /// One value per bin of the channel's axis; `null` where not finite.
    pub values: Vec<Option<f64>>,
}

/// One message of `/ensemble/p<point>/<observable>`: a bin of the ensemble,
/// `{"<axis_name>": x, "mean": m, "sem": s, "n": n}`, the axis first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular ensemble bin")]
pub struct EnsembleBinMessage {
    /// The bin's position, under the channel's axis name (`t`, `theta`, `tap`): a map of
    /// exactly one entry. [`ensemble_schema`] names it in the channel's schema.
    #[serde(flatten)]
    pub axis: BTreeMap<String, Option<f64>>,
    /// The ensemble mean (`null` where not finite).
    pub mean: Option<f64>,
    /// The standard error of the mean (`null` where not finite, e.g. n < 2).
    pub sem: Option<f64>,
    /// Realizations that contributed.
    pub n: u64,
}

/// One message of `/<model>/p<point>/step`: one step (a tap) of one realization, with every
/// observable by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular step record")]
pub struct StepRecord {
    /// The realization (replica) index.
    pub realization: u64,
    /// The step index (also the message's log_time).
    pub step: u64,
    /// Each observable's value at this step, in its physical unit (`null` where not finite);
    /// the channel's schema names them.
    #[serde(flatten)]
    pub observables: BTreeMap<String, Option<f64>>,
}

/// One message of `/<model>/p<point>/snapshot`: a blob of one realization (the tapping
/// model's packing snapshot) as the model encodes it in JSON, with the realization index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular snapshot")]
pub struct SnapshotRecord {
    /// The realization (replica) index.
    pub realization: u64,
    /// The model's fields (for tapping: `tap`, `width`, `diameter`, `centres`, …; see
    /// `worker::models::Model::blob_json`).
    #[serde(flatten)]
    pub body: serde_json::Map<String, Value>,
    /// The schema of `body`, derived from the model's blob type
    /// (`worker::models::Model::blob_schema`): the channel's schema names its fields. Not
    /// part of the message.
    #[serde(skip)]
    pub body_schema: Option<Schema>,
}

/// A record of one realization on `/<model>/p<point>/<kind>`.
#[derive(Debug, Clone, PartialEq)]
pub enum PointRecord {
    /// A per-step record (kind `step`).
    Step(StepRecord),
    /// A blob (kind `snapshot`).
    Snapshot(SnapshotRecord),
}

impl PointRecord {
    /// The record kind: the topic's last part.
    pub fn kind(&self) -> &'static str {
        match self {
            PointRecord::Step(_) => "step",
            PointRecord::Snapshot(_) => "snapshot",
        }
    }

    /// A record read back ([`RecordMessage`]) in its typed form, for copying it into another
    /// file (`resume`, `merge`); `blob_schema` is the model's
    /// (`worker::models::ModelSpec::blob_schema`), for a snapshot's channel schema.
    pub fn from_message(m: &RecordMessage, blob_schema: Option<Schema>) -> Result<Self, String> {
        match m.kind.as_str() {
            "step" => serde_json::from_value(m.value.clone())
                .map(PointRecord::Step)
                .map_err(|e| format!("step record: {e}")),
            "snapshot" => serde_json::from_value(m.value.clone())
                .map(|s| {
                    PointRecord::Snapshot(SnapshotRecord {
                        body_schema: blob_schema,
                        ..s
                    })
                })
                .map_err(|e| format!("snapshot record: {e}")),
            other => Err(format!("unknown record kind `{other}`")),
        }
    }

    /// The channel's schema: the type's, with a step record's observables named.
    fn schema(&self, model: &str) -> Schema {
        match self {
            PointRecord::Step(s) => {
                let mut schema = message_schema::<StepRecord>();
                name_properties(
                    &mut schema,
                    s.observables.keys().map(String::as_str),
                    "The observable's value at this step, in its physical unit (`null` where \
                     not finite).",
                );
                schema.insert("title".into(), format!("granular {model} step").into());
                schema
            }
            PointRecord::Snapshot(s) => {
                let mut schema = message_schema::<SnapshotRecord>();
                if let Some(body) = &s.body_schema {
                    flatten_into(&mut schema, body);
                }
                schema.insert("title".into(), format!("granular {model} snapshot").into());
                schema
            }
        }
    }

    fn to_json(&self) -> Result<Vec<u8>, serde_json::Error> {
        match self {
            PointRecord::Step(s) => serde_json::to_vec(s),
            PointRecord::Snapshot(s) => serde_json::to_vec(s),
        }
    }
}

/// The JSON Schema (draft 2020-12, as MCAP's `jsonschema` encoding and Foxglove read it) of a
/// message type, derived from the type that is serialized. Every field of a message type is
/// always written (an absent value as `null`: none skips serializing), so every property is
/// required, the `Option` ones too (schemars leaves those out of `required`).
pub fn message_schema<T: JsonSchema>() -> Schema {
    let mut schema = schemars::SchemaGenerator::default().into_root_schema_for::<T>();
    let root = schema.ensure_object();
    require_all(root);
    if let Some(Value::Object(defs)) = root.get_mut("$defs") {
        for def in defs.values_mut() {
            if let Value::Object(d) = def {
                require_all(d);
            }
        }
    }
    schema
}

/// Adds the object schema `body` (a flattened field's type, derived on its own) to `schema`:
/// its properties (each required, as every field is written), its `$defs`, and no other
/// fields.
fn flatten_into(schema: &mut Schema, body: &Schema) {
    let obj = schema.ensure_object();
    let take = |k: &str| body.get(k).and_then(Value::as_object).cloned();
    if let (Some(Value::Object(props)), Some(more)) =
        (obj.get_mut("properties"), take("properties"))
    {
        props.extend(more);
    }
    if let Some(defs) = take("$defs") {
        match obj.get_mut("$defs") {
            Some(Value::Object(d)) => d.extend(defs),
            _ => {
                obj.insert("$defs".into(), Value::Object(defs));
            }
        }
    }
    obj.insert("additionalProperties".into(), Value::Bool(false));
    require_all(obj);
}

/// Makes every property of an object schema required (those already required first).
fn require_all(obj: &mut serde_json::Map<String, Value>) {
    let Some(Value::Object(props)) = obj.get("properties") else {
        return;
    };
    let mut required: Vec<Value> = match obj.get("required") {
        Some(Value::Array(r)) => r.clone(),
        _ => Vec::new(),
    };
    for k in props.keys() {
        if !required.iter().any(|r| r == k) {
            required.push(Value::from(k.as_str()));
        }
    }
    obj.insert("required".into(), Value::Array(required));
}

/// Adds the fields `names` (a number or `null`, described by `description`) to a schema as
/// named, required properties, and closes it to other fields: for messages whose field names
/// are the channel's (an ensemble's axis, a step record's observables), held in a flattened
/// map of the type.
fn name_properties<'a>(
    schema: &mut Schema,
    names: impl Iterator<Item = &'a str>,
    description: &str,
) {
    let obj = schema.ensure_object();
    let names: Vec<&str> = names.collect();
    if let Some(Value::Object(props)) = obj.get_mut("properties") {
        for n in &names {
            props.insert(
                (*n).to_string(),
                serde_json::json!({
                    "description": description,
                    "type": ["number", "null"],
                    "format": "double",
                }),
            );
        }
    }
    let mut required: Vec<Value> = names.iter().map(|n| Value::from(*n)).collect();
    if let Some(Value::Array(r)) = obj.get("required") {
        required.extend(r.iter().cloned());
    }
    obj.insert("required".into(), Value::Array(required));
    obj.insert("additionalProperties".into(), Value::Bool(false));
}

/// The schema of an ensemble channel whose axis is named `axis_name`
/// ([`EnsembleBinMessage`] with the axis named).
pub fn ensemble_schema(axis_name: &str) -> Schema {
    let mut schema = message_schema::<EnsembleBinMessage>();
    name_properties(
        &mut schema,
        std::iter::once(axis_name),
        "The bin's position on the axis (`null` where not finite).",
    );
    schema.insert(
        "title".into(),
        format!("granular ensemble bin ({axis_name})").into(),
    );
    schema
}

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
    /// Channels of one fixed topic each (`/sums`, `/unit_sums`, `/checkpoint`,
    /// `/unit_progress`), by topic, created on first use.
    fixed_channels: HashMap<&'static str, u16>,
    sequences: HashMap<u16, u32>,
}

impl RunWriter {
    /// Creates the run file at `path` (failing with [`McapLogError::Exists`] if it exists) and
    /// writes the `run` metadata record, flushed so the file is readable from now on.
    pub fn create(path: &Path, run: &RunMeta) -> Result<RunWriter, McapLogError> {
        let file = match OpenOptions::new().write(true).create_new(true).open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                return Err(McapLogError::Exists(path.to_owned()));
            }
            Err(source) => {
                return Err(McapLogError::Io {
                    path: path.to_owned(),
                    source,
                });
            }
        };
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
        Ok(RunWriter {
            path: path.to_owned(),
            writer,
            units_channel,
            trace_schema,
            ensemble_schemas: HashMap::new(),
            trace_channels: HashMap::new(),
            ensemble_channels: HashMap::new(),
            record_channels: HashMap::new(),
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
    /// `plan`) into this file: what `merge` takes from each shard and `resume` from the killed
    /// run.
    pub fn copy_records(
        &mut self,
        file: &RunFile,
        plan: &worker::models::Plan,
        path: &Path,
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
            self.write_record(
                point.model.name(),
                r.point,
                &point.label,
                r.log_time,
                &record,
            )?;
        }
        for t in &file.traces {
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
        c: &crate::ledger::CheckpointRecord,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<crate::ledger::CheckpointRecord>(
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
        u: &crate::ledger::UnitProgress,
        log_time_ns: u64,
    ) -> Result<(), McapLogError> {
        let id = self.fixed_channel::<crate::ledger::UnitProgress>(
            UNIT_PROGRESS_TOPIC,
            "granular.UnitProgress",
        )?;
        let data = serde_json::to_vec(u)?;
        self.write_json(id, log_time_ns, &data)?;
        self.flush()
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

/// What a channel is, from its topic and metadata.
enum ChannelKind {
    Units,
    Sums,
    UnitSums,
    Checkpoint,
    UnitProgress,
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
    checkpoints: Vec<crate::ledger::CheckpointRecord>,
    unit_progress: Vec<crate::ledger::UnitProgress>,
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
            return Err(McapLogError::Mcap {
                path: path.to_owned(),
                source: clone_err(source),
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
        complete: cut_short.is_none() && scan.data_end,
    })
}

/// `McapError` is not `Clone`; keep its message.
fn clone_err(e: &mcap::McapError) -> mcap::McapError {
    mcap::McapError::Io(io::Error::other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU32, Ordering};

    fn temp_path(tag: &str) -> PathBuf {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!(
            "granular-mcaplog-{}-{n}-{tag}.mcap",
            std::process::id()
        ))
    }

    fn meta() -> RunMeta {
        RunMeta {
            config: json!({"model": "fractional", "alpha": 0.1 + 0.2, "points": [1, 2.5e-300],
                           "name": "ünïcode \"quoted\""}),
            master_seed: u64::MAX - 12345,
            program_version: "0.1.0".into(),
            protocol_version: 1,
            run_id: "run-42".into(),
            started: "2026-12-13T20:00:00Z".into(),
            command_line: "granular run --config c.toml".into(),
        }
    }

    fn unit(i: u64) -> UnitRecord {
        UnitRecord {
            unit: i,
            point: (i % 2) as u32,
            label: format!("p{}", i % 2),
            first_realization: i * 3,
            realizations: 3,
            worker: 7,
            lease: 100 + i,
            wall_ns: 1_000_000 * i,
            digests: vec![u64::MAX - i, i, 0x0123_4567_89ab_cdef ^ i],
        }
    }

    fn tricky(i: usize) -> f64 {
        let xs = [
            0.1 + 0.2,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -0.0,
            123_456_789.123_456_79,
            std::f64::consts::PI * 1e-7,
            2.0f64.powi(53) + 2.0,
        ];
        xs[i % xs.len()] * if i.is_multiple_of(2) { 1.0 } else { -1.0 }
    }

    fn rows(k: usize) -> Vec<EnsembleRow> {
        (0..k)
            .map(|i| EnsembleRow {
                axis: i as f64 * 0.1,
                mean: tricky(i),
                sem: if i == 0 {
                    f64::NAN
                } else {
                    tricky(i + 3).abs()
                },
                n: 10 + i as u64,
            })
            .collect()
    }

    fn same_f64(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn round_trip_everything() {
        let path = temp_path("roundtrip");
        let m = meta();
        let mut w = RunWriter::create(&path, &m).unwrap();
        let axis: Vec<f64> = (0..5).map(|i| i as f64 * 0.25).collect();
        for r in 0..3u64 {
            let values: Vec<f64> = (0..5).map(|i| tricky(i + r as usize)).collect();
            w.write_trace(1, "p1", r, "t", &axis, &values).unwrap();
        }
        w.write_trace(0, "p0", 9, "t", &axis, &[f64::INFINITY, 1.0, 2.0, 3.0, 4.0])
            .unwrap();
        for i in 0..4 {
            w.write_unit(&unit(i), 10 + i).unwrap();
        }
        w.write_ensemble(1, "p1", "density", "t", &rows(7)).unwrap();
        w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
        w.write_ensemble(0, "p0", "angle", "theta", &rows(4))
            .unwrap();
        let timing: BTreeMap<String, String> = [("wall_s".to_string(), "1.5".to_string())]
            .into_iter()
            .collect();
        w.write_metadata("timing", timing.clone()).unwrap();
        let big = crate::accumulate::BinSums {
            n: vec![u64::MAX, 0],
            sum: vec![i128::MIN + 1, -(1 << 100)],
            sum_sq: vec![u128::MAX, (1 << 127) + 3],
        };
        let sums = SumsRecord {
            point: 1,
            observable: "density".into(),
            ensemble: big.clone(),
            batches: vec![big.clone(), crate::accumulate::BinSums::new(2)],
        };
        w.write_sums(&sums).unwrap();
        assert!(w.write_metadata("run", BTreeMap::new()).is_err());
        w.finish().unwrap();

        let f = read_run(&path).unwrap();
        assert!(f.complete);
        assert_eq!(f.meta, m);
        assert_eq!(f.metadata["timing"], timing);
        assert_eq!(f.sums, vec![sums], "128-bit sums survive exactly");
        assert_eq!(
            f.metadata["run"]["master_seed"],
            (u64::MAX - 12345).to_string()
        );
        assert_eq!(f.units, (0..4).map(unit).collect::<Vec<_>>());
        let keys: Vec<_> = f
            .ensembles
            .iter()
            .map(|s| (s.point, s.observable.as_str()))
            .collect();
        assert_eq!(keys, [(0, "angle"), (0, "density"), (1, "density")]);
        let s = &f.ensembles[2];
        assert_eq!((s.label.as_str(), s.axis_name.as_str()), ("p1", "t"));
        assert_eq!(f.ensembles[0].axis_name, "theta");
        for (got, want) in s.rows.iter().zip(rows(7)) {
            assert!(same_f64(got.axis, want.axis) && same_f64(got.mean, want.mean));
            assert!(
                same_f64(got.sem, want.sem) && got.n == want.n,
                "{got:?} vs {want:?}"
            );
        }
        assert_eq!(s.rows.len(), 7);
        assert_eq!(f.traces.len(), 4);
        assert_eq!((f.traces[2].point, f.traces[2].realization), (1, 2));
        for (i, v) in f.traces[2].values.iter().enumerate() {
            assert!(same_f64(*v, tricky(i + 2)));
        }
        assert!(
            f.traces[3].values[0].is_nan(),
            "non-finite reads back as NaN"
        );
        assert_eq!(f.trace_axes.len(), 2);
        assert_eq!(f.trace_axes[0].axis, axis);
        let doc = serde_json::to_value(f.inspect_json()).unwrap();
        assert_eq!(doc["config"], m.config);
        assert_eq!(doc["points"][0]["sem"][0], Value::Null);
        assert_eq!(doc["points"][2]["n"].as_array().unwrap().len(), 7);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn truncated_file_keeps_committed_units() {
        let path = temp_path("full");
        let mut w = RunWriter::create(&path, &meta()).unwrap();
        let mut committed = Vec::new();
        for i in 0..5 {
            w.write_unit(&unit(i), i).unwrap();
            committed.push(std::fs::metadata(&path).unwrap().len());
        }
        // Some uncommitted trace data, then the end of the run.
        w.write_trace(0, "p0", 0, "t", &[0.0, 1.0], &[1.0, 2.0])
            .unwrap();
        w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
        w.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();

        // Cut right after each commit, and a few bytes into the next chunk.
        for (k, &at) in committed.iter().enumerate() {
            for extra in [0u64, 1, 9, 30] {
                let end = (at + extra) as usize;
                let cut = temp_path("cut");
                std::fs::write(&cut, &bytes[..end]).unwrap();
                let f = read_run(&cut).unwrap();
                assert!(!f.complete);
                assert_eq!(
                    f.units,
                    (0..=k as u64).map(unit).collect::<Vec<_>>(),
                    "cut at {end}"
                );
                std::fs::remove_file(&cut).unwrap();
            }
        }
        // Cut anywhere: a prefix of the units, never an error, while `run` is in.
        let first = committed[0] as usize;
        for end in (first..bytes.len()).step_by(7) {
            let cut = temp_path("cut");
            std::fs::write(&cut, &bytes[..end]).unwrap();
            let f = read_run(&cut).unwrap();
            assert!(!f.complete);
            assert!(f.units.len() <= 5);
            assert_eq!(
                f.units,
                (0..f.units.len() as u64).map(unit).collect::<Vec<_>>()
            );
            std::fs::remove_file(&cut).unwrap();
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn damage_inside_a_finished_file_is_an_error() {
        let path = temp_path("damaged");
        let mut w = RunWriter::create(&path, &meta()).unwrap();
        for i in 0..3 {
            w.write_unit(&unit(i), i).unwrap();
        }
        w.finish().unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let c = &summary.chunk_indexes[1];
        // The last byte of the chunk's compressed records.
        bytes[(c.chunk_start_offset + c.chunk_length - 1) as usize] ^= 0x55;
        std::fs::write(&path, &bytes).unwrap();
        assert!(matches!(read_run(&path), Err(McapLogError::Mcap { .. })));
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn refuses_to_overwrite() {
        let path = temp_path("exists");
        std::fs::write(&path, b"precious").unwrap();
        match RunWriter::create(&path, &meta()) {
            Err(McapLogError::Exists(p)) => assert_eq!(p, path),
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("overwrote an existing file"),
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"precious");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn rejects_bad_arguments_and_non_runs() {
        let path = temp_path("bad");
        let mut w = RunWriter::create(&path, &meta()).unwrap();
        let mut u = unit(0);
        u.digests.pop();
        assert!(matches!(
            w.write_unit(&u, 0),
            Err(McapLogError::InvalidArgument(_))
        ));
        assert!(w.write_trace(0, "p0", 0, "t", &[0.0], &[]).is_err());
        assert!(w.write_ensemble(0, "p0", "x", "mean", &rows(1)).is_err());
        w.finish().unwrap();
        let f = read_run(&path).unwrap();
        assert!(f.units.is_empty() && f.complete);
        std::fs::remove_file(&path).unwrap();

        let plain = temp_path("plain");
        let mut wr = Writer::new(BufWriter::new(File::create(&plain).unwrap())).unwrap();
        wr.finish().unwrap();
        drop(wr);
        assert!(matches!(read_run(&plain), Err(McapLogError::NotARun(_))));
        std::fs::remove_file(&plain).unwrap();
    }

    /// A structural check of `value` against the JSON Schema `schema` (its `$ref`s resolved in
    /// `root`'s `$defs`): `type` (one or a list), `anyOf`, an object's `required` fields and
    /// its property names (none outside `properties` unless `additionalProperties` allows
    /// them), each property's and array item's schema, `minimum`, and `pattern` for the two
    /// patterns the schemas use (16 lowercase hex digits; lowercase hex bytes). Enough to catch a schema that does
    /// not describe its messages; not a full validator.
    fn check(root: &Value, schema: &Value, value: &Value, at: &str) -> Result<(), String> {
        if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
            let name = r
                .strip_prefix("#/$defs/")
                .ok_or_else(|| format!("{at}: unsupported $ref {r}"))?;
            let def = root
                .pointer(&format!("/$defs/{name}"))
                .ok_or_else(|| format!("{at}: $ref {r} not in $defs"))?;
            return check(root, def, value, at);
        }
        if let Some(any) = schema.get("anyOf").and_then(Value::as_array)
            && !any.iter().any(|s| check(root, s, value, at).is_ok())
        {
            return Err(format!("{at}: {value} matches no anyOf branch"));
        }
        if let Some(t) = schema.get("type") {
            let types: Vec<&str> = match t {
                Value::String(s) => vec![s.as_str()],
                Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
                _ => return Err(format!("{at}: bad `type` {t}")),
            };
            let is = |t: &str| match t {
                "object" => value.is_object(),
                "array" => value.is_array(),
                "string" => value.is_string(),
                "boolean" => value.is_boolean(),
                "null" => value.is_null(),
                "number" => value.is_number(),
                // integers beyond 64 bits parse as floats here: integral ones count
                "integer" => {
                    value.is_i64()
                        || value.is_u64()
                        || value.as_f64().is_some_and(|x| x.fract() == 0.0)
                }
                _ => false,
            };
            if !types.iter().any(|t| is(t)) {
                return Err(format!("{at}: {value} is not of type {t}"));
            }
        }
        if let (Some(min), Some(x)) = (
            schema.get("minimum").and_then(Value::as_f64),
            value.as_f64(),
        ) && x < min
        {
            return Err(format!("{at}: {x} < minimum {min}"));
        }
        if let (Some(p), Some(text)) = (
            schema.get("pattern").and_then(Value::as_str),
            value.as_str(),
        ) {
            let digits = text
                .chars()
                .all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c));
            let hex = match p {
                "^[0-9a-f]{16}$" => text.len() == 16 && digits,
                "^([0-9a-f]{2})*$" => text.len() % 2 == 0 && digits,
                _ => panic!("{at}: a pattern this check does not know: {p}"),
            };
            if !hex {
                return Err(format!("{at}: {text:?} does not match {p}"));
            }
        }
        if let Value::Object(fields) = value {
            let empty = serde_json::Map::new();
            let props = schema
                .get("properties")
                .and_then(Value::as_object)
                .unwrap_or(&empty);
            if let Some(req) = schema.get("required").and_then(Value::as_array) {
                for r in req.iter().filter_map(Value::as_str) {
                    if !fields.contains_key(r) {
                        return Err(format!("{at}: required field `{r}` missing"));
                    }
                }
            }
            for (k, v) in fields {
                let here = format!("{at}.{k}");
                match (props.get(k), schema.get("additionalProperties")) {
                    (Some(s), _) => check(root, s, v, &here)?,
                    (None, Some(Value::Bool(false))) => {
                        return Err(format!("{at}: field `{k}` is not in the schema"));
                    }
                    (None, Some(s @ Value::Object(_))) => check(root, s, v, &here)?,
                    (None, _) => {}
                }
            }
        }
        if let (Value::Array(items), Some(s)) = (value, schema.get("items")) {
            for (i, v) in items.iter().enumerate() {
                check(root, s, v, &format!("{at}[{i}]"))?;
            }
        }
        Ok(())
    }

    fn step(realization: u64, step: u64) -> PointRecord {
        PointRecord::Step(StepRecord {
            realization,
            step,
            observables: [
                ("density".to_string(), Some(0.8 + step as f64 * 1e-3)),
                ("coordination".to_string(), None),
            ]
            .into_iter()
            .collect(),
        })
    }

    /// A tapping packing snapshot, as the model's blob type serializes it.
    fn snapshot(realization: u64) -> PointRecord {
        let snap = worker::models::tapping::model::Snapshot {
            tap: 3,
            diameter: 1.0,
            width: 12.5,
            centres: vec![[0.5, 0.5], [1.5, 0.5]],
        };
        let Value::Object(body) = serde_json::to_value(snap).unwrap() else {
            unreachable!("a struct serializes to an object")
        };
        PointRecord::Snapshot(SnapshotRecord {
            realization,
            body,
            body_schema: worker::models::ModelSpec::Tapping(Default::default()).blob_schema(),
        })
    }

    /// A file with a message on every kind of channel, written through [`RunWriter`].
    fn every_channel(path: &Path) {
        let mut w = RunWriter::create(path, &meta()).unwrap();
        let axis = [1.0, 2.0, 4.0];
        w.write_trace(0, "p0", 4, "t", &axis, &[0.5, f64::NAN, -0.0])
            .unwrap();
        w.write_ensemble(0, "p0", "density", "t", &rows(3)).unwrap();
        w.write_ensemble(0, "p0", "angle", "theta", &rows(2))
            .unwrap();
        w.write_record("tapping", 1, "xi=1", 0, &step(2, 0))
            .unwrap();
        w.write_record("tapping", 1, "xi=1", 1, &step(2, 1))
            .unwrap();
        w.write_record("tapping", 1, "xi=1", 1, &snapshot(2))
            .unwrap();
        let big = crate::accumulate::BinSums {
            n: vec![u64::MAX, 0],
            sum: vec![i128::MIN + 1, -(1 << 100)],
            sum_sq: vec![u128::MAX, 3],
        };
        w.write_unit_sums(
            &UnitSumsRecord {
                point: 0,
                first_realization: 0,
                realizations: 3,
                sums: vec![vec![Some(big.clone()), None]],
            },
            5,
        )
        .unwrap();
        w.write_unit(&unit(0), 6).unwrap();
        let blob = crate::ledger::Blob {
            realization: 4,
            step: 2,
            bytes: vec![0, 255, 16],
        };
        w.write_checkpoint(
            &crate::ledger::CheckpointRecord {
                point: 1,
                realization: 4,
                from_step: 0,
                step: 3,
                digest: 0x0123_4567_89ab_cdef,
                state: vec![1, 2, 250],
                values: vec![(0, 0, vec![5, -6]), (1, 2, vec![i64::MIN])],
                blobs: vec![blob.clone()],
            },
            7,
        )
        .unwrap();
        w.write_unit_progress(
            &crate::ledger::UnitProgress {
                point: 0,
                first_realization: 0,
                realizations: 10,
                next_realization: 2,
                digests: vec![1, u64::MAX],
                compute_ns: 12,
                sums: vec![vec![None, Some(crate::accumulate::BinSums::new(2))]],
                traces: vec![(0, vec![(0, vec![1, 2])])],
                blobs: vec![blob],
            },
            8,
        )
        .unwrap();
        w.write_sums(&SumsRecord {
            point: 0,
            observable: "density".into(),
            ensemble: big.clone(),
            batches: vec![big, crate::accumulate::BinSums::new(2)],
        })
        .unwrap();
        w.finish().unwrap();
    }

    #[test]
    fn every_message_validates_against_its_channels_derived_schema() {
        let path = temp_path("schemas");
        every_channel(&path);
        let bytes = std::fs::read(&path).unwrap();
        let mut seen: BTreeMap<String, (String, usize)> = BTreeMap::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema");
            assert_eq!(m.channel.message_encoding, "json");
            let s: Value = serde_json::from_slice(&schema.data).unwrap();
            assert_eq!(
                s["$schema"], "https://json-schema.org/draft/2020-12/schema",
                "{}",
                schema.name
            );
            assert_eq!(s["type"], "object", "{}", schema.name);
            let msg: Value = serde_json::from_slice(&m.data).unwrap();
            if let Err(e) = check(&s, &s, &msg, &m.channel.topic) {
                panic!("{}: {e}\nschema {s}\nmessage {msg}", schema.name);
            }
            seen.entry(m.channel.topic.clone())
                .or_insert((schema.name.clone(), 0))
                .1 += 1;
        }
        let names: Vec<(&str, &str)> = seen
            .iter()
            .map(|(t, (n, _))| (t.as_str(), n.as_str()))
            .collect();
        assert_eq!(
            names,
            [
                ("/checkpoint", "granular.Checkpoint"),
                ("/ensemble/p0/angle", "granular.EnsembleBin.theta"),
                ("/ensemble/p0/density", "granular.EnsembleBin.t"),
                ("/sums", "granular.Sums"),
                ("/tapping/p1/snapshot", "granular.tapping.snapshot"),
                ("/tapping/p1/step", "granular.tapping.step"),
                ("/trace/p0", "granular.Trace"),
                ("/unit_progress", "granular.UnitProgress"),
                ("/unit_sums", "granular.UnitSums"),
                ("/units", "granular.Unit"),
            ],
            "every channel kind, under the schema names old readers know"
        );
        assert_eq!(seen["/ensemble/p0/density"].1, 3);
        assert_eq!(seen["/tapping/p1/step"].1, 2);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn the_schema_check_rejects_messages_that_do_not_fit() {
        let unit_schema = serde_json::to_value(message_schema::<UnitRecord>()).unwrap();
        let good = serde_json::to_value(unit(3)).unwrap();
        assert_eq!(check(&unit_schema, &unit_schema, &good, "u"), Ok(()));
        let mut no_digests = good.clone();
        no_digests.as_object_mut().unwrap().remove("digests");
        assert!(check(&unit_schema, &unit_schema, &no_digests, "u").is_err());
        let mut bad_digest = good.clone();
        bad_digest["digests"][0] = json!("12345");
        assert!(check(&unit_schema, &unit_schema, &bad_digest, "u").is_err());
        let mut bad_type = good;
        bad_type["wall_ns"] = json!("soon");
        assert!(check(&unit_schema, &unit_schema, &bad_type, "u").is_err());

        let bin = serde_json::to_value(ensemble_schema("t")).unwrap();
        let mut required: Vec<&str> = bin["required"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_str)
            .collect();
        required.sort_unstable();
        assert_eq!(required, ["mean", "n", "sem", "t"]);
        let no_mean = json!({"t": 1.5, "sem": null, "n": 4});
        assert!(check(&bin, &bin, &no_mean, "bin").is_err());
        let ok = json!({"t": 1.5, "mean": 0.7, "sem": null, "n": 4});
        assert_eq!(check(&bin, &bin, &ok, "bin"), Ok(()));
        let other_axis = json!({"theta": 1.5, "mean": 0.7, "sem": null, "n": 4});
        assert!(check(&bin, &bin, &other_axis, "bin").is_err());
        let negative_n = json!({"t": 1.5, "mean": 0.7, "sem": 0.1, "n": -4});
        assert!(check(&bin, &bin, &negative_n, "bin").is_err());

        let PointRecord::Step(s) = step(0, 0) else {
            unreachable!()
        };
        let schema = serde_json::to_value(PointRecord::Step(s.clone()).schema("tapping")).unwrap();
        let mut missing = serde_json::to_value(&s).unwrap();
        missing.as_object_mut().unwrap().remove("density");
        assert!(check(&schema, &schema, &missing, "step").is_err());

        let PointRecord::Snapshot(snap) = snapshot(1) else {
            unreachable!()
        };
        let schema =
            serde_json::to_value(PointRecord::Snapshot(snap.clone()).schema("tapping")).unwrap();
        let good = serde_json::to_value(&snap).unwrap();
        assert_eq!(check(&schema, &schema, &good, "snapshot"), Ok(()));
        for field in ["realization", "tap", "centres"] {
            let mut missing = good.clone();
            missing.as_object_mut().unwrap().remove(field);
            assert!(
                check(&schema, &schema, &missing, "snapshot").is_err(),
                "{field}"
            );
        }
        let mut flat = good.clone();
        flat["centres"] = json!([0.5, 0.5]);
        assert!(
            check(&schema, &schema, &flat, "snapshot").is_err(),
            "centres are pairs"
        );

        let sums = serde_json::to_value(message_schema::<SumsRecord>()).unwrap();
        let bad = json!({"point": 0, "observable": "density",
                         "ensemble": {"n": [1], "sum": [0.5], "sum_sq": [1]}, "batches": []});
        assert!(
            check(&sums, &sums, &bad, "sums").is_err(),
            "a fractional sum"
        );
    }

    #[test]
    fn messages_keep_their_json_form() {
        // the bytes old readers (scripts/read_run.py, older granular) parse
        let axis_first = serde_json::to_string(&EnsembleBinMessage {
            axis: BTreeMap::from([("theta".to_string(), Some(0.25))]),
            mean: Some(-0.0),
            sem: None,
            n: 7,
        })
        .unwrap();
        assert_eq!(axis_first, r#"{"theta":0.25,"mean":-0.0,"sem":null,"n":7}"#);
        let trace = serde_json::to_string(&TraceMessage {
            realization: 2,
            values: finite_slice(&[1.0, f64::INFINITY]),
        })
        .unwrap();
        assert_eq!(trace, r#"{"realization":2,"values":[1.0,null]}"#);
        let u = serde_json::to_value(unit(1)).unwrap();
        assert_eq!(u["digests"][1], "0000000000000001");
    }
}
