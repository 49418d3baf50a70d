//! The model seam: the [`Model`] trait every model implements, and the one registry
//! ([`ModelSpec`]) that the plan, the worker, the CLI and the reports go through.
//!
//! A model is its module, one line in [`registry!`] below, and its settings struct on the
//! coordinator side. A realization is a [`Model::State`] made by [`Model::start`] from the
//! point's parameters and the realization's random stream, and advanced by [`Model::advance`]
//! in slices of at most `budget` steps; each slice writes its output to a [`SampleSink`] as it
//! goes (binned samples, per-step records as samples on a step axis) and never knows where it
//! goes (iceoryx2, a test vector, the replay digest). The state is serialisable, random stream
//! position included, so a long realization can be checkpointed between slices.
//!
//! Values travel as `i64` quanta: the physical value is `offset + quantum · q`. Integral
//! observables (N_d of the fractional model, the dimer count of RSA) are sent exactly, so the
//! coordinator's integer accumulators make ensemble averages exact and order-independent.

pub mod fractional;
pub mod rsa;
pub mod tapping;

use proto::LogBins;
use proto::digest::Digest;
use rand_chacha::ChaCha20Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// One observable of a model at a parameter point: its axis and how its quanta map to values.
#[derive(Debug, Clone, PartialEq)]
pub struct Observable {
    /// Name used in channel names (`density`, `coverage`, `t_theta`).
    pub name: &'static str,
    /// Name of the axis (`t` for time bins, `theta` for coverage levels, `tap` for taps).
    pub axis_name: &'static str,
    /// Axis values, one per bin (for time bins: the geometric centres).
    pub axis: Vec<f64>,
    /// Value of one quantum.
    pub quantum: f64,
    /// Value of quantum 0.
    pub offset: f64,
    /// Whether the observable relaxes in time (or taps) towards a steady state, so that
    /// `granular fit` fits the relaxation laws to it.
    pub relaxes: bool,
}

impl Observable {
    /// Physical value of `q` quanta.
    pub fn value(&self, q: f64) -> f64 {
        self.offset + self.quantum * q
    }

    /// Physical values of a realization's quanta; [`proto::wire::ABSENT`] becomes NaN.
    pub fn physical(&self, quanta: &[i64]) -> Vec<f64> {
        quanta
            .iter()
            .map(|&q| {
                if q == proto::wire::ABSENT {
                    f64::NAN
                } else {
                    self.value(q as f64)
                }
            })
            .collect()
    }
}

/// Where a realization writes its values.
pub trait SampleSink {
    /// Values of observable `observable` (index into the point's observables) for the bins
    /// `first_bin..first_bin + values.len()`. Each bin of each observable is written once;
    /// an observable's bins arrive in increasing order, whole series or a few bins at a time.
    fn samples(&mut self, observable: u32, first_bin: u32, values: &[i64]);

    /// An opaque record of step `step` (a packing snapshot); sinks that keep no blobs drop it.
    fn blob(&mut self, _step: u64, _bytes: &[u8]) {}

    /// The whole series of one observable at once.
    fn series(&mut self, observable: u32, values: &[i64]) {
        self.samples(observable, 0, values);
    }
}

/// A sink that also takes a realization's checkpoints (the worker's: it sends them to the
/// coordinator with the digest of what was sent before).
pub trait CheckpointSink: SampleSink {
    /// The realization has done `step` steps; `state` is its postcard-encoded
    /// [`Model::State`]. Everything sampled so far belongs to the checkpoint.
    fn checkpoint(&mut self, step: u64, state: &[u8]) -> Result<(), ModelError>;
}

/// Where a realization starts: afresh from its random stream, or from a checkpoint.
#[derive(Debug)]
pub enum Start<'a> {
    /// Step 0, from the realization's random stream.
    Fresh(Box<ChaCha20Rng>),
    /// After `step` steps, from the postcard-encoded state of a [`CheckpointSink::checkpoint`].
    Resume {
        /// Steps done.
        step: u64,
        /// The model's state.
        state: &'a [u8],
    },
}

/// Feeds one [`SampleSink::samples`] call into a realization's digest: the observable index
/// when its series starts (bin 0), then the values. The worker, the coordinator's ledger and
/// `replay` all digest through this, so the digest does not depend on how a series was cut.
pub fn digest_samples(d: &mut Digest, observable: u32, first_bin: u32, values: &[i64]) {
    if first_bin == 0 {
        d.bytes(&observable.to_le_bytes());
    }
    for &v in values {
        d.value(v);
    }
}

/// Collects the series of one realization (tests, replay), one entry per observable in the
/// order the observables first appear.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct SeriesVec(pub Vec<(u32, Vec<i64>)>);

