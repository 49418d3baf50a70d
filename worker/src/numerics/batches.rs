//! A relaxation law fitted to each of a run's batch curves (the mean curves of independent
//! sub-ensembles: realization r in batch r mod B), and the batches as the groups of the
//! jackknife ([`super::intervals`]); docs/analyses.md#fit-uncertainties-and-statuses.
//!
//! The batch standard error sd/√n of the n converged batch fits is the estimate `granular fit`
//! printed before the jackknife intervals existed; it is kept beside them (`batch_*` in
//! `fit --json`). A batch fit that errs or does not converge is counted, and with fewer than 4
//! fitted batches there is no standard error.

use super::fit::{Curve, FitOptions, FitResult, Law, fit};

/// One bin of an ensemble curve that the fit uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Index of the bin in the run's series (the batch curves are indexed by it).
    pub bin: usize,
    /// Time (axis value) of the bin.
    pub t: f64,
    /// Standard error of the ensemble mean in the bin.
    pub sem: f64,
    /// Realizations in the bin.
    pub n: u64,
}

/// The fits of one law to the 16 stored batch curves.
pub struct BatchErrors {
    /// Batch standard error sd/√n per parameter over the n fitted batches; `None` when fewer
    /// than 4 were fitted.
    pub stderr: Option<Vec<f64>>,
    /// Batch covariance of the parameters, the sample covariance over the n fitted batches
    /// divided by n (its diagonal is `stderr`²; rows of fixed parameters are zero); `None` when
    /// fewer than 4 were fitted. With it a set of reference values can be tested jointly,
    /// correlations included.
    pub covariance: Option<[[f64; 4]; 4]>,
    /// Per parameter: whether the converged batch fits all hold it on a bound (or agree on
    /// it exactly), so that their spread says nothing: its batch standard error is then
    /// undetermined (NaN in `stderr`), not 0.
    pub at_bound: [bool; 4],
    /// Batches whose fit converged.
    pub fitted: usize,
    /// Batches whose fit failed or did not converge (not in the standard error).
    pub failed: usize,
}

/// `law` fitted to each batch curve with data (`batches[g][bin]`, NaN where batch g has
/// none), over the bins of `rows`, each weighted by sem·√B and started from the full fit.
pub fn batch_errors(
    law: Law,
    rows: &[Row],
    batches: &[Vec<f64>],
    options: &FitOptions,
    full: &FitResult,
) -> BatchErrors {
    // batches without data (fewer realizations than batches, as a tapping run of 4
    // replicas) are no fits at all: neither fitted nor failed
    let batches: Vec<&Vec<f64>> = batches
        .iter()
        .filter(|b| b.iter().any(|y| y.is_finite()))
        .collect();
    let k = batches.len() as f64;
    let mut values: Vec<[f64; 4]> = Vec::new();
    let mut on_bound = [0usize; 4];
    let mut failed = 0;
    for b in &batches {
        let (mut bt, mut by, mut bs) = (Vec::new(), Vec::new(), Vec::new());
        for r in rows {
            if b.get(r.bin).is_some_and(|y| y.is_finite()) {
                bt.push(r.t);
                by.push(b[r.bin]);
                bs.push(r.sem * k.sqrt());
            }
        }
        let c = Curve {
            t: &bt,
            y: &by,
            sigma: &bs,
        };
        let o = FitOptions {
            start: Some(full.values()),
            ..options.clone()
        };
        match fit(law, &c, &o) {
            Ok(f) if f.converged => {
                for (j, p) in f.params.iter().enumerate() {
                    on_bound[j] += usize::from(p.at_bound.is_some());
                }
                values.push(f.values());
            }
            _ => failed += 1,
        }
    }
    let n = values.len() as f64;
    let covariance = (values.len() >= 4).then(|| {
        let mean: [f64; 4] = std::array::from_fn(|j| values.iter().map(|v| v[j]).sum::<f64>() / n);
        std::array::from_fn(|j| {
            std::array::from_fn(|k| {
                if full.params[j].fixed || full.params[k].fixed {
                    return 0.0; // the same value in every batch
                }
                values
                    .iter()
                    .map(|v| (v[j] - mean[j]) * (v[k] - mean[k]))
                    .sum::<f64>()
                    / ((n - 1.0) * n)
            })
        })
    });
    let at_bound: [bool; 4] = std::array::from_fn(|j| {
        !full.params[j].fixed
            && !values.is_empty()
            && (on_bound[j] == values.len() || values.iter().all(|v| v[j] == values[0][j]))
    });
    let stderr = covariance.map(|c: [[f64; 4]; 4]| {
        (0..4)
            .map(|j| {
                if full.params[j].fixed || at_bound[j] {
                    f64::NAN
                } else {
                    c[j][j].sqrt()
                }
            })
            .collect()
    });
    BatchErrors {
        stderr,
        covariance,
        at_bound,
        fitted: values.len(),
        failed,
    }
}

