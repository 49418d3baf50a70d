//! Reversible dimer RSA (SPEC §2, thesis ch. 9): the chapter's analyses as a library, and the
//! report's RSA section built from them.
//!
//! The analyses work on [`RsaPoint`]s (one protocol's θ(t) and t_θ curves, read from a run file
//! by [`points_of`]), from one run or pooled from several:
//! - [`crossings`]: where two mean θ(t) curves cross (bins where the difference is below
//!   2σ are ignored; t interpolated linearly in ln t);
//! - [`power_law`]: t_θ ∝ P_des^(−γ) by weighted least squares of ln t_θ on ln P_des
//!   (σ = sem/mean, first order in sem/mean; exact for noiseless data);
//! - [`p_min_levels`]: P_min(θ), the constant P_des that reaches θ soonest on the grid of
//!   constant protocols, refined by the vertex of a weighted parabola in (ln P, ln t_θ) when the
//!   grid minimum is interior (exact when ln t_θ is quadratic in ln P; otherwise accurate to the
//!   grid spacing squared near a smooth minimum);
//! - [`fit_p_min`]: P_min = P_1 + P_2·exp(−λθ) by unweighted least squares, variable projection
//!   (P_1, P_2 solved exactly for each λ; λ by a log grid then golden section), standard errors
//!   from s²·(JᵀJ)⁻¹; it needs ≥ 4 levels and fails (None) when the curvature is unresolved;
//! - [`p_eq`]: the P_des whose equilibrium coverage (the oracle
//!   [`equilibrium_coverage`]) is θ.
//!
//! Only candidates with θ_eq(P_des) > θ enter P_min(θ): the others reach θ only by finite-size
//! fluctuations, with a t_θ that grows without bound with L.

use super::thesis_reference as thesis;
use super::{RunData, Section, curve, pm};
use plot::{Chart, Color, Dash, LegendPos, PALETTE, Scale, Series};
use worker::models::ModelSpec;
use worker::models::rsa::protocol::Protocol;
use worker::models::rsa::{Convention, jamming_coverage};

fn equilibrium_coverage(p: f64) -> f64 {
    worker::models::rsa::equilibrium_coverage(Convention::Text, p).unwrap_or(f64::NAN)
}

/// One protocol's curves.
#[derive(Debug, Clone, PartialEq)]
pub struct RsaPoint {
    /// Point label.
    pub label: String,
    /// Protocol text (`const:0.01`, …).
    pub protocol: String,
    /// P_des when the protocol is constant.
    pub constant: Option<f64>,
    /// Lattices (realizations) of the point.
    pub lattices: u64,
    /// θ(t): (t, mean, sem).
    pub coverage: Vec<(f64, f64, f64)>,
    /// t_θ: (θ, mean, sem, lattices that reached θ).
    pub t_theta: Vec<(f64, f64, f64, u64)>,
}

impl RsaPoint {
    /// Mean t_θ and its sem at level `theta`, if every lattice reached it.
    pub fn t_at(&self, theta: f64) -> Option<(f64, f64)> {
        self.t_theta
            .iter()
            .find(|r| (r.0 - theta).abs() < 1e-9)
            .filter(|r| r.3 == self.lattices && r.1.is_finite())
            .map(|r| (r.1, r.2))
    }
}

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
        out.push(RsaPoint {
            label: p.label.clone(),
            protocol: r.protocol.text().to_string(),
            constant,
            lattices: p.realizations,
            coverage: run.series(i, "coverage").map(curve).unwrap_or_default(),
            t_theta,
        });
    }
    out
}

/// The P_des > 0 whose equilibrium coverage is θ ∈ (0, 1): the inverse of
/// [`equilibrium_coverage`].
pub fn p_eq(theta: f64) -> f64 {
    2.0 / ((1.0 - theta).powi(-2) - 1.0)
}

/// A crossing of two mean θ(t) curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// Time of the crossing.
    pub t: f64,
    /// Coverage there (mean of the two curves in the bin after it).
    pub theta: f64,
    /// True if curve `a` is ahead after the crossing.
    pub a_ahead_after: bool,
}

