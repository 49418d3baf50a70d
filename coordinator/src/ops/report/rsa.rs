//! Reversible dimer RSA (thesis ch. 9; docs/rsa.md#analyses): the report's RSA sections, drawn
//! from the chapter's analyses in `worker::analysis::rsa`, and the run file read into its
//! [`RsaPoint`]s ([`points_of`]).
//!
//! The analyses work on [`RsaPoint`]s (one protocol's θ(t) and t_θ curves, read from a run file
//! by [`points_of`]), from one run or pooled from several (`granular report A.mcap B.mcap …`).
//! Points of the two conventions are analysed apart, each against the thesis's numbers, and
//! shown side by side when both are present.
//! - [`RsaPoint::equilibrium`]: θ_eq of a constant P_des: exact for `text`
//!   ([`equilibrium_coverage`]); for `thesis`, which has no closed form, the coverage of the
//!   last time bin, flagged as not settled when it still differs from the bin a decade earlier
//!   by more than 3σ;
//! - [`crossings`]: where two mean θ(t) curves cross (the second interpolated linearly in ln t
//!   at the first's bins; bins where the difference is below 2σ are ignored);
//! - [`power_law`]: t_θ ∝ P_des^(−γ) by weighted least squares of ln t_θ on ln P_des
//!   (σ = sem/mean, first order in sem/mean; exact for noiseless data), at each level over the
//!   small P_des: from the smallest up to half the level's grid P_min (≥ 3 of them);
//! - [`p_min_levels`]: P_min(θ), the constant P_des that reaches θ soonest on the grid of
//!   constant protocols, refined by the vertex of a weighted parabola in (ln P, ln t_θ) when the
//!   grid minimum is interior (exact when ln t_θ is quadratic in ln P; otherwise accurate to the
//!   grid spacing squared near a smooth minimum);
//! - [`fit_p_min`]: P_min = P_1 + P_2·exp(−λθ) over the [`falling_branch`] of the refined
//!   P_min(θ), by unweighted least squares, variable projection
//!   (P_1, P_2 solved exactly for each λ; λ by a log grid then golden section), standard errors
//!   from s²·(JᵀJ)⁻¹; it needs ≥ 4 levels and fails (None) when the curvature is unresolved;
//! - [`p_at_equilibrium`]: the P_des whose θ_eq is a given coverage (exact inverse for `text`,
//!   linear interpolation between settled constant points for `thesis`).
//!
//! Only candidates with θ_eq(P_des) > θ ([`RsaPoint::equilibrates_above`]) enter P_min(θ):
//! the others reach θ only by finite-size fluctuations, with a t_θ that grows without bound
//! with L.

use super::page::{ModelReport, RunData, Section, curve, pm, spread};
use super::rsa_conventions::{p_label, side_by_side};
use super::thesis_reference as thesis;
use plot::{Chart, Color, Dash, LegendPos, PALETTE, Scale, Series};
use worker::analysis::rsa::{
    RsaPoint, constants, crossings, levels, longest_at, p_at_equilibrium, p_min_levels, power_law,
    weighted_mean,
};
use worker::models::ModelSpec;
use worker::models::rsa::protocol::Protocol;
use worker::models::rsa::{Convention, equilibrium_coverage, jamming_coverage};

/// The RSA points of a run (empty for another model).
pub fn points_of(run: &RunData) -> Vec<RsaPoint> {
    let mut out = Vec::new();
    for (i, p) in run.plan.points.iter().enumerate() {
        let ModelSpec::Rsa(r) = &p.model else {
            continue;
        };
        let constant = match r.protocol.protocol() {
            Protocol::Constant { p } => Some(*p),
            _ => None,
        };
        let t_theta = run
            .series(i, "t_theta")
            .map(|s| {
                s.rows
                    .iter()
                    .map(|r| (r.axis, r.mean, r.sem, r.n))
                    .collect()
            })
            .unwrap_or_default();
        let coverage = run.series(i, "coverage");
        let lattices = coverage
            .and_then(|s| s.rows.iter().map(|r| r.n).max())
            .unwrap_or(p.realizations);
        out.push(RsaPoint {
            label: p.label.clone(),
            protocol: r.protocol.text().to_string(),
            constant,
            convention: r.convention,
            sites: r.lattice,
            lattices,
            coverage: coverage.map(curve).unwrap_or_default(),
            t_theta,
        });
    }
    out
}

