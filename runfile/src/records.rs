//! The run file's message types (one Rust type per channel's message), their topics and JSON
//! forms.

use super::error::McapLogError;
use super::schema::{flatten_into, message_schema, name_properties};
use crate::domain::accumulate::BinSums;
use std::collections::BTreeMap;

use schemars::{JsonSchema, Schema};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

/// Name of the metadata record that describes the run.
pub const RUN_METADATA: &str = "run";
/// Name of the metadata record that lists each point's parameters as plain fields
/// ([`crate::writer::parameter_fields`]).
pub const PARAMETERS_METADATA: &str = "parameters";
/// Name of the metadata record that describes each point's observables
/// ([`crate::writer::RunWriter::write_observables`]).
pub const OBSERVABLES_METADATA: &str = "observables";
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
    pub ensemble: crate::domain::accumulate::BinSums,
    /// Sums per batch (realization r in batch r mod 16).
    pub batches: Vec<crate::domain::accumulate::BinSums>,
}

/// Topic of the per-unit exact sums ([`UnitSumsRecord`]).
pub const UNIT_SUMS_TOPIC: &str = "/unit_sums";

/// Topic of the checkpoints of realizations in progress ([`crate::records::CheckpointRecord`]).
pub const CHECKPOINT_TOPIC: &str = "/checkpoint";

/// Topic of the progress of units not yet committed ([`crate::records::UnitProgress`]).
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
    pub sums: Vec<Vec<Option<crate::domain::accumulate::BinSums>>>,
}

/// Topic of the stopping record of a `--target-sem` or `--target-fit` run ([`TargetRecord`]).
pub const TARGET_TOPIC: &str = "/target";

/// Where and why one point of a `--target-sem` or `--target-fit` run stopped, as logged on
/// [`TARGET_TOPIC`] at the end of the run (one message per point). Its units are the point's
/// first `units` units, `realizations` realizations from realization 0 (of its shard block):
/// the smallest such prefix whose ensemble of `observable` meets the target — its largest
/// standard error over the bins ≤ `target_sem`, or every parameter of `fit` met — or the
/// whole cap when none does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular target stop")]
pub struct TargetRecord {
    /// The parameter point.
    pub point: u32,
    /// The point's label.
    pub label: String,
    /// The observable the target applies to.
    pub observable: String,
    /// The target of `--target-sem`: the largest standard error allowed over the
    /// observable's bins (`null` for a fit target).
    pub target_sem: Option<f64>,
    /// Realizations the point could have used (`--realizations`, `--lattices`, `--replicas`).
    pub cap: u64,
    /// Realizations in its ensemble (the committed prefix it stopped at).
    pub realizations: u64,
    /// Units in that prefix.
    pub units: u64,
    /// The largest standard error over the observable's bins that the ensemble reached
    /// (`null` when some bin has fewer than two values).
    pub sem: Option<f64>,
    /// Whether the target was met (`sem` ≤ `target_sem`, or every parameter of `fit` met;
    /// false: the cap was reached first).
    pub reached: bool,
    /// For a `--target-fit` run, its parameters where the point stopped (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<Vec<ParamStop>>,
}

/// One parameter of a `--target-fit` run's fit where its point stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ParamStop {
    /// The parameter (a name of the Mittag-Leffler law: rho_inf, delta_rho, tau, alpha).
    pub name: String,
    /// Its estimate on the stopping prefix (`null` when the curve could not be fitted).
    pub value: Option<f64>,
    /// Its status: `determined`, `at bound` or `undetermined`.
    pub status: String,
    /// The half-width of its 68 % interval (`null` when unknown).
    pub half_width: Option<f64>,
    /// The largest half-width the target allows at this estimate (`null` for a relative
    /// target without an estimate).
    pub allowed: Option<f64>,
    /// Whether it meets the target (determined and no wider than allowed).
    pub met: bool,
}

/// Topic of the events of the run's workers ([`WorkerEvent`]).
pub const WORKERS_TOPIC: &str = "/workers";

