//! `granular fit`: weighted least-squares fits of relaxation laws to every ensemble curve of a
//! run file (bins with a zero or undefined standard error carry no weight and are left out).
//!
//! The bins of an ensemble curve are correlated (they come from the same realizations), so the
//! fit's own covariance, which treats them as independent, understates the parameters'
//! uncertainty. Each run also stores the mean curves of 16 independent sub-ensembles
//! (realization r in batch r mod 16); the same law is fitted to each, and the spread of those
//! fits gives the batch standard error sd/√16 — the one to quote for ensemble curves. A batch
//! fit that errs or does not converge is counted (`batches_failed`) and named in the output;
//! the standard error is then that of the batches that were fitted, and with fewer than 4 of
//! them there is none.
//!
//! The window is `--from` ≤ t ≤ `--to`; `--fix NAME=VALUE` holds parameters at given values
//! (batches included), and the batch covariance of the parameters is kept beside their batch
//! standard errors, so that reference values can be tested jointly.
//!
//! χ²/dof and AIC are printed as the fit's objective only ("naive"): they treat the correlated
//! bins as independent, so they are not a goodness of fit for an ensemble curve (see
//! `worker::numerics::fit`). A parameter held on a bound is printed as such, without a
//! covariance standard error.

use runfile::domain::fixed::FixedParam;
use runfile::domain::input::InputError;
use runfile::view::RunView;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use worker::numerics::batches::{BatchErrors, Row, batch_errors, batch_groups};
use worker::numerics::fit::{FitOptions, FitResult, Law, fit};
use worker::numerics::intervals::{Group, Intervals, jackknife};

/// The fits of one curve.
pub struct CurveFits {
    /// Point index.
    pub point: u32,
    /// Point label.
    pub label: String,
    /// Observable name.
    pub observable: String,
    /// Bins used.
    pub n_used: usize,
    /// Per law: the fit or why it failed.
    pub fits: Vec<(Law, Result<FitResult, String>)>,
    /// Per law: the batch fits, when the file holds batch means and the full fit succeeded.
    pub batch_errors: Vec<Option<BatchErrors>>,
    /// Per law: the parameters' intervals and statuses by the jackknife over the file's
    /// batches (`worker::numerics::intervals`), when the file holds batch means and the full
    /// fit succeeded. These are the uncertainties to quote.
    pub intervals: Vec<Option<Intervals>>,
}

/// The batch mean curves of one series from the file's `batch_means` metadata.
fn batch_curves(view: &RunView, point: u32, observable: &str) -> Option<Vec<Vec<f64>>> {
    let text = view
        .file
        .metadata
        .get(crate::ops::execution::BATCH_MEANS)?
        .get(&format!("p{point}/{observable}"))?;
    let v: Vec<Vec<Option<f64>>> = serde_json::from_str(text).ok()?;
    Some(
        v.into_iter()
            .map(|c| c.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
            .collect(),
    )
}

/// Whether observable `name` of point `point` is one the relaxation laws describe.
fn relaxes(view: &RunView, point: u32, name: &str) -> bool {
    view.plan.points.get(point as usize).is_some_and(|p| {
        worker::models::observables(p)
            .iter()
            .any(|o| o.name == name && o.relaxes)
    })
}

/// The options of each of `laws`: bins `from` ≤ t ≤ `to`, and the parameters of `fix` that the law
/// has held at their values. Refused (bad input) when a name belongs to none of the laws or a
/// value lies outside a law's domain, or a parameter is fixed twice.
pub fn law_options(
    laws: &[Law],
    (from, to): (f64, f64),
    fix: &[FixedParam],
) -> Result<Vec<FitOptions>, InputError> {
    if !(to >= from) {
        return Err(InputError(format!(
            "--to {to} lies before --from {from}: the fit window is empty"
        )));
    }
    for (k, f) in fix.iter().enumerate() {
        if fix[..k].iter().any(|g| g.name == f.name) {
            return Err(InputError(format!(
                "--fix {} is given more than once: fix each parameter once",
                f.name
            )));
        }
        if !laws
            .iter()
            .any(|l| l.param_names().contains(&f.name.as_str()))
        {
            let names: Vec<String> = laws
                .iter()
                .map(|l| format!("{}: {}", law_name(*l), l.param_names().join(", ")))
                .collect();
            return Err(InputError(format!(
                "--fix {}: no such parameter in the selected law(s) ({})",
                f.name,
                names.join("; ")
            )));
        }
    }
    laws.iter()
        .map(|&law| {
            let mut options = FitOptions {
                from,
                to,
                ..FitOptions::default()
            };
            for f in fix {
                if let Some(j) = law.param_names().iter().position(|n| *n == f.name) {
                    options.fixed[j] = Some(f.value);
                }
            }
            worker::numerics::fit::check_options(law, &options)
                .map_err(|e| InputError(format!("--fix for the {} law: {e}", law_name(law))))?;
            Ok(options)
        })
        .collect()
}

/// Refuses (bad input) a run with nothing to fit in the window `from` ≤ t ≤ `to`: one whose
/// coordinator was killed before it wrote its ensembles (`granular resume` finishes it); one
/// of a single realization per point (a bin's standard error, which weights the fit, and the
/// batch errors need ≥ 2 realizations); and a window beyond the data (the message gives the
/// data's range of t).
pub fn check_fittable(
    view: &RunView,
    path: &std::path::Path,
    (from, to): (f64, f64),
) -> Result<(), InputError> {
    if view.file.ensembles.is_empty() {
        return Err(InputError(format!(
            "{} is {} and holds no committed unit yet: nothing to fit{}",
            path.display(),
            match view.state {
                runfile::state::RunState::Running => "a running run",
                _ => "an interrupted run",
            },
            match view.state {
                runfile::state::RunState::Running => String::new(),
                _ => format!(" (`granular resume {}` continues it)", path.display()),
            }
        )));
    }
    let curves: Vec<_> = view
        .file
        .ensembles
        .iter()
        .filter(|e| relaxes(view, e.point, &e.observable))
        .collect();
    let rows = || {
        curves
            .iter()
            .flat_map(|e| &e.rows)
            .filter(|r| r.mean.is_finite() && r.axis > 0.0)
    };
    let most = rows().map(|r| r.n).max().unwrap_or(0);
    if !curves.is_empty() && most < 2 {
        return Err(InputError(format!(
            "{} has {most} realization{} per point: a fit needs ≥ 2 (a bin's standard error, \
             which weights the fit, and the batch errors come from the spread between \
             realizations); run more realizations (--realizations, --lattices or --replicas)",
            path.display(),
            if most == 1 { "" } else { "s" },
        )));
    }
    let (lo, hi) = rows().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
        (lo.min(r.axis), hi.max(r.axis))
    });
    if lo <= hi && (from > hi || to < lo) {
        let what = if from > hi {
            format!("--from {from} lies beyond the data")
        } else {
            format!("--to {to} lies before the data")
        };
        return Err(InputError(format!(
            "{what}: the curves of {} run from t = {lo} to t = {hi}; choose a window inside",
            path.display()
        )));
    }
    Ok(())
}