/// `value − reference` in standard errors, signed, one decimal ("–" without an error).
fn z(value: f64, stderr: f64, reference: f64) -> String {
    if stderr > 0.0 && value.is_finite() {
        format!("z = {:+.1}", (value - reference) / stderr)
    } else {
        "z –".into()
    }
}

/// The rsa report: one run's sections, or several runs pooled (chapter 9's sweeps need runs
/// of different lengths).
pub const REPORT: ModelReport = ModelReport {
    model: "rsa",
    sections: |run| Ok(sections(run)),
    pooled: Some(pooled),
};

/// The provenance lines and sections of several rsa runs pooled: every point of every run,
/// and one line per run.
pub fn pooled(
    runs: &[(String, &RunData)],
) -> Result<(Vec<String>, Vec<Section>), runfile::domain::input::InputError> {
    let mut points = Vec::new();
    let mut provenance = Vec::new();
    for (name, run) in runs {
        let m = &run.file.meta;
        let pts = points_of(run);
        provenance.push(format!(
            "{name}: {} points, {} lattices each, master seed {}, run {} started {}{}",
            pts.len(),
            pts.iter().map(|p| p.lattices).min().unwrap_or_default(),
            m.master_seed,
            m.run_id,
            m.started,
            if run.partial() {
                " (interrupted: its committed units only, partial)"
            } else {
                ""
            }
        ));
        points.extend(pts);
    }
    Ok((provenance, sections_of(&points)))
}

/// The report's RSA sections of one run.
pub fn sections(run: &RunData) -> Vec<Section> {
    sections_of(&points_of(run))
}

/// How a convention's sections and chart files are named: (file suffix, words).
fn tag(c: Convention) -> (&'static str, &'static str) {
    match c {
        Convention::Thesis => ("", "thesis convention"),
        Convention::Text => ("_text", "text convention"),
    }
}

/// The RSA sections of any set of points (one run's, or pooled from several runs): each
/// convention's analyses, then, when both are present, the two side by side.
pub fn sections_of(points: &[RsaPoint]) -> Vec<Section> {
    let mut out = Vec::new();
    let by =
        |c: Convention| -> Vec<&RsaPoint> { points.iter().filter(|p| p.convention == c).collect() };
    for c in Convention::ALL {
        let pts = by(c);
        if !pts.is_empty() {
            out.extend(convention_sections(c, &pts));
        }
    }
    let (thesis_pts, text_pts) = (by(Convention::Thesis), by(Convention::Text));
    if !thesis_pts.is_empty() && !text_pts.is_empty() {
        out.push(side_by_side(&thesis_pts, &text_pts));
    }
    out
}

/// The late coverage of a constant point as a table entry: θ at the last bin, and whether it
/// has settled.
fn late_entry(pt: &RsaPoint) -> String {
    match pt.late() {
        None => "–".into(),
        Some(l) => {
            let mut s = format!("{} at t = {:.2e}", pm(l.theta, l.sem), l.t);
            if !l.settled() {
                s.push_str(&format!(
                    " (not settled: {} over the last decade)",
                    pm(l.drift.0, l.drift.1)
                ));
            }
            s
        }
    }
}

