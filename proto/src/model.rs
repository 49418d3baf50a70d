//! The plan of a run (what every worker must know to run any unit): its parameter points,
//! each a model with parameters, time bins and a number of realizations. The model type `M` is
//! the science crate's registry of models (`worker::models::ModelSpec`); the contract only
//! fixes how a plan is framed, encoded (postcard in the hello reply, JSON in the MCAP `run`
//! metadata) and keyed for seeds.

use crate::bins::LogBins;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// One parameter point of a run: a model with parameters, its time bins, and how many
/// realizations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointSpec<M> {
    /// Human-readable label, unique within the run (`gamma=3/7`, `gamma=3/2->3/7@1e4`).
    pub label: String,
    /// The model and its parameters.
    pub model: M,
    /// Time bins of this point's time-resolved observables (`None` for a model whose axis is
    /// its own, such as taps). Points may differ: by default each fractional point runs to its
    /// own relaxation time.
    pub bins: Option<LogBins>,
    /// Number of realizations (≥ 1).
    pub realizations: u64,
    /// Checkpoint a realization every this many of the model's steps (taps), 0: never (a
    /// realization short enough to run whole; the realization boundary is then its
    /// checkpoint). Not part of the seed: any interval gives the same results.
    #[serde(default)]
    pub checkpoint_every: u64,
}

/// Everything a worker needs to run any unit of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan<M> {
    /// Master seed: the ChaCha20 key of every realization's stream.
    pub master_seed: u64,
    /// Parameter points.
    pub points: Vec<PointSpec<M>>,
    /// Whether workers keep per-realization values for `/trace/...` channels (they are always
    /// streamed; the coordinator decides whether to store them).
    pub traces: bool,
}

impl<M: Serialize + DeserializeOwned> Plan<M> {
    /// Postcard encoding, as sent in the hello reply.
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_allocvec(self).expect("a plan always serialises")
    }

    /// Decodes [`Plan::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(bytes)
    }
}

/// Stable 64-bit key of a parameter point's model parameters (FNV-1a of their postcard bytes):
/// it does not depend on the point's position in the sweep. The bytes are those of the model
/// enum: its variant index, then the parameters. The seed derivation uses the registry's
/// `ModelSpec::seed_key` (worker), which is this key for every model that hashes all its
/// parameters, and lets a model leave out a parameter added later at its old value (RSA's
/// `text` convention), so that old points keep their seeds.
pub fn model_key<M: Serialize>(model: &M) -> u64 {
    let bytes = postcard::to_allocvec(model).expect("a model always serialises");
    let mut d = crate::digest::Digest::default();
    d.bytes(&bytes);
    d.finish()
}