/// Fits each of `laws` with its options (from [`law_options`]) to every curve of `view`.
pub fn fit_run(view: &RunView, laws: &[(Law, FitOptions)]) -> Vec<CurveFits> {
    view.file
        .ensembles
        .iter()
        // relaxation laws describe relaxing observables, not e.g. first-passage times per level
        .filter(|e| relaxes(view, e.point, &e.observable))
        .map(|e| fit_series(view, e, laws))
        .collect()
}

/// Fits each of `laws` with its options to the ensemble curve `e` of `view` (bins with a
/// finite mean, a positive standard error and t > 0), and to its batch curves for the batch
/// standard errors.
pub fn fit_series(
    view: &RunView,
    e: &runfile::records::EnsembleSeries,
    laws: &[(Law, FitOptions)],
) -> CurveFits {
    // the rows fitted, with their bin index (the batch curves are indexed by bin)
    let keep: Vec<(usize, _)> = e
        .rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.sem.is_finite() && r.sem > 0.0 && r.mean.is_finite() && r.axis > 0.0)
        .collect();
    let t: Vec<f64> = keep.iter().map(|(_, r)| r.axis).collect();
    let y: Vec<f64> = keep.iter().map(|(_, r)| r.mean).collect();
    let sigma: Vec<f64> = keep.iter().map(|(_, r)| r.sem).collect();
    let curve = worker::numerics::fit::Curve {
        t: &t,
        y: &y,
        sigma: &sigma,
    };
    let fits: Vec<(Law, Result<FitResult, String>)> = laws
        .iter()
        .map(|(law, options)| (*law, fit(*law, &curve, options).map_err(|e| e.to_string())))
        .collect();
    let batches = batch_curves(view, e.point, &e.observable);
    let rows: Vec<Row> = keep
        .iter()
        .map(|&(bin, r)| Row {
            bin,
            t: r.axis,
            sem: r.sem,
            n: r.n,
        })
        .collect();
    let batch_errors = fits
        .iter()
        .zip(laws)
        .map(|((law, full), (_, options))| {
            let (full, batches) = (full.as_ref().ok()?, batches.as_ref()?);
            Some(batch_errors(*law, &rows, batches, options, full))
        })
        .collect();
    let intervals = fits
        .iter()
        .zip(laws)
        .map(|((law, full), (_, options))| {
            let (full, batches) = (full.as_ref().ok()?, batches.as_ref()?);
            let (means, counts) = batch_groups(&rows, batches);
            let groups: Vec<Group> = means
                .iter()
                .zip(&counts)
                .map(|(m, c)| Group { mean: m, count: c })
                .collect();
            Some(jackknife(*law, &curve, &groups, options, full))
        })
        .collect();
    CurveFits {
        point: e.point,
        label: e.label.clone(),
        observable: e.observable.clone(),
        n_used: laws.first().map_or(t.len(), |(_, o)| {
            t.iter().filter(|&&t| t >= o.from && t <= o.to).count()
        }),
        fits,
        batch_errors,
        intervals,
    }
}

