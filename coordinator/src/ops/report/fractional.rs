//! The fractional model's figures (docs/fractional.md, thesis ch. 8): ρ(t) families with the
//! exact law E[ρ(t)] = ρ_∞ − (ρ_∞ − ρ_0)·E_α(−(t/τ_r)^α) and the Mittag-Leffler fit of each curve
//! (fig. 8.2.2), the thesis's event-weighted estimator against the point estimator when the run
//! holds both at the same γ (its bias, in standard errors), and the memory-effect curves of
//! intensity switches (figs. 8.3.1, 8.3.2) beside the exact laws of the two intensities.

use super::page::{ModelReport, RunData, Section, curve, ml_fit, pm, thin};
use super::thesis_reference as thesis;
use plot::{Chart, Color, Dash, LegendPos, PALETTE, Scale, Series};
use worker::models::ModelSpec;
use worker::models::fractional::{self, Estimator, FractionalParams, alpha_of_gamma};

/// The exact mean density of the model without switch at time t.
pub fn exact_density(p: &FractionalParams, t: f64) -> f64 {
    let spec = ModelSpec::Fractional(FractionalParams {
        switch: None,
        estimator: Estimator::Point,
        ..p.clone()
    });
    spec.exact_mean(0, t).unwrap_or(f64::NAN)
}

/// τ_r = ω^(−1/α) of a point (the model's [`fractional::relaxation_time`]).
pub fn relaxation_time(p: &FractionalParams) -> f64 {
    fractional::relaxation_time(p.omega, alpha_of_gamma(p.gamma))
}

fn gamma_text(g: f64) -> String {
    thesis::FRACTIONAL_ORDERS
        .iter()
        .map(|r| r.0)
        .find(|t| {
            let (n, d) = t.split_once('/').unwrap_or((t, "1"));
            let v = n.parse::<f64>().unwrap_or(0.0) / d.parse::<f64>().unwrap_or(1.0);
            (v - g).abs() < 1e-12
        })
        .map_or_else(|| format!("{g:.4}"), str::to_string)
}

/// The fractional report: one run's sections (several runs are not pooled).
pub const REPORT: ModelReport = ModelReport {
    model: "fractional",
    sections: |run| Ok(sections(run)),
    pooled: None,
};