impl SampleSink for SeriesVec {
    fn samples(&mut self, observable: u32, first_bin: u32, values: &[i64]) {
        match self.0.iter_mut().find(|(o, _)| *o == observable) {
            Some((_, v)) => {
                v.truncate(first_bin as usize);
                v.extend_from_slice(values);
            }
            None => {
                let mut v = vec![proto::wire::ABSENT; first_bin as usize];
                v.extend_from_slice(values);
                self.0.push((observable, v));
            }
        }
    }
}

/// What one realization of a point needs in memory, estimated from its sizes without
/// allocating anything, so that the coordinator can refuse a run the machine cannot hold
/// before any work starts (see `coordinator::runtime::memory`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Footprint {
    /// Peak bytes of one realization in a worker: its state, scratch and series (measured peak
    /// resident sizes, rounded up; see each model's [`Model::footprint`]).
    pub realization_bytes: u64,
    /// Bins of all the point's observables together: the coordinator keeps exact sums (and
    /// writes tables) per bin.
    pub bins: u64,
    /// The size that sets `realization_bytes`, for messages: "1000 disks (1 KiB each)".
    pub size: String,
}

/// Errors of a model run.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The parameters cannot be run (they passed the coordinator's validation, so this is a
    /// bug or a version mismatch).
    #[error("invalid parameters: {0}")]
    InvalidParameters(String),
    /// A checkpointed state could not be encoded or decoded.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The simulation reached a state it cannot continue from (non-finite values, overlaps).
    #[error("simulation failed: {0}")]
    Failed(String),
}

/// The state of a model whose realization is short and runs whole in one
/// [`Model::advance`]: its random stream, and whether it has run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WholeRealization {
    rng: ChaCha20Rng,
    done: bool,
}

impl WholeRealization {
    /// A realization not yet run.
    pub fn new(rng: ChaCha20Rng) -> Self {
        Self { rng, done: false }
    }

    /// Runs `realization` on the time bins (once; later calls do nothing): the body of
    /// [`Model::advance`] for models with time bins that run a realization whole.
    pub fn run_once(
        &mut self,
        bins: Option<&LogBins>,
        realization: impl FnOnce(&LogBins, &mut ChaCha20Rng) -> Result<(), ModelError>,
    ) -> Result<Progress, ModelError> {
        if !self.done {
            let bins = bins.ok_or_else(|| ModelError::InvalidParameters("no time bins".into()))?;
            realization(bins, &mut self.rng)?;
            self.done = true;
        }
        Ok(Progress::Done)
    }
}

/// What [`Model::advance`] left to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// More steps remain: call `advance` again.
    More,
    /// The realization is complete; every observable's every bin has been written.
    Done,
}

/// A model: parameters, observables, a serialisable state, and how to advance it.
pub trait Model {
    /// Name on the command line, in file names and in the plan (`fractional`).
    const NAME: &'static str;
    /// Parameters of one point. `Default` is the thesis's values.
    type Params: Clone + Debug + PartialEq + Default + Serialize + DeserializeOwned;
    /// Everything of a realization between two slices, random stream included.
    type State: Serialize + DeserializeOwned;

    /// Checks a point's parameters with its time bins (`None` for models without time bins);
    /// the message names the parameter and its allowed range.
    fn validate(params: &Self::Params, bins: Option<&LogBins>) -> Result<(), String>;

    /// An estimate of the memory of one realization and of the point's bins, from the sizes
    /// alone (nothing is allocated: the sizes may be absurd).
    fn footprint(params: &Self::Params, bins: Option<&LogBins>) -> Footprint;

    /// The point's observables, in the order their indices are used.
    fn observables(params: &Self::Params, bins: Option<&LogBins>) -> Vec<Observable>;

    /// A realization's initial state from its random stream.
    fn start(
        params: &Self::Params,
        bins: Option<&LogBins>,
        rng: ChaCha20Rng,
    ) -> Result<Self::State, ModelError>;

    /// Advances by at most `budget` of the model's steps (its unit of work: a tap, or the whole
    /// realization for models whose realizations are short), writing output as it goes.
    fn advance(
        params: &Self::Params,
        bins: Option<&LogBins>,
        state: &mut Self::State,
        budget: u64,
        sink: &mut dyn SampleSink,
    ) -> Result<Progress, ModelError>;

    /// Whether a realization's values are per-step records (one value per step of every
    /// observable, as a tap's observables): the run file then keeps each realization's series
    /// as step records, not only the ensemble.
    const STEP_RECORDS: bool = false;

    /// The default checkpoint interval in steps (`PointSpec::checkpoint_every`; 0: the
    /// realization is short and runs whole, its boundary is its checkpoint).
    const CHECKPOINT_EVERY: u64 = 0;