/// The batches as jackknife groups over `rows`: per batch its mean in each row (NaN where it
/// has none) and its number of realizations there (realization r is in batch r mod B, so of
/// the n realizations of a bin batch g holds ⌈(n − g)/B⌉).
pub fn batch_groups(rows: &[Row], batches: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let b = batches.len() as u64;
    let counts = (0..b)
        .map(|g| {
            rows.iter()
                .map(|r| {
                    if r.n > g {
                        ((r.n - g).div_ceil(b)) as f64
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let means = batches
        .iter()
        .map(|c| {
            rows.iter()
                .map(|r| c.get(r.bin).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (means, counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of an exponential relaxation y = 0.6 − 0.2·exp(−t/20) on 40 log-spaced times.
    fn rows() -> Vec<Row> {
        (0..40)
            .map(|i| Row {
                bin: i + 2, // the series has two bins before the fitted ones
                t: 10f64.powf(i as f64 / 13.0),
                sem: 1e-3,
                n: 37,
            })
            .collect()
    }

    fn law_value(t: f64) -> f64 {
        0.6 - 0.2 * (-t / 20.0).exp()
    }

    #[test]
    fn groups_count_realizations_r_mod_b_and_read_each_rows_bin() {
        let rows = rows();
        let batches: Vec<Vec<f64>> = (0..16)
            .map(|g| (0..42).map(|i| (100 * g + i) as f64).collect())
            .collect();
        let (means, counts) = batch_groups(&rows, &batches);
        // 37 realizations in 16 batches: batches 0–4 hold 3, the rest 2
        assert_eq!(counts[0][0], 3.0);
        assert_eq!(counts[4][7], 3.0);
        assert_eq!(counts[5][7], 2.0);
        assert_eq!(counts.iter().map(|c| c[0]).sum::<f64>(), 37.0);
        assert_eq!(means[3][0], 302.0); // row 0 is bin 2
        assert_eq!(means[15][39], 1541.0);
    }

    #[test]
    fn batch_fits_recover_an_exact_law_and_skip_empty_batches() {
        let rows = rows();
        let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let y: Vec<f64> = t.iter().map(|&t| law_value(t)).collect();
        let sigma = vec![1e-3; t.len()];
        let curve = Curve {
            t: &t,
            y: &y,
            sigma: &sigma,
        };
        let options = FitOptions::default();
        let full = fit(Law::Kww, &curve, &options).expect("an exact curve fits");
        // 16 batches: 12 with the law plus a small offset each, 4 without data
        let batches: Vec<Vec<f64>> = (0..16)
            .map(|g| {
                (0..42)
                    .map(|bin| {
                        if g >= 12 || bin < 2 {
                            f64::NAN
                        } else {
                            law_value(rows[bin - 2].t) + 1e-4 * (g as f64 - 5.5)
                        }
                    })
                    .collect()
            })
            .collect();
        let e = batch_errors(Law::Kww, &rows, &batches, &options, &full);
        assert_eq!((e.fitted, e.failed), (12, 0), "empty batches are neither");
        let se = e.stderr.expect("12 fitted batches give a standard error");
        // the offsets move only the plateau: its standard error is their sd/√12
        let offsets: Vec<f64> = (0..12).map(|g| 1e-4 * (g as f64 - 5.5)).collect();
        let sd = (offsets.iter().map(|o| o * o).sum::<f64>() / 11.0).sqrt();
        assert!(
            (se[0] - sd / 12f64.sqrt()).abs() < 1e-3 * sd,
            "plateau {} against {}",
            se[0],
            sd / 12f64.sqrt()
        );
        let cov = e.covariance.expect("a covariance");
        assert!((cov[0][0] - se[0] * se[0]).abs() < 1e-12 * se[0] * se[0].max(1e-30));
        assert!(se[2] < 1e-3 * 20.0, "τ barely moves: {}", se[2]);
    }
}