/// The report's fractional sections.
pub fn sections(run: &RunData) -> Vec<Section> {
    let pts: Vec<(usize, &FractionalParams, Vec<(f64, f64, f64)>)> = run
        .plan
        .points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| match &p.model {
            ModelSpec::Fractional(f) => Some((i, f, run.series(i, "density").map(curve)?)),
            _ => None,
        })
        .collect();
    let mut out = Vec::new();
    let family: Vec<&(usize, &FractionalParams, Vec<(f64, f64, f64)>)> =
        pts.iter().filter(|p| p.1.switch.is_none()).collect();
    let grid = |c: &[(f64, f64, f64)]| -> Vec<f64> {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, 0.0f64), |a, r| (a.0.min(r.0), a.1.max(r.0)));
        (0..=200)
            .map(|k| lo * (hi / lo).powf(f64::from(k) / 200.0))
            .collect()
    };

    for estimator in [Estimator::Point, Estimator::Thesis] {
        let fam: Vec<_> = family
            .iter()
            .filter(|p| p.1.estimator == estimator)
            .collect();
        if fam.is_empty() {
            continue;
        }
        let name = match estimator {
            Estimator::Point => "point",
            Estimator::Thesis => "thesis (event-weighted)",
        };
        let mut s = Section::new(format!(
            "Density ρ(t), {name} estimator (thesis fig. 8.2.2)"
        ));
        let mut chart = Chart::new("Fractional compaction", "t", "ρ(t)")
            .with_scales(Scale::Log10, Scale::Linear)
            .with_legend(LegendPos::TopLeft)
            .with_grid(true);
        for (k, (i, p, c)) in fam.iter().map(|x| (x.0, x.1, &x.2)).enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let alpha = alpha_of_gamma(p.gamma);
            let label = format!("γ = {}, α = {alpha:.3}", gamma_text(p.gamma));
            let shown = thin(c, 40);
            chart.push(
                Series::points(label, shown.iter().map(|r| (r.0, r.1)).collect())
                    .with_y_err(shown.iter().map(|r| r.2).collect())
                    .with_color(colour),
            );
            chart.push(
                Series::line(
                    "",
                    grid(c).iter().map(|&t| (t, exact_density(p, t))).collect(),
                )
                .with_color(colour),
            );
            let tau_exact = relaxation_time(p);
            match ml_fit(run, i, "density", 0.0).unwrap_or_else(|| Err("no curve".into())) {
                Ok(f) => {
                    chart.push(
                        Series::line(
                            "",
                            grid(c).iter().map(|&t| (t, f.fit.evaluate(t))).collect(),
                        )
                        .with_color(colour)
                        .with_dash(Dash::Dashed),
                    );
                    let (quote_alpha, quote_tau) = (f.quote("alpha"), f.quote("tau"));
                    let f = &f.fit;
                    let thesis_alpha = thesis::FRACTIONAL_ORDERS
                        .iter()
                        .find(|r| (r.1 - alpha).abs() < 1e-9)
                        .map_or(String::new(), |r| {
                            format!("; thesis: α = {} at γ = {}", r.1, r.0)
                        });
                    s.compare(
                        format!("α of the ML fit, γ = {}", gamma_text(p.gamma)),
                        format!("{} (χ²/dof {:.2})", quote_alpha, f.chi2_per_dof),
                        format!("exact γ/(1+γ) = {alpha:.4}{thesis_alpha}"),
                    );
                    s.compare(
                        format!("τ_r of the ML fit, γ = {}", gamma_text(p.gamma)),
                        if f.determined {
                            quote_tau
                        } else {
                            format!("{quote_tau} (the fit: {})", f.notes.join("; "))
                        },
                        format!("exact ω^(−1/α) = {tau_exact:.4e}"),
                    );
                }
                Err(e) => s.compare(
                    format!("ML fit, γ = {}", gamma_text(p.gamma)),
                    format!("no fit: {e}"),
                    format!("exact α = {alpha:.4}, τ_r = {tau_exact:.4e}"),
                ),
            }
            if estimator == Estimator::Point {
                let z_max = c
                    .iter()
                    .map(|r| ((r.1 - exact_density(p, r.0)) / r.2).abs())
                    .filter(|z| z.is_finite())
                    .fold(0.0, f64::max);
                s.compare(
                    format!(
                        "largest |z| against the exact law, γ = {}",
                        gamma_text(p.gamma)
                    ),
                    format!("{z_max:.2} over {} bins", c.len()),
                    "exact law: |z| ≲ 3.5 expected for hundreds of bins".to_string(),
                );
            }
        }
        s.notes.push(
            "Fit uncertainties are the batch standard errors (the fit repeated on 16 \
             independent sub-ensembles), as `granular fit` gives them; χ²/dof treats the bins \
             as independent, which they are not (every bin of a realization comes from one \
             trajectory), so it is no goodness of fit: the largest |z| against the exact law \
             is the test."
                .to_string(),
        );
        s.chart(
            &format!(
                "fractional_rho_t_{}",
                if estimator == Estimator::Point {
                    "point"
                } else {
                    "thesis"
                }
            ),
            format!(
                "Ensemble mean density ρ(t) with standard errors ({name} estimator; markers at most 40 \
                 of the bins); solid: the \
                 exact law ρ_∞ − (ρ_∞ − ρ_0)·E_α(−(t/τ_r)^α), τ_r = ω^(−1/α); dashed: the \
                 weighted Mittag-Leffler fit."
            ),
            chart,
        );
        out.push(s);
    }

    // Thesis estimator against the exact law (the point estimator's mean), and against the
    // point estimator's curve when the run holds one at the same parameters.
    let pairs: Vec<_> = family
        .iter()
        .filter(|p| p.1.estimator == Estimator::Thesis)
        .map(|th| {
            let twin = family.iter().find(|pt| {
                pt.1.estimator == Estimator::Point
                    && FractionalParams {
                        estimator: Estimator::Thesis,
                        ..pt.1.clone()
                    } == *th.1
            });
            (*th, twin.copied())
        })
        .collect();
    if !pairs.is_empty() {
        let mut s = Section::new("Thesis estimator against the point estimator");
        let mut chart = Chart::new(
            "Bias of the event-weighted estimator",
            "t",
            "(ρ − ρ_{exact}) / σ",
        )
        .with_scales(Scale::Log10, Scale::Linear)
        .with_grid(true);
        let z = |p: &FractionalParams, c: &[(f64, f64, f64)]| -> Vec<(f64, f64)> {
            c.iter()
                .map(|r| (r.0, (r.1 - exact_density(p, r.0)) / r.2))
                .filter(|q| q.1.is_finite())
                .collect()
        };
        let mean = |v: &[(f64, f64)]| v.iter().map(|q| q.1).sum::<f64>() / v.len().max(1) as f64;
        for (k, (th, twin)) in pairs.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let zt = z(th.1, &th.2);
            let point_z = twin.map_or("no point-estimator twin in this run".to_string(), |pt| {
                format!("point estimator: {:+.2}", mean(&z(pt.1, &pt.2)))
            });
            s.compare(
                format!(
                    "mean z of the thesis estimator, γ = {}",
                    gamma_text(th.1.gamma)
                ),
                format!("{:+.2} over {} bins ({point_z})", mean(&zt), zt.len()),
                "the point estimator's mean is the exact law: z = 0 ± 1/√bins".to_string(),
            );
            chart.push(
                Series::line(
                    format!("thesis estimator, γ = {}", gamma_text(th.1.gamma)),
                    zt,
                )
                .with_color(colour),
            );
            if let Some(pt) = twin {
                chart.push(
                    Series::line(
                        format!("point estimator, γ = {}", gamma_text(pt.1.gamma)),
                        z(pt.1, &pt.2),
                    )
                    .with_color(colour)
                    .with_dash(Dash::Dotted),
                );
            }
        }
        s.chart(
            "fractional_estimators",
            "Deviation of the thesis's event-weighted estimator from the exact law (the point \
             estimator's ensemble mean), in standard errors of each bin; dotted: the point \
             estimator, when the run holds it at the same parameters.",
            chart,
        );
        out.push(s);
    }

    // Memory effect: switch points (figs. 8.3.1, 8.3.2).
    let switches: Vec<_> = pts.iter().filter(|p| p.1.switch.is_some()).collect();
    if !switches.is_empty() {
        let mut s = Section::new("Memory effect: intensity switches (thesis figs. 8.3.1, 8.3.2)");
        for (k, (_, p, c)) in switches.iter().map(|x| (x.0, x.1, &x.2)).enumerate() {
            let sw = p.switch.expect("a switch point");
            let col = PALETTE[0];
            let mut chart = Chart::new(
                format!(
                    "Intensity switch γ = {} → {} at t_{{w}}",
                    gamma_text(sw.gamma_from),
                    gamma_text(sw.gamma_to)
                ),
                "t",
                "ρ(t)",
            )
            .with_scales(Scale::Log10, Scale::Linear)
            .with_legend(LegendPos::TopLeft)
            .with_grid(true);
            let shown = thin(c, 60);
            chart.push(
                Series::points(
                    format!(
                        "γ = {} → {} at t_{{w}} = {:.3e}",
                        gamma_text(sw.gamma_from),
                        gamma_text(sw.gamma_to),
                        sw.t_w
                    ),
                    shown.iter().map(|r| (r.0, r.1)).collect(),
                )
                .with_y_err(shown.iter().map(|r| r.2).collect())
                .with_color(col),
            );
            for (g, dash) in [(sw.gamma_from, Dash::Dashed), (sw.gamma_to, Dash::Dotted)] {
                let q = FractionalParams {
                    gamma: g,
                    ..(*p).clone()
                };
                chart.push(
                    Series::line(
                        format!("exact, constant γ = {}", gamma_text(g)),
                        grid(c).iter().map(|&t| (t, exact_density(&q, t))).collect(),
                    )
                    .with_color(Color::BLACK)
                    .with_dash(dash),
                );
            }
            let (lo, hi) = chart_y(&[c]);
            chart.push(
                Series::line("", vec![(sw.t_w, lo), (sw.t_w, hi)])
                    .with_color(Color::BLACK)
                    .with_dash(Dash::Dotted),
            );
            let stem = if switches.len() == 1 {
                "fractional_memory".to_string()
            } else {
                format!("fractional_memory_{}", k + 1)
            };
            s.chart(
                &stem,
                format!(
                    "Mean density of the run whose intensity switches from γ = {} to {} at \
                     t_w = {:.4e} (vertical dotted line), with the exact laws of constant γ_1 \
                     (dashed) and γ_2 (dotted): after the switch the curve leaves γ_1's law \
                     and, in time, relaxes to γ_2's ρ_∞.",
                    gamma_text(sw.gamma_from),
                    gamma_text(sw.gamma_to),
                    sw.t_w
                ),
                chart,
            );
            let at_w = c.iter().min_by(|a, b| {
                (a.0 / sw.t_w)
                    .ln()
                    .abs()
                    .total_cmp(&(b.0 / sw.t_w).ln().abs())
            });
            if let Some(r) = at_w {
                s.compare(
                    format!(
                        "ρ near t_w = {:.3e} (bin at t = {:.3e}), γ {} → {}",
                        sw.t_w,
                        r.0,
                        gamma_text(sw.gamma_from),
                        gamma_text(sw.gamma_to)
                    ),
                    pm(r.1, r.2),
                    format!(
                        "thesis fig. 8.3.2: ρ_w = {} at t_w = {:.4e} (γ = 3/2 and 11/9)",
                        thesis::FRACTIONAL_MEMORY_RHO_W,
                        thesis::FRACTIONAL_MEMORY_T_W
                    ),
                );
            }
        }
        out.push(s);
    }
    out
}

