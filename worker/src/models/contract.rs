//! What a model provides to the runtime (docs/architecture.md): the [`Model`] trait, its
//! observables, the sinks its samples go to, its errors and progress. A model implements
//! this contract in its own module and is registered by one line in `models/mod.rs`; it
//! never sees the registry or the other models.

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
    /// Its unit (UDUNITS-style, as CF's `units`: `1` for a fraction, else the thing counted).
    pub unit: &'static str,
    /// What it is, in a few words (CF's `long_name`).
    pub long_name: &'static str,
    /// The bin edges of a time-binned axis (`axis` holds their geometric centres), or empty.
    pub edges: Vec<f64>,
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

    /// The parameters with a snapshot every `every` steps added (`granular replay
    /// --snapshot-every`), for a model that stores snapshots and whose seed does not depend on
    /// them; `Err` says why not (the default: the model stores none).
    fn with_snapshots(_params: &Self::Params, _every: u64) -> Result<Self::Params, String> {
        Err(format!("the {} model stores no snapshots", Self::NAME))
    }

    /// The bytes of the parameters that the seed key hashes after the variant index
    /// ([`ModelSpec::key`]): their postcard encoding. A model that gains a parameter may leave
    /// its old value out of them, so that the points it had keep their seeds.
    fn key_bytes(params: &Self::Params) -> Vec<u8> {
        postcard::to_allocvec(params).expect("parameters always serialise")
    }
}