fn convention_sections(c: Convention, pts: &[&RsaPoint]) -> Vec<Section> {
    let (suffix, words) = tag(c);
    let stem = |s: &str| format!("{s}{suffix}");
    let mut out = Vec::new();
    let consts = constants(pts);
    let others: Vec<&RsaPoint> = pts
        .iter()
        .copied()
        .filter(|p| p.constant.is_none())
        .collect();
    let t_max = pts
        .iter()
        .flat_map(|p| p.coverage.iter().map(|r| r.0))
        .fold(1.0, f64::max);
    let t_min = pts
        .iter()
        .flat_map(|p| p.coverage.iter().map(|r| r.0))
        .fold(t_max, f64::min);
    let jam = jamming_coverage(c);

    // θ(t) and the equilibrium table, fig. 9.2.1 and table 9.2.1.
    let mut s = Section::new(format!(
        "Coverage θ(t) and θ_∞ (thesis fig. 9.2.1, table 9.2.1), {words}"
    ));
    let mut chart = Chart::new(
        format!("Coverage of reversible dimer RSA ({words})"),
        "t (attempts per site)",
        "θ(t)",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_legend(LegendPos::BottomRight)
    .with_grid(true);
    let mut by_p: Vec<&RsaPoint> = pts
        .iter()
        .copied()
        .filter(|p| p.constant.is_some())
        .collect();
    by_p.sort_by(|a, b| {
        a.constant
            .unwrap_or(0.0)
            .total_cmp(&b.constant.unwrap_or(0.0))
    });
    let mut drawn: Vec<&RsaPoint> =
        if !others.is_empty() && others.len() + by_p.len() > PALETTE.len() {
            // time-dependent protocols get their own chart below
            spread(&by_p, PALETTE.len() - 1)
        } else {
            spread(&by_p, PALETTE.len())
        };
    if others.len() + drawn.len() <= PALETTE.len() {
        drawn.extend(others.iter().copied());
    }
    for (k, p) in drawn.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        chart.push(
            Series::line(
                p.constant.map_or_else(|| p.protocol.clone(), p_label),
                p.coverage.iter().map(|r| (r.0, r.1)).collect(),
            )
            .with_color(colour),
        );
        if let Some(e) = p.equilibrium().filter(|e| e.exact) {
            chart.push(
                Series::line("", vec![(t_min, e.theta), (t_max, e.theta)])
                    .with_color(colour)
                    .with_dash(Dash::Dashed),
            );
        }
    }
    chart.push(
        Series::line("θ_{jam}", vec![(t_min, jam), (t_max, jam)])
            .with_color(Color::BLACK)
            .with_dash(Dash::Dotted),
    );
    let jam_reference = format!(
        "exact {jam:.6}; thesis {} (exact − thesis = {:+.4})",
        thesis::RSA_JAMMING,
        jam - thesis::RSA_JAMMING
    );
    match pts
        .iter()
        .find(|p| p.constant == Some(0.0))
        .and_then(|p| p.late())
    {
        Some(l) => s.compare(
            "jamming coverage θ_jam, P_des = 0",
            format!(
                "{} at t = {:.2e} ({})",
                pm(l.theta, l.sem),
                l.t,
                z(l.theta, l.sem, jam)
            ),
            jam_reference,
        ),
        None => s.compare(
            "jamming coverage θ_jam, P_des = 0",
            "no P_des = 0 point",
            jam_reference,
        ),
    }
    for (p, pt) in &consts {
        let exact = equilibrium_coverage(c, *p);
        let late = pt.late();
        let mut reference = match thesis::rsa_equilibrium(*p) {
            Some(v) => format!(
                "table 9.2.1: {v} ({})",
                late.map_or("–".into(), |l| z(l.theta, l.sem, v))
            ),
            None => "not in table 9.2.1".into(),
        };
        if let Some(e) = exact {
            reference.push_str(&format!(
                "; exact θ_eq {e:.4} ({})",
                late.map_or("–".into(), |l| z(l.theta, l.sem, e))
            ));
        }
        let mut entry = late_entry(pt);
        if let Some(long) = longest_at(pts, *p, pt) {
            entry.push_str(&format!(
                "; longest run (L = {}, {} lattices): {}",
                long.sites,
                long.lattices,
                late_entry(long)
            ));
            if let (Some(v), Some(l)) = (thesis::rsa_equilibrium(*p), long.late()) {
                reference.push_str(&format!("; longest run {}", z(l.theta, l.sem, v)));
            }
        }
        s.compare(format!("θ_∞, P_des = {p}"), entry, reference);
    }
    // where the curves cross (the thesis: all near t_1 = 12, θ ≈ 0.8783)
    let in_range: Vec<&(f64, &RsaPoint)> = consts.iter().filter(|(p, _)| *p <= 0.05).collect();
    let mut first: Vec<(f64, f64)> = Vec::new();
    let mut pairs = 0;
    for (i, (_, a)) in in_range.iter().enumerate() {
        for (_, b) in in_range.iter().skip(i + 1) {
            pairs += 1;
            if let Some(x) = crossings(&a.coverage, &b.coverage).first() {
                first.push((x.t, x.theta));
            }
        }
    }
    if pairs > 0 {
        let quartiles = |mut v: Vec<f64>| -> (f64, f64, f64) {
            v.sort_by(f64::total_cmp);
            let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
            (at(0.25), at(0.5), at(0.75))
        };
        let this = if first.is_empty() {
            "no pair crosses".to_string()
        } else {
            let (t1, t2, t3) = quartiles(first.iter().map(|x| x.0).collect());
            let (h1, h2, h3) = quartiles(first.iter().map(|x| x.1).collect());
            format!(
                "median t = {t2:.1} (quartiles {t1:.1}–{t3:.1}), θ = {h2:.4} ({h1:.4}–{h3:.4}); \
                 {} of {pairs} pairs cross",
                first.len()
            )
        };
        s.compare(
            "first crossing of the θ(t) curves, pairs of constant P_des ≤ 0.05",
            this,
            format!(
                "thesis: all cross near t = {}, θ ≈ {}",
                thesis::RSA_CROSSING.0,
                thesis::RSA_CROSSING.1
            ),
        );
    }
    let (p_hi, p_lo, w0, w1) = thesis::RSA_HIGHER_P_AHEAD;
    let find = |p: f64| {
        consts
            .iter()
            .find(|(q, _)| (q - p).abs() < 1e-12)
            .map(|x| x.1)
    };
    if let (Some(hi), Some(lo)) = (find(p_hi), find(p_lo)) {
        let x = crossings(&hi.coverage, &lo.coverage);
        let start = x.iter().position(|c| c.a_ahead_after);
        let this = match start {
            None => format!("P_des = {p_hi} is never ahead by 2σ"),
            Some(k) => match x.get(k + 1) {
                Some(end) => format!(
                    "P_des = {p_hi} ahead for {:.1} < t < {:.0} (θ {:.4} → {:.4})",
                    x[k].t, end.t, x[k].theta, end.theta
                ),
                None => format!("P_des = {p_hi} ahead from t = {:.1} to the end", x[k].t),
            },
        };
        s.compare(
            format!("window where θ(t) at P_des = {p_hi} exceeds that at {p_lo}"),
            this,
            format!("thesis: {w0} ≲ t ≲ {w1}"),
        );
    }
    match p_at_equilibrium(c, &consts, jam) {
        Some((p, se)) => s.compare(
            "P_des^B: θ_eq(P_des) = θ_jam",
            if se > 0.0 {
                format!(
                    "{} (interpolated between settled constant points)",
                    pm(p, se)
                )
            } else {
                format!("exact {p:.4}")
            },
            format!("thesis: ≈ {}", thesis::RSA_P_B),
        ),
        None => s.compare(
            "P_des^B: θ_eq(P_des) = θ_jam",
            "no two settled constant points bracket θ_jam",
            format!("thesis: ≈ {}", thesis::RSA_P_B),
        ),
    }
    s.chart(
        &stem("rsa_theta_t"),
        format!(
            "Mean coverage θ(t) per protocol ({words}; at most seven, evenly spread in P_des){}; \
             dotted: the exact jamming coverage {jam:.6}.",
            if c == Convention::Text {
                "; dashed: the exact θ_eq = 1 − (1 + 2/P_des)^(−1/2) of each constant P_des"
            } else {
                ""
            }
        ),
        chart,
    );
    if !others.is_empty() && !drawn.iter().any(|p| p.constant.is_none()) {
        let mut chart = Chart::new(
            format!("Coverage under time-dependent protocols ({words})"),
            "t (attempts per site)",
            "θ(t)",
        )
        .with_scales(Scale::Log10, Scale::Linear)
        .with_legend(LegendPos::BottomRight)
        .with_grid(true);
        for (k, p) in spread(&others, PALETTE.len()).iter().enumerate() {
            chart.push(
                Series::line(
                    p.protocol.clone(),
                    p.coverage.iter().map(|r| (r.0, r.1)).collect(),
                )
                .with_color(PALETTE[k % PALETTE.len()]),
            );
        }
        s.chart(
            &stem("rsa_theta_t_protocols"),
            format!(
                "Mean coverage θ(t) under the time-dependent protocols ({words}; at most seven \
                 shown)."
            ),
            chart,
        );
    }
    out.push(s);

    let pmin = p_min_levels(&consts, &levels());

    // t_θ(P_des) and γ, fig. 9.2.2.
    if consts.len() >= 3 {
        let mut s = Section::new(format!(
            "Time to reach θ at constant P_des, t_θ ∝ P_des^(−γ) (thesis fig. 9.2.2, eq. 9.2.1), \
             {words}"
        ));
        let mut chart = Chart::new(
            format!("t_{{θ}} against P_{{des}} ({words})"),
            "P_{des}",
            "t_{θ}",
        )
        .with_scales(Scale::Log10, Scale::Log10)
        .with_legend(LegendPos::TopRight);
        let mut fits = Vec::new();
        for l in &pmin {
            let pts: Vec<(f64, f64, f64)> = consts
                .iter()
                .filter(|(p, _)| *p <= 0.5 * l.p_grid)
                .filter_map(|(p, pt)| pt.t_at(l.theta).map(|(m, e)| (*p, m, e)))
                .collect();
            if pts.len() < 3 {
                continue;
            }
            if let Some(fit) = power_law(&pts) {
                fits.push((l.theta, pts, fit));
            }
        }
        let (g, ge) = thesis::RSA_T_THETA_EXPONENT;
        for (th, pts, fit) in &fits {
            let (lo, hi) = (pts[0].0, pts[pts.len() - 1].0);
            s.compare(
                format!("γ, θ = {th:.3} (P_des {lo}–{hi}, {} values)", pts.len()),
                format!(
                    "{} (χ²/dof {:.2}{})",
                    pm(fit.exponent, fit.exponent_se_scaled()),
                    fit.chi2_per_dof,
                    if fit.chi2_per_dof > 1.0 {
                        ": ± scaled by √(χ²/dof), the power law does not hold within the errors"
                    } else {
                        ""
                    }
                ),
                format!(
                    "thesis: {g} ± {ge} ({})",
                    z(fit.exponent, fit.exponent_se_scaled().hypot(ge), g)
                ),
            );
        }
        if fits.is_empty() {
            s.notes.push(
                "No level has three constant P_des below half its grid P_min reached by every \
                 lattice: no power-law fit."
                    .into(),
            );
        } else {
            let levels: Vec<(f64, f64)> = fits
                .iter()
                .map(|f| (f.2.exponent, f.2.exponent_se_scaled()))
                .collect();
            let (mean, mean_se, levels_chi2) =
                weighted_mean(&levels).unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            let (lo, hi) = fits
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, f| {
                    (a.0.min(f.2.exponent), a.1.max(f.2.exponent))
                });
            let p_lo = fits.iter().map(|f| f.1[0].0).fold(f64::INFINITY, f64::min);
            let p_hi = fits
                .iter()
                .map(|f| f.1[f.1.len() - 1].0)
                .fold(0.0, f64::max);
            s.compare(
                format!(
                    "γ, weighted mean over {} levels θ = {:.3}–{:.3} (P_des {p_lo}–{p_hi})",
                    fits.len(),
                    fits[0].0,
                    fits[fits.len() - 1].0
                ),
                format!(
                    "{} (levels range {lo:.3}–{hi:.3}, median {:.3}{})",
                    pm(mean, mean_se),
                    {
                        let mut g: Vec<f64> = fits.iter().map(|f| f.2.exponent).collect();
                        g.sort_by(f64::total_cmp);
                        0.5 * (g[(g.len() - 1) / 2] + g[g.len() / 2])
                    },
                    if levels_chi2 > 1.0 {
                        format!(
                            "; the levels disagree, χ²/dof {levels_chi2:.1}: no single γ, ± scaled"
                        )
                    } else {
                        String::new()
                    }
                ),
                format!("thesis: {g} ± {ge} ({})", z(mean, mean_se.hypot(ge), g)),
            );
        }
        for (k, (th, pts, fit)) in spread(&fits.iter().collect::<Vec<_>>(), 4)
            .into_iter()
            .enumerate()
        {
            let colour = PALETTE[k % PALETTE.len()];
            let all: Vec<(f64, f64, f64)> = consts
                .iter()
                .filter_map(|(p, pt)| pt.t_at(*th).map(|(m, e)| (*p, m, e)))
                .collect();
            chart.push(
                Series::points(
                    format!("θ = {th:.3}"),
                    all.iter().map(|q| (q.0, q.1)).collect(),
                )
                .with_y_err(all.iter().map(|q| q.2).collect())
                .with_color(colour),
            );
            chart.push(
                Series::line(
                    format!("fit, γ = {:.3}", fit.exponent),
                    [pts[0].0, pts[pts.len() - 1].0]
                        .iter()
                        .map(|&p| (p, fit.amplitude * p.powf(-fit.exponent)))
                        .collect(),
                )
                .with_color(colour)
                .with_dash(Dash::Dashed),
            );
        }
        s.chart(
            &stem("rsa_t_theta_vs_p"),
            format!(
                "Mean first-passage time t_θ against constant P_des at a few levels θ ({words}), \
                 with weighted power-law fits t_θ ∝ P_des^(−γ) over the small P_des (up to half \
                 the level's fastest constant P_des)."
            ),
            chart,
        );
        out.push(s);
    }

    // P_min(θ), fig. 9.2.3.
    out.extend(super::rsa_p_min::section(c, words, &stem, &consts, &pmin));

    // Time-dependent protocols against the best constant, 9.2.1–9.2.3.
    if !others.is_empty() && !pmin.is_empty() {
        let mut s = Section::new(format!(
            "Time-dependent protocols against the best constant P_des (thesis 9.2.1–9.2.3, fig. \
             9.2.3.2), {words}"
        ));
        let mut chart = Chart::new(
            format!("Protocols against the best constant P_{{des}} ({words})"),
            "θ",
            "t_{θ}(protocol) / t_{θ}(best constant)",
        )
        .with_scales(Scale::Linear, Scale::Log10)
        .with_legend(LegendPos::TopLeft)
        .with_grid(true);
        let drawn_others = spread(&others, PALETTE.len());
        let windows = [
            (
                thesis::RSA_DENSITY_SAVING_WINDOW_MID,
                format!("{:.0} %", 100.0 * thesis::RSA_DENSITY_PROTOCOL_SAVING_MID),
            ),
            (
                thesis::RSA_DENSITY_SAVING_WINDOW,
                format!(
                    "{:.0}–{:.0} %",
                    100.0 * thesis::RSA_DENSITY_PROTOCOL_SAVING.0,
                    100.0 * thesis::RSA_DENSITY_PROTOCOL_SAVING.1
                ),
            ),
        ];
        for pt in &others {
            let mut ratios = Vec::new();
            for l in &pmin {
                if let Some((t, e)) = pt.t_at(l.theta) {
                    let (tb, sb) = l.t_grid;
                    let r = t / tb;
                    ratios.push((l.theta, r, r * ((e / t).powi(2) + (sb / tb).powi(2)).sqrt()));
                }
            }
            for ((lo, hi), reference) in &windows {
                let inside: Vec<(f64, f64, f64)> = ratios
                    .iter()
                    .filter(|q| q.0 > *lo && q.0 < *hi)
                    .map(|q| (q.0, 1.0 - q.1, q.2))
                    .collect();
                let this = match (
                    inside.iter().min_by(|a, b| a.1.total_cmp(&b.1)),
                    inside.iter().max_by(|a, b| a.1.total_cmp(&b.1)),
                ) {
                    (Some(a), Some(b)) => format!(
                        "{} % (θ = {:.3}) to {} % (θ = {:.3}), {} levels",
                        pm(100.0 * a.1, 100.0 * a.2),
                        a.0,
                        pm(100.0 * b.1, 100.0 * b.2),
                        b.0,
                        inside.len()
                    ),
                    _ => "no level of the window reached by every lattice".into(),
                };
                s.compare(
                    format!("time saved, θ ∈ ({lo}, {hi}), {}", pt.protocol),
                    this,
                    format!("thesis, density-controlled: {reference}"),
                );
            }
            let Some(k) = drawn_others.iter().position(|q| std::ptr::eq(*q, *pt)) else {
                continue;
            };
            chart.push(
                Series::line_points(
                    pt.protocol.clone(),
                    ratios.iter().map(|q| (q.0, q.1)).collect(),
                )
                .with_y_err(ratios.iter().map(|q| q.2).collect())
                .with_color(PALETTE[k % PALETTE.len()]),
            );
        }
        let (lo, hi) = pmin.iter().fold((1.0f64, 0.0f64), |a, l| {
            (a.0.min(l.theta), a.1.max(l.theta))
        });
        chart.push(
            Series::line("equal time", vec![(lo, 1.0), (hi.max(lo + 1e-3), 1.0)])
                .with_color(Color::BLACK)
                .with_dash(Dash::Dotted),
        );
        s.chart(
            &stem("rsa_time_ratio"),
            format!(
                "Mean t_θ of each time-dependent protocol over that of the fastest constant \
                 P_des of the grid at the same level ({words}; below 1: the protocol is faster; \
                 at most seven protocols shown)."
            ),
            chart,
        );
        out.push(s);
    }
    out
}
