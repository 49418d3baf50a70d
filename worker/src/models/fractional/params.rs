//! The fractional model's parameters at one point, and the relations between them (the order
//! α of an intensity γ, the waiting-time scale ν): docs/fractional.md#parameters.

use super::stream::StreamVersion;
use serde::{Deserialize, Serialize};

/// Estimator of a realization's value in a time bin
/// (docs/fractional.md#estimators-of-a-bins-value).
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

/// Parameters of the fractional two-state compaction model (docs/fractional.md#parameters) at
/// one point.
/// `Default` is the thesis's figure 8.2.2 at γ = 1 (α = 1/2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FractionalParams {
    /// Number of objects N (≥ 1). Default 100 (thesis).
    pub objects: u32,
    /// Length ratio a/b = ρ_u/ρ_d, in (0, 1), dimensionless. Default 1/3 (thesis).
    pub ratio: f64,
    /// Total fractional rate ω (> 0, per time unit^α); the waiting-time scale is
    /// ν = (N·ω)^(−1/α). Default 1e-2 (thesis).
    pub omega: f64,
    /// Control parameter γ = p_ud/p_du (> 0, dimensionless) from t = 0 (γ_1 when `switch` is
    /// set); α = γ/(1 + γ). Default 1.
    pub gamma: f64,
    /// Optional intensity switch γ → `switch.gamma_to` at `switch.t_w`. Default none.
    pub switch: Option<Switch>,
    /// How a realization's value in a bin is estimated. Default `point`.
    pub estimator: Estimator,
    /// The version of the realizations' random streams ([`stream`]). Default 2; a plan
    /// written before versions existed reads as 1, the only stream there was then.
    #[serde(default = "StreamVersion::before_versions")]
    pub stream: StreamVersion,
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
            stream: StreamVersion::default(),
        }
    }
}

impl Default for FractionalParams {
    fn default() -> Self {
        Self::thesis(1.0)
    }
}

/// The thesis's intensities γ of figure 8.2.2 (α = 0.3, 0.4, 0.5, 0.6), as typed.
pub const THESIS_GAMMAS: [&str; 4] = ["3/7", "2/3", "1", "3/2"];

/// Order α = γ/(1 + γ) of the waiting times at intensity γ (eq. 8.1.30).
pub fn alpha_of_gamma(gamma: f64) -> f64 {
    gamma / (1.0 + gamma)
}

/// Waiting-time scale ν = (N·ω)^(−1/α) (eq. 8.2.4).
pub fn nu(objects: u32, omega: f64, alpha: f64) -> f64 {
    (f64::from(objects) * omega).powf(-1.0 / alpha)
}