/// What χ² and AIC are (and are not) on an ensemble curve; carried in `fit --json`.
pub const CHI2_NOTE: &str = "chi2, chi2_per_dof and aic treat the bins as independent; the bins of an \
     ensemble curve are correlated, so they are the fit's objective, not a goodness of fit";

fn law_name(l: Law) -> &'static str {
    match l {
        Law::MittagLeffler => "ml",
        Law::Kww => "kww",
        Law::InverseLog => "log",
    }
}

/// `granular fit --json` prints a list of these, one per fitted curve. Fields in alphabetical
/// order (the document's order since it was first printed).
#[derive(Debug, Serialize)]
pub struct CurveDocument<'a> {
    /// Bins in the fit (finite mean, positive standard error, `--from` ≤ t ≤ `--to`).
    pub bins_used: usize,
    /// One entry per law, in `--law` order.
    pub fits: Vec<FitDocument<'a>>,
    /// The point's label.
    pub label: &'a str,
    /// The observable's name.
    pub observable: &'a str,
    /// Whether the curve is that of the committed units of a run not finished (running or
    /// interrupted, [`runfile::state`]).
    pub partial: bool,
    /// The point index.
    pub point: u32,
}

/// One law's fit in a [`CurveDocument`]: the fit, or why it failed.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum FitDocument<'a> {
    /// The fit ran.
    Fitted {
        /// Batch standard error sd/√n per parameter name (fixed ones and those of
        /// `batch_undetermined` left out) over the fitted batch curves; `null` without batch
        /// means in the file or with fewer than 4 batch fits.
        batch_stderr: Option<BTreeMap<&'static str, f64>>,
        /// Parameters whose converged batch fits all sit on a bound (or agree exactly): their
        /// spread is no error bar, so they have no batch standard error (`[]` when none, or
        /// without batch fits).
        batch_undetermined: Vec<&'static str>,
        /// Batch covariance of the parameters (sample covariance over the fitted batches / n,
        /// rows in the order of `result.params`, fixed ones zero); `null` where `batch_stderr`
        /// is.
        batch_covariance: Option<&'a [[f64; 4]; 4]>,
        /// Batch fits that failed or did not converge (`null` without batch means).
        batches_failed: Option<usize>,
        /// Batch fits that converged (`null` without batch means).
        batches_fitted: Option<usize>,
        /// Names of the parameters held on a bound.
        bound_params: Vec<&'static str>,
        /// What χ² and AIC are here ([`CHI2_NOTE`]).
        chi2_note: &'static str,
        /// The uncertainties to quote: per parameter its status (`determined`, `at_bound`,
        /// `undetermined` with the reason) and its 68 % and 95 % intervals, by the jackknife
        /// over the file's batches (`worker::numerics::intervals`); `null` without batch means.
        intervals: Option<&'a Intervals>,
        /// The law: `ml`, `kww` or `log`.
        law: &'static str,
        /// The fit ([`FitResult`]: parameters, covariance, χ², AIC, convergence, notes).
        result: &'a FitResult,
    },
    /// The fit failed.
    Failed {
        /// Why.
        error: &'a str,
        /// The law.
        law: &'static str,
    },
}

/// The `--json` documents of `results`.
pub fn documents(results: &[CurveFits], partial: bool) -> Vec<CurveDocument<'_>> {
    results
        .iter()
        .map(|c| CurveDocument {
            bins_used: c.n_used,
            fits: c
                .fits
                .iter()
                .zip(&c.batch_errors)
                .zip(&c.intervals)
                .map(|(((law, r), be), iv)| match r {
                    Ok(f) => FitDocument::Fitted {
                        batch_stderr: be.as_ref().and_then(|b| b.stderr.as_ref()).map(|se| {
                            f.params
                                .iter()
                                .zip(se)
                                .filter(|(p, s)| !p.fixed && s.is_finite())
                                .map(|(p, s)| (p.name, *s))
                                .collect()
                        }),
                        batch_undetermined: be
                            .as_ref()
                            .filter(|b| b.stderr.is_some())
                            .map(|b| {
                                f.params
                                    .iter()
                                    .zip(b.at_bound)
                                    .filter(|(_, u)| *u)
                                    .map(|(p, _)| p.name)
                                    .collect()
                            })
                            .unwrap_or_default(),
                        batch_covariance: be.as_ref().and_then(|b| b.covariance.as_ref()),
                        batches_failed: be.as_ref().map(|b| b.failed),
                        batches_fitted: be.as_ref().map(|b| b.fitted),
                        bound_params: f
                            .params
                            .iter()
                            .filter(|p| p.at_bound.is_some())
                            .map(|p| p.name)
                            .collect(),
                        chi2_note: CHI2_NOTE,
                        intervals: iv.as_ref(),
                        law: law_name(*law),
                        result: f,
                    },
                    Err(e) => FitDocument::Failed {
                        error: e,
                        law: law_name(*law),
                    },
                })
                .collect(),
            label: &c.label,
            observable: &c.observable,
            partial,
            point: c.point,
        })
        .collect()
}