fn chart_y(curves: &[&Vec<(f64, f64, f64)>]) -> (f64, f64) {
    curves
        .iter()
        .flat_map(|c| c.iter().map(|r| r.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
            (a.0.min(v), a.1.max(v))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_density_runs_from_rho_u_to_rho_inf_on_tau_r() {
        let p = FractionalParams::thesis(1.0);
        // ρ_0 = a/b = 1/3; ρ_∞ = (1 + γ/3)/(1 + γ) = 2/3 at γ = 1.
        assert!((exact_density(&p, 0.0) - 1.0 / 3.0).abs() < 1e-12);
        assert!((exact_density(&p, 1e30) - 2.0 / 3.0).abs() < 1e-6);
        // τ_r = ω^(−1/α) = 100² at α = 1/2; E_{1/2}(−1) = e·erfc(1) = 0.4275835762...
        assert!((relaxation_time(&p) - 1e4).abs() < 1e-6);
        let e = 0.427_583_576_155_807;
        let want = 2.0 / 3.0 - (2.0 / 3.0 - 1.0 / 3.0) * e;
        assert!((exact_density(&p, 1e4) - want).abs() < 1e-12);
        // A switch is ignored: the law of the starting γ.
        let mut q = p.clone();
        q.switch = Some(worker::models::fractional::Switch {
            gamma_from: 1.0,
            gamma_to: 1.5,
            t_w: 10.0,
        });
        assert_eq!(exact_density(&q, 1e4), exact_density(&p, 1e4));
        assert_eq!(gamma_text(3.0 / 7.0), "3/7");
        assert_eq!(gamma_text(0.9), "0.9000");
    }
}
