//! The models. Each realization of a parameter point writes its binned observables, quantised
//! to integers, to a [`SampleSink`]; it never knows where they go (iceoryx2, a test vector, the
//! replay digest).
//!
//! Values travel as `i64` quanta: the physical value is `offset + quantum · q`. Integral
//! observables (N_d of the fractional model, the dimer count of RSA) are sent exactly, so the
//! coordinator's integer accumulators make ensemble averages exact and order-independent.

pub mod fractional;
pub mod rsa;
pub mod tapping;

use proto::digest::Digest;
use proto::{ModelSpec, Plan, PointSpec};

/// One observable of a model at a parameter point: its axis and how its quanta map to values.
#[derive(Debug, Clone, PartialEq)]
pub struct Observable {
    /// Name used in channel names (`density`, `coverage`, `t_theta`).
    pub name: &'static str,
    /// Name of the axis (`t` for time bins, `theta` for coverage levels).
    pub axis_name: &'static str,
    /// Axis values, one per bin (for time bins: the geometric centres).
    pub axis: Vec<f64>,
    /// Value of one quantum.
    pub quantum: f64,
    /// Value of quantum 0.
    pub offset: f64,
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

/// Where a realization writes its values: observable `observable` (index into
/// [`observables`]), all bins at once, in bin order.
pub trait SampleSink {
    /// Receives the full quantised series of one observable of one realization.
    fn series(&mut self, observable: u32, values: &[i64]);
}

/// Collects the series of one realization (tests, replay).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct SeriesVec(pub Vec<(u32, Vec<i64>)>);

impl SampleSink for SeriesVec {
    fn series(&mut self, observable: u32, values: &[i64]) {
        self.0.push((observable, values.to_vec()));
    }
}

/// Digest of a realization's sample stream: observable index and values in emission order.
/// The coordinator computes the same over what it receives; `replay` over what it recomputes.
pub fn digest_series(series: &[(u32, Vec<i64>)]) -> u64 {
    let mut d = Digest::default();
    for (obs, values) in series {
        d.bytes(&obs.to_le_bytes());
        for &v in values {
            d.value(v);
        }
    }
    d.finish()
}

/// Errors of a model run.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The parameters cannot be run (they passed the coordinator's validation, so this is a
    /// bug or a version mismatch).
    #[error("invalid parameters: {0}")]
    InvalidParameters(String),
}

/// The observables of a point, in the order their indices are used.
pub fn observables(point: &PointSpec) -> Vec<Observable> {
    match &point.model {
        ModelSpec::Fractional(p) => fractional::observables(p, &point.bins),
        ModelSpec::Rsa(p) => rsa::observables(p, &point.bins),
    }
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
    let key = proto::model::model_key(&spec.model);
    let mut rng = proto::seed::realization_rng(plan.master_seed, key, realization);
    match &spec.model {
        ModelSpec::Fractional(p) => fractional::run(p, &spec.bins, &mut rng, sink),
        ModelSpec::Rsa(p) => rsa::run(p, &spec.bins, &mut rng, sink),
    }
}
