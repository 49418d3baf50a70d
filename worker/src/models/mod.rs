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

pub mod contract;
pub mod fractional;
pub mod rsa;
pub mod stream_version;
pub mod tapping;

pub use contract::{
    CheckpointSink, Footprint, Model, ModelError, Observable, Progress, SampleSink, SeriesVec,
    Start, WholeRealization, digest_samples,
};

use proto::LogBins;
use proto::digest::Digest;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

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

            /// [`Model::with_snapshots`] of this point's model.
            pub fn with_snapshots(&self, every: u64) -> Result<ModelSpec, String> {
                match self {
                    $(ModelSpec::$variant(p) => {
                        <$model as Model>::with_snapshots(p, every).map(ModelSpec::$variant)
                    })+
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