/// The text form of `results` (fitted with bins `from` ≤ t ≤ `to`).
pub fn describe(results: &[CurveFits], (from, to): (f64, f64)) -> String {
    let window = if to.is_finite() {
        format!("{from} ≤ t ≤ {to}")
    } else {
        format!("t ≥ {from}")
    };
    let mut o = String::new();
    for c in results {
        let _ = writeln!(
            o,
            "\npoint {}: {} — {} ({} bins with {window})",
            c.point, c.label, c.observable, c.n_used
        );
        for (((law, r), be), iv) in c.fits.iter().zip(&c.batch_errors).zip(&c.intervals) {
            match r {
                Err(e) => {
                    let _ = writeln!(o, "  {:<4} failed: {e}", law_name(*law));
                }
                Ok(f) => {
                    let _ = writeln!(
                        o,
                        "  {:<4} naive χ²/dof = {:.3} (dof {}), naive AIC = {:.2} (bins correlated: not a goodness of fit), {}{}",
                        law_name(*law),
                        f.chi2_per_dof,
                        f.dof,
                        f.aic,
                        if f.converged {
                            "converged"
                        } else {
                            "NOT converged"
                        },
                        if f.determined { "" } else { ", UNDETERMINED" }
                    );
                    if let Some(iv) = iv {
                        let _ = writeln!(o, "       intervals: {}", iv.method);
                    }
                    for (j, p) in f.params.iter().enumerate() {
                        let quoted = match iv.as_ref().map(|iv| &iv.params[j]) {
                            Some(q) if !p.fixed => format!(
                                "\n{:>18} {}",
                                "→",
                                worker::numerics::intervals::describe(q)
                            ),
                            _ => String::new(),
                        };
                        let batch = match be {
                            _ if p.fixed || !p.determined => String::new(),
                            Some(BatchErrors {
                                stderr: Some(_),
                                at_bound,
                                fitted,
                                ..
                            }) if at_bound[j] => format!(
                                " (batch: undetermined, the {fitted} batch fits all at a bound)"
                            ),
                            Some(BatchErrors {
                                stderr: Some(se),
                                fitted,
                                ..
                            }) if se[j].is_finite() && se[j] < p.value.abs().max(1.0) * 1e3 => {
                                format!(" (batch ± {:.3e}, {fitted} batches)", se[j])
                            }
                            Some(BatchErrors {
                                stderr: Some(_),
                                fitted,
                                ..
                            }) => format!(" (batch spread of {fitted} fits: meaningless)"),
                            _ => String::new(),
                        };
                        let own = match p.at_bound {
                            _ if p.fixed => format!("{:<13}", "fixed"),
                            Some(b) => format!("{:<13}", format!("at bound {b}")),
                            None if p.stderr.is_finite() && p.determined => {
                                format!("± {:<11.3e}", p.stderr)
                            }
                            None => format!("{:<13}", "± –"),
                        };
                        let _ = writeln!(
                            o,
                            "       {:<10} {:>14.6e} naive {own}{batch}{}{quoted}",
                            p.name,
                            p.value,
                            match (&p.determined, &p.reason) {
                                (true, _) => String::new(),
                                (false, Some(r)) => format!("  undetermined: {r}"),
                                (false, None) => "  undetermined".into(),
                            }
                        );
                    }
                    if let Some(b) = be
                        && b.failed > 0
                    {
                        let _ = writeln!(
                            o,
                            "       note: {} of {} batch fits failed or did not converge; {}",
                            b.failed,
                            b.failed + b.fitted,
                            if b.stderr.is_some() {
                                format!("the batch standard errors use the {} others", b.fitted)
                            } else {
                                "too few remain for batch standard errors".into()
                            }
                        );
                    }
                    for n in &f.notes {
                        let _ = writeln!(o, "       note: {n}");
                    }
                }
            }
        }
    }
    o
}
