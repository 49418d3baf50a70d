//! An ensemble curve in physical units, from the exact sums through the observable's quantum
//! and offset.

use crate::domain::accumulate::BinSums;
use worker::models::Observable;

/// One bin of an ensemble curve in physical units.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Row {
    /// Axis value (t or θ).
    pub axis: f64,
    /// Ensemble mean.
    pub mean: f64,
    /// Standard error of the mean.
    pub sem: f64,
    /// Number of realizations with a value in this bin.
    pub n: u64,
}

/// The physical ensemble curve of one observable.
pub fn rows(obs: &Observable, sums: &BinSums) -> Vec<Row> {
    (0..sums.len())
        .map(|b| {
            let s = sums.stats(b);
            Row {
                axis: obs.axis[b],
                mean: obs.value(s.mean),
                sem: s.sem * obs.quantum.abs(),
                n: s.n,
            }
        })
        .collect()
}
