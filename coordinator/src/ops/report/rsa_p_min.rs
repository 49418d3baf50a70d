//! The P_min(θ) section of the chapter-9 report (thesis fig. 9.2.3): the fastest constant
//! P_des per level, the exponential fit of the falling branch with its profile intervals
//! (`worker::analysis::rsa::p_min_profile`), the thesis's fit beside it.

use crate::ops::report::page::Section;
use crate::ops::report::thesis_reference as thesis;
use plot::{Chart, Color, Dash, LegendPos, Scale, Series};
use worker::analysis::rsa::{
    ExponentialFit, PMinLevel, RsaPoint, falling_branch, fit_p_min, p_at_equilibrium,
    p_min_delta_chi2, p_min_profile,
};
use worker::models::rsa::Convention;

/// The section for convention `c` (`words` its name in titles, `stem` the figure's file stem)
/// from the constant points `consts` and their P_min levels `pmin`; None without ≥ 3 constant
/// points and a level.
pub fn section(
    c: Convention,
    words: &str,
    stem: &dyn Fn(&str) -> String,
    consts: &[(f64, &RsaPoint)],
    pmin: &[PMinLevel],
) -> Option<Section> {
    let refined: Vec<(f64, f64)> = pmin
        .iter()
        .filter_map(|l| l.p_refined.map(|p| (l.theta, p)))
        .collect();
    if consts.len() < 3 || pmin.is_empty() {
        return None;
    }
    let mut s = Section::new(format!(
        "Fastest constant P_des, P_min(θ) (thesis fig. 9.2.3), {words}"
    ));
    let grid: Vec<f64> = (0..=100)
        .map(|i| 0.87 + 0.12 * f64::from(i) / 100.0)
        .collect();
    let (t1, t2, t3) = thesis::RSA_P_MIN_FIT;
    let thesis_fit = ExponentialFit {
        params: [t1, t2, t3],
        stderr: [f64::NAN; 3],
        rms: f64::NAN,
    };
    let mut chart = Chart::new(
        format!("Fastest constant P_{{des}} for reaching θ ({words})"),
        "θ",
        "P_{min}(θ)",
    )
    .with_scales(Scale::Linear, Scale::Log10)
    .with_legend(LegendPos::TopRight)
    .with_grid(true)
    .with_series(Series::points(
        "grid minimum",
        pmin.iter().map(|l| (l.theta, l.p_grid)).collect(),
    ))
    .with_series(Series::points("refined (parabola)", refined.clone()))
    .with_series(
        Series::line(
            "thesis's fit",
            grid.iter().map(|&t| (t, thesis_fit.at(t))).collect(),
        )
        .with_color(Color::BLACK)
        .with_dash(Dash::DashDot),
    );
    let branch = falling_branch(&refined);
    match fit_p_min(branch) {
        Some(f) => {
            chart.push(Series::line(
                format!("fit P_{{1}} + P_{{2}} e^{{−λθ}}, λ = {:.2}", f.params[2]),
                grid.iter()
                    .filter(|&&t| t >= branch[0].0 - 0.01)
                    .map(|&t| (t, f.at(t)))
                    .collect(),
            ));
            let over = format!(
                "{} levels θ = {:.3}–{:.3}",
                branch.len(),
                branch[0].0,
                branch[branch.len() - 1].0
            );
            // intervals from the profile along λ, not the naive ± of a fit whose
            // parameters trade off (docs/rsa.md#analyses)
            let profile = p_min_profile(branch, &f);
            let thesis_dchi2 = p_min_delta_chi2(branch, &f, [t1, t2, t3]);
            for (k, (name, r)) in [("P_1", t1), ("P_2", t2), ("λ", t3)].iter().enumerate() {
                let this = match &profile {
                    Some(p) => {
                        let iv = [p.p1, p.p2, p.lambda][k];
                        let word = if p.determined {
                            "determined"
                        } else {
                            "UNDETERMINED: λ's 95 % profile interval reaches the end of \
                             the scan 1e-2…1e4"
                        };
                        format!(
                            "{:.4} [{:.4}, {:.4}] (68 %), [{:.4}, {:.4}] (95 %), profile; {word}",
                            f.params[k], iv[0][0], iv[0][1], iv[1][0], iv[1][1]
                        )
                    }
                    None => format!("{:.4} (no profile)", f.params[k]),
                };
                s.compare(
                    format!("{name} of P_min = P_1 + P_2·exp(−λθ), {over}"),
                    this,
                    format!("thesis: {r}"),
                );
            }
            s.notes.push(format!(
                "The thesis's (P_1, P_2, λ) on the same levels: Δχ² = {thesis_dchi2:.2} \
                 against the best fit, in units of its residual variance (χ² of 3 degrees \
                 of freedom: 3.53 at 68 %, 8.02 at 95 %), {}.",
                if thesis_dchi2 <= 8.02 {
                    "inside the 95 % region: consistent with this run"
                } else {
                    "outside the 95 % region"
                }
            ));
            s.notes.push(format!(
                "The fit runs over the falling branch of the refined P_min(θ) ({over}, from \
                 its largest value up); its rms residual is {:.2e}; the thesis's fit misses \
                 the same levels by an rms {:.2e}.",
                f.rms,
                (branch
                    .iter()
                    .map(|&(t, p)| (p - thesis_fit.at(t)).powi(2))
                    .sum::<f64>()
                    / branch.len() as f64)
                    .sqrt()
            ));
        }
        None => s.notes.push(format!(
            "{} refined levels: too few, or too little curvature, for the exponential fit \
             (it needs ≥ 4).",
            refined.len()
        )),
    }
    for l in pmin {
        if let Some(p) = l.p_refined {
            s.compare(
                format!("P_min(θ = {:.3})", l.theta),
                format!("{p:.5} (grid {})", l.p_grid),
                format!("thesis's fit: {:.5}", thesis_fit.at(l.theta)),
            );
        }
    }
    let eq: Vec<(f64, f64)> = match c {
        Convention::Text => grid
            .iter()
            .filter(|&&t| t > 0.0 && t < 1.0)
            .filter_map(|&t| p_at_equilibrium(c, consts, t).map(|p| (t, p.0)))
            .collect(),
        Convention::Thesis => consts
            .iter()
            .filter_map(|(p, pt)| pt.equilibrium().map(|e| (e.theta, *p)))
            .collect(),
    };
    chart.push(Series::line("P_{eq}(θ): θ_{eq}(P) = θ", eq).with_dash(Dash::Dashed));
    s.chart(
        &stem("rsa_p_min"),
        format!(
            "P_min(θ) ({words}): the constant P_des of the run with the smallest mean t_θ \
             (candidates with θ_eq(P_des) > θ), refined by a parabola in (ln P, ln t_θ) where \
             the minimum is interior; the exponential fit and the thesis's (dash-dot); \
             dashed: the P_des whose equilibrium coverage is θ ({})",
            if c == Convention::Text {
                "exact"
            } else {
                "the settled constant points"
            }
        ),
        chart,
    );
    Some(s)
}
