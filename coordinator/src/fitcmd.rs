//! `granular fit`: weighted least-squares fits of relaxation laws to every ensemble curve of a
//! run file (bins with a zero or undefined standard error carry no weight and are left out).

use crate::app::AppError;
use crate::cli::{FitArgs, LawArg};
use crate::output::RunView;
use std::process::ExitCode;
use worker::numerics::fit::{FitOptions, FitResult, Law, fit};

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
}

/// Fits `laws` to every curve of `view`, using bins with t ≥ `from`.
pub fn fit_run(view: &RunView, laws: &[Law], from: f64) -> Vec<CurveFits> {
    let options = FitOptions {
        from,
        ..FitOptions::default()
    };
    view.file
        .ensembles
        .iter()
        .map(|e| {
            let keep: Vec<_> = e
                .rows
                .iter()
                .filter(|r| r.sem.is_finite() && r.sem > 0.0 && r.mean.is_finite() && r.axis > 0.0)
                .collect();
            let t: Vec<f64> = keep.iter().map(|r| r.axis).collect();
            let y: Vec<f64> = keep.iter().map(|r| r.mean).collect();
            let sigma: Vec<f64> = keep.iter().map(|r| r.sem).collect();
            let curve = worker::numerics::fit::Curve {
                t: &t,
                y: &y,
                sigma: &sigma,
            };
            let fits = laws
                .iter()
                .map(|&law| (law, fit(law, &curve, &options).map_err(|e| e.to_string())))
                .collect();
            CurveFits {
                point: e.point,
                label: e.label.clone(),
                observable: e.observable.clone(),
                n_used: t.len(),
                fits,
            }
        })
        .collect()
}

fn law_name(l: Law) -> &'static str {
    match l {
        Law::MittagLeffler => "ml",
        Law::Kww => "kww",
        Law::InverseLog => "log",
    }
}

/// Fits relaxation laws to the ensemble curves of a run.
pub fn cmd_fit(args: FitArgs) -> Result<ExitCode, AppError> {
    let view = RunView::open(&args.run)?;
    let laws = match args.law {
        LawArg::Ml => vec![Law::MittagLeffler],
        LawArg::Kww => vec![Law::Kww],
        LawArg::Log => vec![Law::InverseLog],
        LawArg::All => vec![Law::MittagLeffler, Law::Kww, Law::InverseLog],
    };
    let from = args.from.map(|f| f.value).unwrap_or(0.0);
    let results = fit_run(&view, &laws, from);
    if args.json {
        let v: Vec<_> = results
            .iter()
            .map(|c| {
                serde_json::json!({
                    "point": c.point,
                    "label": c.label,
                    "observable": c.observable,
                    "bins_used": c.n_used,
                    "fits": c.fits.iter().map(|(law, r)| match r {
                        Ok(f) => serde_json::json!({"law": law_name(*law), "result": f}),
                        Err(e) => serde_json::json!({"law": law_name(*law), "error": e}),
                    }).collect::<Vec<_>>(),
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    for c in &results {
        println!(
            "\npoint {}: {} — {} ({} bins with t ≥ {from})",
            c.point, c.label, c.observable, c.n_used
        );
        for (law, r) in &c.fits {
            match r {
                Err(e) => println!("  {:<4} failed: {e}", law_name(*law)),
                Ok(f) => {
                    println!(
                        "  {:<4} χ²/dof = {:.3} (dof {}), AIC = {:.2}, {}{}",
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
                    for p in &f.params {
                        println!(
                            "       {:<10} {:>14.6e} ± {:<11.3e}{}",
                            p.name,
                            p.value,
                            p.stderr,
                            match (&p.determined, &p.reason) {
                                (true, _) => String::new(),
                                (false, Some(r)) => format!("  undetermined: {r}"),
                                (false, None) => "  undetermined".into(),
                            }
                        );
                    }
                    for n in &f.notes {
                        println!("       note: {n}");
                    }
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