/// What happened to a worker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WorkerEventKind {
    /// It held work and said nothing past the stall limit: killed and replaced.
    Stalled,
    /// It exited with an error or was killed from outside: replaced.
    Died,
}

/// A worker that stalled or died, as logged on [`WORKERS_TOPIC`] when the coordinator
/// notices (its units go back to the queue and continue from their last checkpoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular worker event")]
pub struct WorkerEvent {
    /// The worker's index in the run (replacements get new ones).
    pub worker: u32,
    /// What happened.
    pub event: WorkerEventKind,
    /// For a stall: how long it had been silent (s).
    pub silent_s: Option<f64>,
    /// For a stall: the limit in force (s).
    pub limit_s: Option<f64>,
    /// Units it held, returned to the queue.
    pub units_returned: u64,
    /// Its exit status, or what was done.
    pub description: String,
}

/// Topic of the per-unit records.
pub const UNITS_TOPIC: &str = "/units";

/// The MCAP file magic, which also ends a finished file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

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
    /// The source revision of the program that wrote the file (`git describe --always
    /// --dirty` at build time: a `-dirty` suffix says the tree had uncommitted changes);
    /// `None` in files written before it was recorded.
    pub source_revision: Option<String>,
}

impl RunMeta {
    pub(crate) fn to_fields(&self) -> Result<BTreeMap<String, String>, McapLogError> {
        let mut m = BTreeMap::new();
        m.insert("config".into(), serde_json::to_string(&self.config)?);
        m.insert("master_seed".into(), self.master_seed.to_string());
        m.insert("program_version".into(), self.program_version.clone());
        m.insert("protocol_version".into(), self.protocol_version.to_string());
        m.insert("run_id".into(), self.run_id.clone());
        m.insert("started".into(), self.started.clone());
        // the same instant for people and tools that read dates (not read back: `started` is)
        if let Ok(ns) = self.started.parse::<u64>() {
            m.insert("started_utc".into(), crate::domain::input::utc_iso(ns));
        }
        m.insert("command_line".into(), self.command_line.clone());
        if let Some(rev) = &self.source_revision {
            m.insert("source_revision".into(), rev.clone());
        }
        Ok(m)
    }