/// Crossings of curves `a` and `b` (same time bins matched by value): sign changes of
/// θ_a − θ_b over the bins where |θ_a − θ_b| ≥ 2σ(θ_a − θ_b).
pub fn crossings(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)]) -> Vec<Crossing> {
    let mut out = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    for &(t, ma, sa) in a {
        let Some(&(_, mb, sb)) = b.iter().find(|r| (r.0 / t - 1.0).abs() < 1e-9) else {
            continue;
        };
        let d = ma - mb;
        let s = (sa * sa + sb * sb).sqrt();
        if !d.is_finite() || d.abs() < 2.0 * s {
            continue;
        }
        if let Some((t0, d0)) = last
            && d0.signum() != d.signum()
        {
            let f = d0 / (d0 - d);
            out.push(Crossing {
                t: (t0.ln() + f * (t.ln() - t0.ln())).exp(),
                theta: 0.5 * (ma + mb),
                a_ahead_after: d > 0.0,
            });
        }
        last = Some((t, d));
    }
    out
}

/// A power law t = A·P^(−γ).
#[derive(Debug, Clone, PartialEq)]
pub struct PowerLaw {
    /// Amplitude A.
    pub amplitude: f64,
    /// Exponent γ.
    pub exponent: f64,
    /// Standard error of γ from the weights.
    pub exponent_se: f64,
    /// χ²/dof (NaN with two points).
    pub chi2_per_dof: f64,
}

/// Weighted least squares of ln t on ln p, σ(ln t) = sem/t; None with fewer than 2 points or
/// a non-positive value.
pub fn power_law(points: &[(f64, f64, f64)]) -> Option<PowerLaw> {
    if points.len() < 2 || points.iter().any(|q| !(q.0 > 0.0 && q.1 > 0.0)) {
        return None;
    }
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(p, t, e) in points {
        let sigma = (e / t).max(1e-9);
        let w = 1.0 / (sigma * sigma);
        let (x, y) = (p.ln(), t.ln());
        s += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let det = s * sxx - sx * sx;
    if !(det > 0.0) {
        return None;
    }
    let b = (s * sxy - sx * sy) / det;
    let a = (sy - b * sx) / s;
    let chi2: f64 = points
        .iter()
        .map(|&(p, t, e)| ((t.ln() - a - b * p.ln()) / (e / t).max(1e-9)).powi(2))
        .sum();
    let dof = points.len() - 2;
    Some(PowerLaw {
        amplitude: a.exp(),
        exponent: -b,
        exponent_se: (s / det).sqrt(),
        chi2_per_dof: if dof == 0 {
            f64::NAN
        } else {
            chi2 / dof as f64
        },
    })
}

/// P_min at one level.
#[derive(Debug, Clone, PartialEq)]
pub struct PMinLevel {
    /// The level θ.
    pub theta: f64,
    /// Grid P_des with the smallest mean t_θ.
    pub p_grid: f64,
    /// Its mean t_θ and sem.
    pub t_grid: (f64, f64),
    /// Vertex of the parabola through the grid minimum and ≤ 2 neighbours each side, when the
    /// minimum is interior.
    pub p_refined: Option<f64>,
}

/// P_min(θ) at each of `levels` from constant points (see the module doc).
pub fn p_min_levels(constants: &[(f64, &RsaPoint)], levels: &[f64]) -> Vec<PMinLevel> {
    let mut sorted: Vec<(f64, &RsaPoint)> = constants.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    for &th in levels {
        let reached: Vec<(usize, f64, f64, f64)> = sorted
            .iter()
            .enumerate()
            .filter(|(_, (p, _))| *p > 0.0 && equilibrium_coverage(*p) > th)
            .filter_map(|(i, (p, pt))| pt.t_at(th).map(|(m, s)| (i, *p, m, s)))
            .collect();
        let Some(&(ib, pb, tb, sb)) = reached.iter().min_by(|a, b| a.2.total_cmp(&b.2)) else {
            continue;
        };
        let near: Vec<(f64, f64, f64)> = reached
            .iter()
            .filter(|r| r.0 + 2 >= ib && r.0 <= ib + 2)
            .map(|r| (r.1, r.2, r.3))
            .collect();
        let interior = reached.iter().any(|r| r.0 < ib) && reached.iter().any(|r| r.0 > ib);
        let p_refined = if interior && near.len() >= 3 {
            parabola_vertex(&near)
        } else {
            None
        };
        out.push(PMinLevel {
            theta: th,
            p_grid: pb,
            t_grid: (tb, sb),
            p_refined,
        });
    }
    out
}

/// Vertex P of the weighted least-squares parabola ln t = c0 + c1·x + c2·x², x = ln P, through
/// (P, t, sem) points, clamped to their range; None unless it opens upwards.
pub fn parabola_vertex(points: &[(f64, f64, f64)]) -> Option<f64> {
    let (mut m, mut r) = ([[0.0; 3]; 3], [0.0; 3]);
    for &(p, t, e) in points {
        let (x, y) = (p.ln(), t.ln());
        let w = 1.0 / (e / t).max(1e-4).powi(2);
        let b = [1.0, x, x * x];
        for a in 0..3 {
            r[a] += w * b[a] * y;
            for c in 0..3 {
                m[a][c] += w * b[a] * b[c];
            }
        }
    }
    let c = solve3(m, r)?;
    if !(c[2] > 0.0) {
        return None;
    }
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| {
            (a.0.min(q.0.ln()), a.1.max(q.0.ln()))
        });
    Some((-c[1] / (2.0 * c[2])).clamp(lo, hi).exp())
}