    /// The JSON form of a blob this model emitted (for the run file).
    fn blob_json(_bytes: &[u8]) -> Result<serde_json::Value, ModelError> {
        Err(ModelError::Failed(format!(
            "the {} model emits no blobs",
            Self::NAME
        )))
    }

    /// The JSON Schema of [`Model::blob_json`]'s output, derived from the blob's type (the run
    /// file's snapshot channel names its fields with it); `None` for a model without blobs.
    fn blob_schema() -> Option<schemars::Schema> {
        None
    }

    /// The exact ensemble mean of observable `observable` at axis value `x`, where the model
    /// knows one (the reports print the z-score against it).
    fn exact_mean(_params: &Self::Params, _observable: usize, _x: f64) -> Option<f64> {
        None
    }

    /// The bytes of the parameters that the seed key hashes after the variant index
    /// ([`ModelSpec::key`]): their postcard encoding. A model that gains a parameter may leave
    /// its old value out of them, so that the points it had keep their seeds.
    fn key_bytes(params: &Self::Params) -> Vec<u8> {
        postcard::to_allocvec(params).expect("parameters always serialise")
    }
}

/// The registry: one line per model, `Variant => model type`. The variant order is part of
/// the seed derivation (the model key hashes the variant index): append, never reorder.
macro_rules! registry {
    ($($variant:ident => $model:ty),+ $(,)?) => {
        /// A model and its parameters at one parameter point.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(rename_all = "lowercase")]
        pub enum ModelSpec {
            $(
                #[doc = concat!("The `", stringify!($variant), "` model.")]
                $variant(<$model as Model>::Params),
            )+
        }

        /// The registered models' names, in registry order.
        pub const MODEL_NAMES: &[&str] = &[$(<$model as Model>::NAME),+];

        impl ModelSpec {
            /// The model's name as used on the command line and in file names.
            pub fn name(&self) -> &'static str {
                match self {
                    $(ModelSpec::$variant(_) => <$model as Model>::NAME,)+
                }
            }

            /// [`Model::validate`] of this point's model.
            pub fn validate(&self, bins: Option<&LogBins>) -> Result<(), String> {
                match self {
                    $(ModelSpec::$variant(p) => <$model as Model>::validate(p, bins),)+
                }
            }

            /// [`Model::footprint`] of this point's model.
            pub fn footprint(&self, bins: Option<&LogBins>) -> Footprint {
                match self {
                    $(ModelSpec::$variant(p) => <$model as Model>::footprint(p, bins),)+
                }
            }

            /// [`Model::observables`] of this point's model.
            pub fn observables(&self, bins: Option<&LogBins>) -> Vec<Observable> {
                match self {
                    $(ModelSpec::$variant(p) => <$model as Model>::observables(p, bins),)+
                }
            }

            /// [`Model::STEP_RECORDS`] of this point's model.
            pub fn step_records(&self) -> bool {
                match self {
                    $(ModelSpec::$variant(_) => <$model as Model>::STEP_RECORDS,)+
                }
            }

            /// [`Model::STEP_RECORDS`] of the model named `name` (false for an unknown name).
            pub fn keeps_series(name: &str) -> bool {
                $(if name == <$model as Model>::NAME {
                    return <$model as Model>::STEP_RECORDS;
                })+
                false
            }

            /// [`Model::CHECKPOINT_EVERY`] of this point's model.
            pub fn default_checkpoint_every(&self) -> u64 {
                match self {
                    $(ModelSpec::$variant(_) => <$model as Model>::CHECKPOINT_EVERY,)+
                }
            }

            /// [`Model::blob_json`] of this point's model.
            pub fn blob_json(&self, bytes: &[u8]) -> Result<serde_json::Value, ModelError> {
                match self {
                    $(ModelSpec::$variant(_) => <$model as Model>::blob_json(bytes),)+
                }
            }

            /// [`Model::blob_schema`] of this point's model.
            pub fn blob_schema(&self) -> Option<schemars::Schema> {
                match self {
                    $(ModelSpec::$variant(_) => <$model as Model>::blob_schema(),)+
                }
            }

            /// The seed key of this point's parameters: FNV-1a of the variant index (postcard
            /// varint) and [`Model::key_bytes`] — by default the bytes of
            /// `proto::model::model_key` of the whole enum.
            pub fn key(&self) -> u64 {
                let (index, bytes) = match self {
                    $(ModelSpec::$variant(p) => (
                        ModelSpec::index_of(<$model as Model>::NAME),
                        <$model as Model>::key_bytes(p),
                    ),)+
                };
                let mut d = Digest::default();
                d.bytes(&postcard::to_allocvec(&index).expect("an index serialises"));
                d.bytes(&bytes);
                d.finish()
            }

            fn index_of(name: &str) -> u32 {
                MODEL_NAMES.iter().position(|&n| n == name).expect("a registered model") as u32
            }

            /// [`Model::exact_mean`] of this point's model.
            pub fn exact_mean(&self, observable: usize, x: f64) -> Option<f64> {
                match self {
                    $(ModelSpec::$variant(p) => <$model as Model>::exact_mean(p, observable, x),)+
                }
            }

            /// Runs the first `steps` steps of a realization from its random stream.
            pub fn run_steps(
                &self,
                bins: Option<&LogBins>,
                rng: ChaCha20Rng,
                steps: u64,
                sink: &mut dyn SampleSink,
            ) -> Result<(), ModelError> {
                match self {
                    $(ModelSpec::$variant(p) => {
                        let mut state = <$model as Model>::start(p, bins, rng)?;
                        <$model as Model>::advance(p, bins, &mut state, steps, sink).map(|_| ())
                    })+
                }
            }

            /// Runs a realization to its end from `start`, handing its state to
            /// [`CheckpointSink::checkpoint`] every `every` steps (0: never) while steps remain.
            pub fn run_checkpointed(
                &self,
                bins: Option<&LogBins>,
                start: Start<'_>,
                every: u64,
                sink: &mut dyn CheckpointSink,
            ) -> Result<(), ModelError> {
                match self {
                    $(ModelSpec::$variant(p) => run_checkpointed::<$model>(p, bins, start, every, sink),)+
                }
            }

            /// Runs one realization to its end from its random stream.
            pub fn run(
                &self,
                bins: Option<&LogBins>,
                rng: ChaCha20Rng,
                sink: &mut dyn SampleSink,
            ) -> Result<(), ModelError> {
                match self {
                    $(ModelSpec::$variant(p) => run_to_end::<$model>(p, bins, rng, sink),)+
                }
            }
        }
    };
}