    pub(crate) fn from_fields(f: &BTreeMap<String, String>) -> Result<Self, String> {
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
            source_revision: f.get("source_revision").cloned(),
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

impl From<crate::domain::curve::Row> for EnsembleRow {
    fn from(r: crate::domain::curve::Row) -> Self {
        EnsembleRow {
            axis: r.axis,
            mean: r.mean,
            sem: r.sem,
            n: r.n,
        }
    }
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

/// `Some(x)` for a finite `x`, else `None` (JSON `null`: JSON has no NaN or infinity).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

pub(crate) fn finite_slice(xs: &[f64]) -> Vec<Option<f64>> {
    xs.iter().map(|&x| finite(x)).collect()
}

pub(crate) fn jf_from(v: Option<&Value>) -> Option<f64> {
    match v? {
        Value::Null => Some(f64::NAN),
        v => v.as_f64(),
    }
}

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
    /// The realization (replica) the record belongs to.
    pub fn realization(&self) -> u64 {
        match self {
            PointRecord::Step(s) => s.realization,
            PointRecord::Snapshot(s) => s.realization,
        }
    }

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
    pub(crate) fn schema(&self, model: &str) -> Schema {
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

    pub(crate) fn to_json(&self) -> Result<Vec<u8>, serde_json::Error> {
        match self {
            PointRecord::Step(s) => serde_json::to_vec(s),
            PointRecord::Snapshot(s) => serde_json::to_vec(s),
        }
    }
}

/// An opaque per-step record of a realization (a packing snapshot), reassembled from its
/// chunks.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Blob {
    /// Realization index.
    pub realization: u64,
    /// The model's step index (a tap).
    pub step: u64,
    /// The record's bytes (the model's encoding; hex in JSON).
    #[serde(with = "hex_bytes")]
    #[schemars(with = "String", pattern(r"^([0-9a-f]{2})*$"))]
    pub bytes: Vec<u8>,
}

/// A realization's checkpoint as the run file keeps it: the part of the realization since its
/// previous checkpoint (`from_step`; 0 for its first) up to this one (`step`), and the state
/// to continue from. The records of a realization from step 0 on, chained by their steps, hold
/// everything it sent before its last checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular checkpoint")]
pub struct CheckpointRecord {
    /// Parameter point.
    pub point: u32,
    /// Realization index.
    pub realization: u64,
    /// Step of the previous checkpoint of the realization (0: this record starts at its
    /// beginning).
    pub from_step: u64,
    /// Steps done at this checkpoint.
    pub step: u64,
    /// Digest of everything the realization sent before this checkpoint (16 hex digits).
    #[serde(with = "hex_u64")]
    #[schemars(with = "String", pattern(r"^[0-9a-f]{16}$"))]
    pub digest: u64,
    /// The model's postcard-encoded state (hex in JSON).
    #[serde(with = "hex_bytes")]
    #[schemars(with = "String", pattern(r"^([0-9a-f]{2})*$"))]
    pub state: Vec<u8>,
    /// Samples sent since `from_step`: (observable, first bin, quantised values).
    pub values: Vec<(u32, u32, Vec<i64>)>,
    /// Blobs sent since `from_step`.
    pub blobs: Vec<Blob>,
}

impl CheckpointRecord {
    /// The envelope a worker continues from.
    pub fn envelope(&self) -> proto::Checkpoint {
        proto::Checkpoint {
            step: self.step,
            digest: self.digest,
            state: self.state.clone(),
        }
    }

    /// Joins the chain of one realization's records (in any order, duplicates allowed) into
    /// one record from step 0 to the latest checkpoint that the chain reaches; `None` if no
    /// record starts at step 0.
    pub fn join(records: &[&CheckpointRecord]) -> Option<CheckpointRecord> {
        let mut by_from: std::collections::BTreeMap<u64, &CheckpointRecord> =
            std::collections::BTreeMap::new();
        for r in records {
            if r.step > r.from_step {
                by_from.entry(r.from_step).or_insert(r);
            }
        }
        let mut joined = (*by_from.get(&0)?).clone();
        while let Some(next) = by_from.get(&joined.step) {
            joined.values.extend(next.values.iter().cloned());
            joined.blobs.extend(next.blobs.iter().cloned());
            joined.step = next.step;
            joined.digest = next.digest;
            joined.state = next.state.clone();
        }
        Some(joined)
    }
}

/// A unit's checkpoint (its point's `checkpoint_every` K > 0): after every K completed
/// realizations of a unit not yet committed, everything the unit has completed — its exact
/// sums so far, digests, traces and blobs — as the run file keeps it. The latest record of a
/// unit supersedes the earlier ones.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "granular unit progress")]
pub struct UnitProgress {
    /// Parameter point.
    pub point: u32,
    /// The unit's first realization.
    pub first_realization: u64,
    /// The unit's realizations.
    pub realizations: u64,
    /// The first realization not completed.
    pub next_realization: u64,
    /// Digests of the completed realizations, in order (16 hex digits each).
    #[serde(with = "hex_digests")]
    #[schemars(with = "Vec<String>", inner(pattern(r"^[0-9a-f]{16}$")))]
    pub digests: Vec<u64>,
    /// Their compute time (ns).
    pub compute_ns: u64,
    /// Their exact sums per observable and batch (as [`Committed::sums`]).
    pub sums: Vec<Vec<Option<BinSums>>>,
    /// Their series, when the run keeps them: (realization, [(observable, quanta)]).
    pub traces: Vec<(u64, Vec<(u32, Vec<i64>)>)>,
    /// Their blobs.
    pub blobs: Vec<Blob>,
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
