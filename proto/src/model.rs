//! Model parameters of one parameter point, and the plan of a run (what every worker must know
//! to run any unit). Serialised with postcard in the hello reply and in full (JSON) into the
//! MCAP `run` metadata.

use crate::LogBins;
use serde::{Deserialize, Serialize};

/// Estimator of a realization's value in a time bin (SPEC §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// ρ at the bin's geometric centre: its ensemble mean is exactly the Mittag-Leffler law.
    #[default]
    Point,
    /// Mean of the densities recorded at the event times inside the bin (event-weighted, biased;
    /// an empty bin repeats the previous bin's value). What the thesis's program computed.
    Thesis,
}

/// A change of the control parameter γ at time `t_w` (thesis §8.3): γ = `gamma_from` while the
/// clock is ≤ `t_w`, `gamma_to` afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Switch {
    /// γ before the switch (> 0).
    pub gamma_from: f64,
    /// γ after the switch (> 0).
    pub gamma_to: f64,
    /// Switch time t_w (> 0, model time units).
    pub t_w: f64,
}

/// Parameters of the fractional two-state compaction model (SPEC §1) at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FractionalParams {
    /// Number of objects N (≥ 1). Thesis: 100.
    pub objects: u32,
    /// Length ratio a/b = ρ_u/ρ_d, in (0, 1). Thesis: 1/3.
    pub ratio: f64,
    /// Total fractional rate ω (> 0); the waiting-time scale is ν = (N·ω)^(−1/α). Thesis: 1e-2.
    pub omega: f64,
    /// Control parameter γ = p_ud/p_du (> 0) from t = 0 (γ_1 when `switch` is set).
    pub gamma: f64,
    /// Optional intensity switch γ → `switch.gamma_to` at `switch.t_w`.
    pub switch: Option<Switch>,
    /// How a realization's value in a bin is estimated.
    pub estimator: Estimator,
}

impl FractionalParams {
    /// The thesis's parameters (N = 100, a/b = 1/3, ω = 1e-2, point estimator, no switch) at
    /// intensity `gamma`.
    pub fn thesis(gamma: f64) -> Self {
        Self {
            objects: 100,
            ratio: 1.0 / 3.0,
            omega: 1e-2,
            gamma,
            switch: None,
            estimator: Estimator::Point,
        }
    }
}

/// Parameters of reversible random sequential adsorption of dimers (SPEC §2) at one point.
///
/// The protocol is kept as its validated textual form; the worker parses it into its schedule
/// (`worker::models::rsa::parse_protocol`, `validate`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RsaParams {
    /// Lattice size L (sites, periodic, 3 ≤ L < 2^32 − 1). Thesis: 1e5.
    pub lattice: u64,
    /// Desorption-probability protocol, in the CLI's syntax: `const:P`,
    /// `step:P0..P1/DP@DT`, `linear:P0..P1@T1+DT`, `density[:P1,P2,LAMBDA[,PI]]`.
    pub protocol: String,
    /// `literal` (attempt by attempt) or `fast` (rejection-free).
    pub algorithm: String,
    /// Coverage θ_start in [0, 1] whose first passage starts a stepwise protocol's steps and
    /// switches the density-controlled protocol from its initial P_des to P_min(θ); unused by
    /// `const` and `linear`.
    pub theta_start: f64,
}

/// The model and its parameters at one parameter point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelSpec {
    /// Fractional two-state model.
    Fractional(FractionalParams),
    /// Reversible RSA of dimers.
    Rsa(RsaParams),
}

impl ModelSpec {
    /// The model's name as used on the command line and in file names.
    pub fn name(&self) -> &'static str {
        match self {
            ModelSpec::Fractional(_) => "fractional",
            ModelSpec::Rsa(_) => "rsa",
        }
    }
}

/// One parameter point of a run: a model with parameters, its time bins, and how many
/// realizations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointSpec {
    /// Human-readable label, unique within the run (`gamma=3/7`, `gamma=3/2->3/7@1e4`).
    pub label: String,
    /// The model and its parameters.
    pub model: ModelSpec,
    /// Time bins of this point's time-resolved observables. Points may differ: by default each
    /// fractional point runs to its own relaxation time.
    pub bins: LogBins,
    /// Number of realizations (≥ 1).
    pub realizations: u64,
}

/// Everything a worker needs to run any unit of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Master seed: the ChaCha20 key of every realization's stream.
    pub master_seed: u64,
    /// Parameter points.
    pub points: Vec<PointSpec>,
    /// Whether workers keep per-realization values for `/trace/...` channels (they are always
    /// streamed; the coordinator decides whether to store them).
    pub traces: bool,
}

impl Plan {
    /// Postcard encoding, as sent in the hello reply.
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_allocvec(self).expect("a plan always serialises")
    }

    /// Decodes [`Plan::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(bytes)
    }
}

/// Stable 64-bit key of a parameter point's model parameters (FNV-1a of their postcard bytes),
/// used in seed derivation: it does not depend on the point's position in the sweep.
pub fn model_key(model: &ModelSpec) -> u64 {
    let bytes = postcard::to_allocvec(model).expect("a model always serialises");
    let mut d = crate::digest::Digest::default();
    d.bytes(&bytes);
    d.finish()
}