registry! {
    Fractional => fractional::Fractional,
    Rsa => rsa::Rsa,
    Tapping => tapping::model::Tapping,
}

/// One parameter point of a run.
pub type PointSpec = proto::PointSpec<ModelSpec>;
/// Everything a worker needs to run any unit of a run.
pub type Plan = proto::Plan<ModelSpec>;

fn run_to_end<M: Model>(
    params: &M::Params,
    bins: Option<&LogBins>,
    rng: ChaCha20Rng,
    sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    let mut state = M::start(params, bins, rng)?;
    while M::advance(params, bins, &mut state, u64::MAX, sink)? == Progress::More {}
    Ok(())
}

fn run_checkpointed<M: Model>(
    params: &M::Params,
    bins: Option<&LogBins>,
    start: Start<'_>,
    every: u64,
    sink: &mut dyn CheckpointSink,
) -> Result<(), ModelError> {
    let (mut state, mut step) = match start {
        Start::Fresh(rng) => (M::start(params, bins, *rng)?, 0),
        Start::Resume { step, state } => (
            postcard::from_bytes::<M::State>(state).map_err(|e| {
                ModelError::Checkpoint(format!("cannot decode a {} state: {e}", M::NAME))
            })?,
            step,
        ),
    };
    let budget = if every == 0 { u64::MAX } else { every };
    while M::advance(params, bins, &mut state, budget, &mut *sink)? == Progress::More {
        step = step.saturating_add(budget);
        let bytes = postcard::to_allocvec(&state).map_err(|e| {
            ModelError::Checkpoint(format!("cannot encode a {} state: {e}", M::NAME))
        })?;
        sink.checkpoint(step, &bytes)?;
    }
    Ok(())
}

/// The observables of a point, in the order their indices are used.
pub fn observables(point: &PointSpec) -> Vec<Observable> {
    point.model.observables(point.bins.as_ref())
}

/// Runs realization `realization` of point `point` of `plan`, writing to `sink`.
pub fn run_realization(
    plan: &Plan,
    point: usize,
    realization: u64,
    sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    let spec = plan
        .points
        .get(point)
        .ok_or_else(|| ModelError::InvalidParameters(format!("no point {point}")))?;
    let rng = realization_rng(plan, spec, realization);
    spec.model.run(spec.bins.as_ref(), rng, sink)
}

/// The random stream of a realization: depends only on the master seed, the point's model
/// parameters and the realization index.
pub fn realization_rng(plan: &Plan, spec: &PointSpec, realization: u64) -> ChaCha20Rng {
    proto::seed::realization_rng(plan.master_seed, spec.model.key(), realization)
}