/// Solves m·x = r (Gaussian elimination, partial pivoting); None when singular.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    for c in 0..3 {
        let piv = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        if !(m[piv][c].abs() > 1e-14 * scale) {
            return None;
        }
        m.swap(c, piv);
        r.swap(c, piv);
        for row in c + 1..3 {
            let f = m[row][c] / m[c][c];
            for k in c..3 {
                m[row][k] -= f * m[c][k];
            }
            r[row] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| m[c][k] * x[k]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    Some(x)
}

/// The fit P_min = P_1 + P_2·exp(−λθ).
#[derive(Debug, Clone, PartialEq)]
pub struct ExponentialFit {
    /// (P_1, P_2, λ).
    pub params: [f64; 3],
    /// Their standard errors (NaN when JᵀJ is singular).
    pub stderr: [f64; 3],
    /// Root-mean-square residual.
    pub rms: f64,
}

impl ExponentialFit {
    /// The fitted P_min at θ.
    pub fn at(&self, theta: f64) -> f64 {
        self.params[0] + self.params[1] * (-self.params[2] * theta).exp()
    }
}

/// Least squares of P_min = P_1 + P_2·exp(−λθ) over (θ, P) pairs (see the module doc).
pub fn fit_p_min(points: &[(f64, f64)]) -> Option<ExponentialFit> {
    if points.len() < 4 || points.iter().any(|q| !(q.0.is_finite() && q.1.is_finite())) {
        return None;
    }
    // Centre θ so that exp(−λ(θ − θ̄)) stays O(1); P_2 is mapped back at the end.
    let c = points.iter().map(|q| q.0).sum::<f64>() / points.len() as f64;
    let linear = |lambda: f64| -> Option<(f64, f64, f64)> {
        let (mut n, mut se, mut see, mut sy, mut sey) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(th, p) in points {
            let e = (-lambda * (th - c)).exp();
            n += 1.0;
            se += e;
            see += e * e;
            sy += p;
            sey += e * p;
        }
        let det = n * see - se * se;
        if !(det > 1e-300 * n * see) {
            return None;
        }
        let b = (n * sey - se * sy) / det;
        let a = (sy - b * se) / n;
        let sse = points
            .iter()
            .map(|&(th, p)| (p - a - b * (-lambda * (th - c)).exp()).powi(2))
            .sum();
        Some((a, b, sse))
    };
    let sse = |ln_l: f64| linear(ln_l.exp()).map_or(f64::INFINITY, |v| v.2);
    // Coarse grid over λ ∈ [1e-2, 1e4], then golden section around the best node.
    let grid: Vec<f64> = (0..=120)
        .map(|k| (1e-2f64).ln() + k as f64 * 0.1151)
        .collect();
    let (kbest, _) = grid
        .iter()
        .enumerate()
        .map(|(k, &g)| (k, sse(g)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if kbest == 0 || kbest == grid.len() - 1 {
        return None; // minimum on the edge: curvature unresolved
    }
    let (mut lo, mut hi) = (grid[kbest - 1], grid[kbest + 1]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (sse(x1), sse(x2));
    for _ in 0..200 {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = sse(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = sse(x2);
        }
        if hi - lo < 1e-13 {
            break;
        }
    }
    let lambda = (0.5 * (lo + hi)).exp();
    let (a, b, cur) = linear(lambda)?;
    let p2 = b * (lambda * c).exp();
    let params = [a, p2, lambda];
    // s²·(JᵀJ)⁻¹ on the natural parameters.
    let mut jtj = [[0.0; 3]; 3];
    for &(th, _) in points {
        let e = (-lambda * th).exp();
        let j = [1.0, e, -p2 * th * e];
        for r in 0..3 {
            for s in 0..3 {
                jtj[r][s] += j[r] * j[s];
            }
        }
    }
    let s2 = cur / (points.len() - 3) as f64;
    let mut stderr = [f64::NAN; 3];
    for k in 0..3 {
        let mut e = [0.0; 3];
        e[k] = 1.0;
        if let Some(col) = solve3(jtj, e) {
            stderr[k] = (s2 * col[k]).max(0.0).sqrt();
        }
    }
    Some(ExponentialFit {
        params,
        stderr,
        rms: (cur / points.len() as f64).sqrt(),
    })
}

/// The t_θ levels of the model, θ = 0.880 + 0.005n, n = 0..23.
pub fn levels() -> Vec<f64> {
    (0..24).map(|k| f64::from(880 + 5 * k) / 1000.0).collect()
}

fn p_label(p: f64) -> String {
    format!("P_{{des}} = {p}")
}

/// The report's RSA sections of one run.
pub fn sections(run: &RunData) -> Vec<Section> {
    sections_of(&points_of(run))
}

/// At most `n` items of `v`, evenly spread, the first and the last kept.
fn spread<T: Copy>(v: &[T], n: usize) -> Vec<T> {
    if v.len() <= n {
        return v.to_vec();
    }
    if n < 2 {
        return v.iter().copied().take(n).collect();
    }
    (0..n).map(|k| v[k * (v.len() - 1) / (n - 1)]).collect()
}

/// The RSA sections of any set of points (one run's, or pooled from several runs with the same
/// lattices and time bins, as `examples/rsa_figures.rs` does).
pub fn sections_of(points: &[RsaPoint]) -> Vec<Section> {
    let mut out = Vec::new();
    let t_max = points
        .iter()
        .flat_map(|p| p.coverage.iter().map(|r| r.0))
        .fold(1.0, f64::max);
    let t_min = points
        .iter()
        .flat_map(|p| p.coverage.iter().map(|r| r.0))
        .fold(t_max, f64::min);
    let jam = jamming_coverage(Convention::Text);

    // θ(t), figs. 9.2.1 / 9.2.6 analogue.
    let mut s = Section::new("Coverage θ(t) (thesis figs. 9.2.1, 9.2.6)");
    let mut chart = Chart::new(
        "Coverage of reversible dimer RSA",
        "t (attempts per site)",
        "θ(t)",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_legend(LegendPos::BottomRight)
    .with_grid(true);
    let mut by_p: Vec<&RsaPoint> = points.iter().filter(|p| p.constant.is_some()).collect();
    by_p.sort_by(|a, b| {
        a.constant
            .unwrap_or(0.0)
            .total_cmp(&b.constant.unwrap_or(0.0))
    });
    let n_other = points.iter().filter(|p| p.constant.is_none()).count();
    let mut drawn: Vec<&RsaPoint> = if n_other > 0 && n_other + by_p.len() > PALETTE.len() {
        // Time-dependent protocols get their own chart below.
        spread(&by_p, PALETTE.len() - 1)
    } else {
        spread(&by_p, PALETTE.len())
    };
    if n_other + drawn.len() <= PALETTE.len() {
        drawn.extend(points.iter().filter(|p| p.constant.is_none()));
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
        if let Some(pd) = p.constant.filter(|&x| x > 0.0) {
            let eq = equilibrium_coverage(pd);
            chart.push(
                Series::line("", vec![(t_min, eq), (t_max, eq)])
                    .with_color(colour)
                    .with_dash(Dash::Dashed),
            );
        }
    }
    for p in &by_p {
        if let Some(pd) = p.constant.filter(|&x| x > 0.0) {
            let eq = equilibrium_coverage(pd);
            let last = p.coverage.last().copied();
            let table = thesis::RSA_EQUILIBRIUM_TABLE
                .iter()
                .find(|r| (r.0 - pd).abs() < 1e-12)
                .map_or(String::new(), |r| {
                    format!("; thesis table 9.2.1 (other convention): {}", r.1)
                });
            s.compare(
                format!(
                    "θ at t = {:.3e}, P_des = {pd}",
                    last.map_or(f64::NAN, |l| l.0)
                ),
                last.map_or("–".into(), |l| pm(l.1, l.2)),
                format!("exact θ_eq = {eq:.4}{table}"),
            );
        }
    }
    chart.push(
        Series::line("θ_{jam} = 1 − e^{−2}", vec![(t_min, jam), (t_max, jam)])
            .with_color(Color::BLACK)
            .with_dash(Dash::Dotted),
    );
    s.compare(
        "jamming coverage, P_des = 0",
        format!("exact 1 − e^(−2) = {jam:.6}"),
        format!("thesis: {}", thesis::RSA_JAMMING),
    );
    s.chart(
        "rsa_theta_t",
        "Mean coverage θ(t) per protocol (at most seven, evenly spread in P_des); dashed: the \
         exact equilibrium coverage θ_eq = 1 − (1 + 2/P_des)^(−1/2) of each constant P_des; \
         dotted: Flory's jamming coverage 1 − e^(−2).",
        chart,
    );
    if n_other > 0 && !drawn.iter().any(|p| p.constant.is_none()) {
        let mut chart = Chart::new(
            "Coverage under time-dependent protocols",
            "t (attempts per site)",
            "θ(t)",
        )
        .with_scales(Scale::Log10, Scale::Linear)
        .with_legend(LegendPos::BottomRight)
        .with_grid(true);
        let others: Vec<&RsaPoint> = points.iter().filter(|p| p.constant.is_none()).collect();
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
            "rsa_theta_t_protocols",
            "Mean coverage θ(t) under the time-dependent protocols (at most seven shown).",
            chart,
        );
    }
    let mut consts: Vec<(f64, &RsaPoint)> = points
        .iter()
        .filter_map(|p| p.constant.filter(|&c| c > 0.0).map(|c| (c, p)))
        .collect();
    consts.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (i, (pa, a)) in consts.iter().enumerate() {
        for (pb, b) in consts.iter().skip(i + 1) {
            for c in crossings(&a.coverage, &b.coverage) {
                s.notes.push(format!(
                    "θ(t) at P_des = {pa} and {pb} cross at t = {:.3e} (θ = {:.4}); then {} is ahead.",
                    c.t,
                    c.theta,
                    if c.a_ahead_after { pa } else { pb }
                ));
            }
        }
    }
    out.push(s);

    // t_θ(P_des) and γ, fig. 9.2.3 analogue.
    if consts.len() >= 2 {
        let mut s = Section::new("Time to reach θ at constant P_des (thesis fig. 9.2.3)");
        let p_max = consts.last().map_or(0.0, |c| c.0);
        let fit_levels: Vec<f64> = levels()
            .into_iter()
            .filter(|&th| th <= equilibrium_coverage(p_max) - 0.01)
            .filter(|&th| consts.iter().all(|(_, pt)| pt.t_at(th).is_some()))
            .collect();
        let mut chart = Chart::new("t_{θ} against P_{des}", "P_{des}", "t_{θ}")
            .with_scales(Scale::Log10, Scale::Log10)
            .with_legend(LegendPos::TopRight);
        let shown: Vec<f64> = if fit_levels.len() <= 4 {
            fit_levels.clone()
        } else {
            (0..4)
                .map(|k| fit_levels[k * (fit_levels.len() - 1) / 3])
                .collect()
        };
        for &th in &fit_levels {
            let pts: Vec<(f64, f64, f64)> = consts
                .iter()
                .filter_map(|(p, pt)| pt.t_at(th).map(|(m, e)| (*p, m, e)))
                .collect();
            let Some(fit) = power_law(&pts) else { continue };
            s.compare(
                format!("γ of t_θ ∝ P_des^(−γ), θ = {th:.3}"),
                format!(
                    "{} (χ²/dof {:.2}, {} P_des)",
                    pm(fit.exponent, fit.exponent_se),
                    fit.chi2_per_dof,
                    pts.len()
                ),
                format!(
                    "thesis: {} ± {} (its convention, small P_des)",
                    thesis::RSA_T_THETA_EXPONENT.0,
                    thesis::RSA_T_THETA_EXPONENT.1
                ),
            );
            if let Some(k) = shown.iter().position(|&x| x == th) {
                let colour = PALETTE[k % PALETTE.len()];
                chart.push(
                    Series::points(
                        format!("θ = {th:.3}"),
                        pts.iter().map(|q| (q.0, q.1)).collect(),
                    )
                    .with_y_err(pts.iter().map(|q| q.2).collect())
                    .with_color(colour),
                );
                chart.push(
                    Series::line(
                        format!("fit, γ = {:.3}", fit.exponent),
                        [consts[0].0, p_max]
                            .iter()
                            .map(|&p| (p, fit.amplitude * p.powf(-fit.exponent)))
                            .collect(),
                    )
                    .with_color(colour)
                    .with_dash(Dash::Dashed),
                );
            }
        }
        if fit_levels.is_empty() {
            s.notes.push(
                "No level θ below θ_eq(largest P_des) − 0.01 was reached by every lattice at \
                 every constant P_des: no power-law fit."
                    .into(),
            );
        }
        s.chart(
            "rsa_t_theta_vs_p",
            "Mean first-passage time t_θ against constant P_des at a few levels θ, with \
             weighted power-law fits t_θ ∝ P_des^(−γ) (levels below θ_eq of the largest P_des \
             minus 0.01, reached by every lattice).",
            chart,
        );
        out.push(s);
    }

    // P_min(θ), fig. 9.2.4 analogue.
    let pmin = p_min_levels(&consts, &levels());
    let refined: Vec<(f64, f64)> = pmin
        .iter()
        .filter_map(|l| l.p_refined.map(|p| (l.theta, p)))
        .collect();
    if consts.len() >= 3 && !pmin.is_empty() {
        let mut s = Section::new("Fastest constant P_des, P_min(θ) (thesis fig. 9.2.4)");
        let grid: Vec<f64> = (0..=100)
            .map(|i| 0.87 + 0.11 * f64::from(i) / 100.0)
            .collect();
        let mut chart = Chart::new("Fastest constant P_{des} for reaching θ", "θ", "P_{min}(θ)")
            .with_scales(Scale::Linear, Scale::Log10)
            .with_legend(LegendPos::TopRight)
            .with_grid(true)
            .with_series(Series::points(
                "grid minimum",
                pmin.iter().map(|l| (l.theta, l.p_grid)).collect(),
            ))
            .with_series(Series::points("refined (parabola)", refined.clone()));
        let (t1, t2, t3) = thesis::RSA_P_MIN_FIT;
        match fit_p_min(&refined) {
            Some(f) => {
                chart.push(Series::line(
                    format!("fit P_{{1}} + P_{{2}} e^{{−λθ}}, λ = {:.2}", f.params[2]),
                    grid.iter().map(|&t| (t, f.at(t))).collect(),
                ));
                for (k, (name, r)) in [("P_1", t1), ("P_2", t2), ("λ", t3)].iter().enumerate() {
                    s.compare(
                        format!("{name} of P_min = P_1 + P_2·exp(−λθ)"),
                        pm(f.params[k], f.stderr[k]),
                        format!("thesis (other convention): {r}"),
                    );
                }
            }
            None => s.notes.push(format!(
                "{} refined levels: too few, or too little curvature, for the exponential fit \
                 (it needs ≥ 4).",
                refined.len()
            )),
        }
        chart.push(
            Series::line(
                "P_{eq}(θ): θ_{eq}(P) = θ",
                grid.iter()
                    .filter(|&&t| t > 0.0 && t < 1.0)
                    .map(|&t| (t, p_eq(t)))
                    .collect(),
            )
            .with_dash(Dash::Dashed),
        );
        s.chart(
            "rsa_p_min",
            "P_min(θ): the constant P_des of the run with the smallest mean t_θ (candidates with \
             θ_eq(P_des) > θ), refined by a parabola in (ln P, ln t_θ) where the minimum is \
             interior; the exponential fit; dashed: the P_des whose equilibrium coverage is θ.",
            chart,
        );
        out.push(s);
    }

    // Time-dependent protocols against the best constant, figs. 9.2.7–9.2.10 analogue.
    let others: Vec<&RsaPoint> = points.iter().filter(|p| p.constant.is_none()).collect();
    if !others.is_empty() && !pmin.is_empty() {
        let mut s = Section::new(
            "Time-dependent protocols against the best constant P_des (thesis 9.2.2–9.2.3)",
        );
        let mut chart = Chart::new(
            "Protocols against the best constant P_{des}",
            "θ",
            "t_{θ}(protocol) / t_{θ}(best constant)",
        )
        .with_scales(Scale::Linear, Scale::Log10)
        .with_legend(LegendPos::TopLeft)
        .with_grid(true);
        let drawn_others = spread(&others, PALETTE.len());
        for pt in &others {
            let mut ratios = Vec::new();
            for l in &pmin {
                if let Some((t, e)) = pt.t_at(l.theta) {
                    let (tb, sb) = l.t_grid;
                    let r = t / tb;
                    ratios.push((l.theta, r, r * ((e / t).powi(2) + (sb / tb).powi(2)).sqrt()));
                }
            }
            let best_saving = ratios
                .iter()
                .filter(|q| q.0 > 0.965 && q.0 < 0.985)
                .map(|q| (1.0 - q.1, q.2))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            s.compare(
                format!("largest time saved, θ ∈ (0.965, 0.985), {}", pt.protocol),
                best_saving.map_or("levels not reached".into(), |(v, e)| pm(v, e)),
                format!(
                    "thesis, density-controlled: {:.0}–{:.0} %",
                    100.0 * thesis::RSA_DENSITY_PROTOCOL_SAVING.0,
                    100.0 * thesis::RSA_DENSITY_PROTOCOL_SAVING.1
                ),
            );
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
            "rsa_time_ratio",
            "Mean t_θ of each time-dependent protocol over that of the fastest constant P_des \
             at the same level (below 1: the protocol is faster; at most seven protocols shown).",
            chart,
        );
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_keeps_the_ends_and_at_most_n() {
        let v: Vec<u32> = (0..19).collect();
        assert_eq!(spread(&v, 4), vec![0, 6, 12, 18]);
        assert_eq!(spread(&v[..3], 7), vec![0, 1, 2]);
        assert_eq!(spread(&v, 1), vec![0]);
    }

    #[test]
    fn p_eq_inverts_the_equilibrium_oracle() {
        for p in [1e-4, 1e-3, 0.01, 0.05, 0.5] {
            let th = equilibrium_coverage(p);
            assert!((p_eq(th) / p - 1.0).abs() < 1e-9, "P_des = {p}");
        }
        // Thesis-table check of the convention: P_des = 0.05 gives 0.8438 here.
        assert!((equilibrium_coverage(0.05) - 0.8438).abs() < 5e-5);
    }

    #[test]
    fn power_law_recovers_the_exponent_of_exact_data() {
        let pts: Vec<(f64, f64, f64)> = [5e-4, 1e-3, 2e-3, 5e-3]
            .iter()
            .map(|&p: &f64| (p, 3.0 * p.powf(-0.892), 0.01 * 3.0 * p.powf(-0.892)))
            .collect();
        let f = power_law(&pts).unwrap();
        assert!((f.exponent - 0.892).abs() < 1e-12, "{}", f.exponent);
        assert!((f.amplitude / 3.0 - 1.0).abs() < 1e-10);
        assert!(f.chi2_per_dof < 1e-20 && f.exponent_se > 0.0);
        // Two points determine it with no dof; one does not.
        assert!(power_law(&pts[..2]).unwrap().chi2_per_dof.is_nan());
        assert!(power_law(&pts[..1]).is_none());
    }

    #[test]
    fn exponential_fit_recovers_the_thesis_constants_from_exact_data() {
        let (p1, p2, l) = (-5.915e-2, 32.30, 6.393);
        let pts: Vec<(f64, f64)> = (0..12)
            .map(|k| {
                let th = 0.88 + 0.01 * k as f64;
                (th, p1 + p2 * (-l * th).exp())
            })
            .collect();
        let f = fit_p_min(&pts).unwrap();
        assert!((f.params[2] / l - 1.0).abs() < 1e-6, "λ = {}", f.params[2]);
        assert!(
            (f.params[1] / p2 - 1.0).abs() < 1e-5,
            "P2 = {}",
            f.params[1]
        );
        assert!((f.params[0] - p1).abs() < 1e-7, "P1 = {}", f.params[0]);
        assert!(f.rms < 1e-10);
        // A straight line has no curvature to fix λ: refused, not guessed.
        let line: Vec<(f64, f64)> = (0..8)
            .map(|k| (0.9 + 0.01 * k as f64, 0.1 - 0.05 * k as f64))
            .collect();
        assert!(fit_p_min(&line).is_none());
        assert!(fit_p_min(&pts[..3]).is_none());
    }

    #[test]
    fn parabola_vertex_is_exact_for_a_quadratic_in_log_p() {
        // ln t = 2 + 0.5 (ln P − ln 0.003)²: minimum at P = 0.003.
        let pts: Vec<(f64, f64, f64)> = [0.001, 0.002, 0.004, 0.006, 0.01]
            .iter()
            .map(|&p: &f64| {
                let t = (2.0 + 0.5 * (p.ln() - 0.003f64.ln()).powi(2)).exp();
                (p, t, 0.01 * t)
            })
            .collect();
        let v = parabola_vertex(&pts).unwrap();
        assert!((v / 0.003 - 1.0).abs() < 1e-9, "{v}");
        // Opening downwards: no minimum.
        let flipped: Vec<(f64, f64, f64)> =
            pts.iter().map(|q| (q.0, 1.0 / q.1, 0.01 / q.1)).collect();
        assert!(parabola_vertex(&flipped).is_none());
    }

    #[test]
    fn crossings_are_found_where_the_difference_changes_sign() {
        // θ_a − θ_b = 0.01·ln(t/100): crosses at t = 100, a ahead afterwards.
        let ts: Vec<f64> = (0..41).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
        let a: Vec<(f64, f64, f64)> = ts
            .iter()
            .map(|&t| (t, 0.9 + 0.01 * (t / 100.0).ln(), 1e-4))
            .collect();
        let b: Vec<(f64, f64, f64)> = ts.iter().map(|&t| (t, 0.9, 1e-4)).collect();
        let c = crossings(&a, &b);
        assert_eq!(c.len(), 1);
        assert!((c[0].t / 100.0 - 1.0).abs() < 1e-9, "{}", c[0].t);
        assert!(c[0].a_ahead_after);
        // Large errors hide it.
        let noisy: Vec<(f64, f64, f64)> = a.iter().map(|q| (q.0, q.1, 1.0)).collect();
        assert!(crossings(&noisy, &b).is_empty());
    }

    #[test]
    fn p_min_takes_the_fastest_candidate_above_its_equilibrium() {
        let mk = |p: f64, t: f64| RsaPoint {
            label: String::new(),
            protocol: format!("const:{p}"),
            constant: Some(p),
            lattices: 4,
            coverage: vec![],
            t_theta: vec![(0.9, t, 0.01 * t, 4)],
        };
        // θ_eq(0.02) = 0.9005 > 0.9, θ_eq(0.03) < 0.9: 0.03 is not a candidate although fastest.
        let pts = [
            mk(0.005, 50.0),
            mk(0.01, 20.0),
            mk(0.02, 30.0),
            mk(0.03, 1.0),
        ];
        let consts: Vec<(f64, &RsaPoint)> = pts.iter().map(|p| (p.constant.unwrap(), p)).collect();
        let l = p_min_levels(&consts, &[0.9]);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].p_grid, 0.01);
        assert!(l[0].p_refined.is_some_and(|p| p > 0.005 && p < 0.02));
    }
}
