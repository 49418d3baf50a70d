//! Reversible dimer RSA (thesis ch. 9; docs/rsa.md#analyses): the chapter's analyses of the
//! ensemble curves θ(t) and t_θ, as functions of typed points (the report draws them; any
//! program can call them).
//!
//! The analyses work on [`RsaPoint`]s (one protocol's θ(t) and t_θ curves, read from a run file by
//! the coordinator), from one run or pooled from several (`granular report A.mcap B.mcap …`).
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

use crate::models::rsa::{Convention, LEVELS, equilibrium_coverage, level};
use crate::numerics::linalg::{spd_inverse, spd_solve};

/// The smallest pivot of a normal-equations matrix scaled to unit diagonal below which it
/// counts as singular.
const SINGULAR_PIVOT: f64 = 1e-14;

/// One protocol's curves.
#[derive(Debug, Clone, PartialEq)]
pub struct RsaPoint {
    /// Point label.
    pub label: String,
    /// Protocol text (`const:0.01`, …).
    pub protocol: String,
    /// P_des when the protocol is constant.
    pub constant: Option<f64>,
    /// The convention of the elementary step.
    pub convention: Convention,
    /// Lattice sites L.
    pub sites: u64,
    /// Lattices in the ensemble (the largest count of any bin: a partial merge of shards
    /// holds fewer than the plan's realizations).
    pub lattices: u64,
    /// θ(t): (t, mean, sem).
    pub coverage: Vec<(f64, f64, f64)>,
    /// t_θ: (θ, mean, sem, lattices that reached θ).
    pub t_theta: Vec<(f64, f64, f64, u64)>,
}

/// θ_eq of a constant P_des as the report uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// The coverage.
    pub theta: f64,
    /// Its standard error (0 when exact).
    pub sem: f64,
    /// Exact (the `text` oracle) rather than measured.
    pub exact: bool,
}

/// The late coverage of a point: its last bin, and the change since the bin a decade earlier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Late {
    /// Time of the last bin.
    pub t: f64,
    /// Mean coverage there and its sem.
    pub theta: f64,
    /// Standard error of `theta`.
    pub sem: f64,
    /// θ(last) − θ(the bin nearest t/10), and the standard error of that difference (the two
    /// bins taken as independent: an overestimate, the lattices being the same).
    pub drift: (f64, f64),
}

impl Late {
    /// Whether the coverage has stopped moving: |drift| within 3σ.
    pub fn settled(&self) -> bool {
        self.drift.0.abs() <= 3.0 * self.drift.1
    }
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

    /// The mean coverage at `t` (linear in ln t between bins; None outside the bins).
    pub fn theta_at(&self, t: f64) -> Option<(f64, f64)> {
        interpolate(&self.coverage, t)
    }

    /// The last bin and its drift over the last decade (None without bins).
    pub fn late(&self) -> Option<Late> {
        let &(t, theta, sem) = self.coverage.last()?;
        let earlier = self.coverage.iter().min_by(|a, b| {
            (a.0 / (t / 10.0))
                .ln()
                .abs()
                .total_cmp(&(b.0 / (t / 10.0)).ln().abs())
        })?;
        Some(Late {
            t,
            theta,
            sem,
            drift: (
                theta - earlier.1,
                (sem * sem + earlier.2 * earlier.2).sqrt(),
            ),
        })
    }

    /// θ_eq of a constant P_des > 0: exact for `text`; for `thesis` the late coverage when it
    /// has settled ([`Late::settled`]), else None.
    pub fn equilibrium(&self) -> Option<Equilibrium> {
        let p = self.constant.filter(|&p| p > 0.0)?;
        if let Some(theta) = equilibrium_coverage(self.convention, p) {
            return Some(Equilibrium {
                theta,
                sem: 0.0,
                exact: true,
            });
        }
        self.late().filter(Late::settled).map(|l| Equilibrium {
            theta: l.theta,
            sem: l.sem,
            exact: false,
        })
    }
}

impl RsaPoint {
    /// Whether θ_eq of this constant P_des is known to exceed `theta`: from the exact θ_eq
    /// (`text`), else from the late coverage, a lower bound of θ_eq while the coverage still
    /// rises towards it (`thesis`).
    pub fn equilibrates_above(&self, theta: f64) -> bool {
        match self.equilibrium() {
            Some(e) if e.exact => e.theta > theta,
            _ => self.constant.is_some() && self.late().is_some_and(|l| l.theta > theta),
        }
    }
}

/// The mean of `c` at `t`, linear in ln t between the two bins around it.
fn interpolate(c: &[(f64, f64, f64)], t: f64) -> Option<(f64, f64)> {
    let k = c.iter().position(|r| r.0 >= t)?;
    if (c[k].0 / t - 1.0).abs() < 1e-12 {
        return Some((c[k].1, c[k].2));
    }
    if k == 0 {
        return None;
    }
    let (a, b) = (c[k - 1], c[k]);
    let f = (t.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
    Some((a.1 + f * (b.1 - a.1), a.2.max(b.2)))
}

/// The P_des > 0 whose equilibrium coverage is θ ∈ (0, 1), from the constant points of one
/// convention: the exact inverse of [`equilibrium_coverage`] for `text`; for `thesis`, linear
/// interpolation between the two settled constant points whose θ_eq bracket θ, with the error
/// of that interpolation from theirs (None when no two bracket it).
pub fn p_at_equilibrium(
    convention: Convention,
    constants: &[(f64, &RsaPoint)],
    theta: f64,
) -> Option<(f64, f64)> {
    if convention == Convention::Text {
        return Some((2.0 / ((1.0 - theta).powi(-2) - 1.0), 0.0));
    }
    let mut eq: Vec<(f64, Equilibrium)> = constants
        .iter()
        .filter_map(|(p, pt)| pt.equilibrium().map(|e| (*p, e)))
        .collect();
    eq.sort_by(|a, b| a.0.total_cmp(&b.0));
    eq.windows(2).find_map(|w| {
        let ((p0, e0), (p1, e1)) = (w[0], w[1]);
        if !((e0.theta - theta) * (e1.theta - theta) <= 0.0 && e0.theta != e1.theta) {
            return None;
        }
        let f = (theta - e0.theta) / (e1.theta - e0.theta);
        let slope = (p1 - p0) / (e1.theta - e0.theta);
        let se = slope.abs() * ((1.0 - f).powi(2) * e0.sem.powi(2) + f * f * e1.sem.powi(2)).sqrt();
        Some((p0 + f * (p1 - p0), se))
    })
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

/// Crossings of curves `a` and `b`: sign changes of θ_a − θ_b over the bins of `a` (`b`
/// interpolated there, linearly in ln t) where |θ_a − θ_b| ≥ 2σ(θ_a − θ_b).
pub fn crossings(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)]) -> Vec<Crossing> {
    let mut out = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    for &(t, ma, sa) in a {
        let Some((mb, sb)) = interpolate(b, t) else {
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

impl PowerLaw {
    /// The standard error of γ to quote: the weights' one scaled by √(χ²/dof) when the points
    /// scatter about the line more than their errors allow (χ²/dof > 1: the power law does not
    /// hold over the window, or the errors are too small), never below it.
    pub fn exponent_se_scaled(&self) -> f64 {
        let birge = if self.chi2_per_dof.is_finite() {
            self.chi2_per_dof.max(1.0).sqrt()
        } else {
            1.0
        };
        self.exponent_se * birge
    }
}

/// The weighted mean of values with standard errors, and its standard error scaled by
/// √(χ²/dof) of the values about it when they disagree (χ²/dof > 1), with that χ²/dof.
pub fn weighted_mean(values: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    if values.is_empty() || values.iter().any(|v| !(v.1 > 0.0)) {
        return None;
    }
    let w: f64 = values.iter().map(|v| v.1.powi(-2)).sum();
    let mean = values.iter().map(|v| v.0 * v.1.powi(-2)).sum::<f64>() / w;
    let dof = values.len().saturating_sub(1);
    let chi2: f64 = values.iter().map(|v| ((v.0 - mean) / v.1).powi(2)).sum();
    let chi2_per_dof = if dof == 0 {
        f64::NAN
    } else {
        chi2 / dof as f64
    };
    let scale = if chi2_per_dof.is_finite() {
        chi2_per_dof.max(1.0).sqrt()
    } else {
        1.0
    };
    Some((mean, w.powf(-0.5) * scale, chi2_per_dof))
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
            .filter(|(_, (p, pt))| *p > 0.0 && pt.equilibrates_above(th))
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
    let c = spd_solve(&m, &r, SINGULAR_PIVOT)?;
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

/// For a fixed λ, the linear least squares of P = a + b·exp(−λ(θ − c)) over `points`:
/// (a, b, sum of squares); None when the two columns are degenerate.
fn linear_at(points: &[(f64, f64)], c: f64, lambda: f64) -> Option<(f64, f64, f64)> {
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
}

/// The mean θ of `points`, about which λ's exponential is taken (it stays O(1)).
fn centre(points: &[(f64, f64)]) -> f64 {
    points.iter().map(|q| q.0).sum::<f64>() / points.len() as f64
}

/// Least squares of P_min = P_1 + P_2·exp(−λθ) over (θ, P) pairs (see the module doc).
pub fn fit_p_min(points: &[(f64, f64)]) -> Option<ExponentialFit> {
    if points.len() < 4 || points.iter().any(|q| !(q.0.is_finite() && q.1.is_finite())) {
        return None;
    }
    // Centre θ so that exp(−λ(θ − θ̄)) stays O(1); P_2 is mapped back at the end.
    let c = centre(points);
    let linear = |lambda: f64| linear_at(points, c, lambda);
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
    if params.iter().any(|v| !v.is_finite()) {
        // a λ so large that P_2 = b·e^(λθ̄) overflows: a step, not an exponential
        return None;
    }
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
    let stderr = match spd_inverse(&jtj, SINGULAR_PIVOT) {
        Some(inv) => std::array::from_fn(|k| (s2 * inv[k][k]).max(0.0).sqrt()),
        None => [f64::NAN; 3],
    };
    Some(ExponentialFit {
        params,
        stderr,
        rms: (cur / points.len() as f64).sqrt(),
    })
}

/// The profile of the P_min fit along λ: for each λ the best (P_1, P_2) (linear least
/// squares) and its sum of squares; Δχ² = (SSE(λ) − SSE_min)/s² with s² = SSE_min/(n − 3) the
/// residual variance of the best fit (the points carry no errors of their own). The 68 % and
/// 95 % intervals of λ are where Δχ² ≤ 1 and ≤ 4, scanned over λ ∈ [10⁻², 10⁴] on a log grid
/// of 3000 steps (0.46 % each) plus the best fit, and P_1's and P_2's are their ranges there. An interval that reaches an end of the scan leaves λ
/// (and P_2) **undetermined**: the data do not bound it — then the naive ± of
/// [`ExponentialFit::stderr`] says nothing (docs/analyses.md#fit-uncertainties-and-statuses).
#[derive(Debug, Clone, PartialEq)]
pub struct PMinProfile {
    /// λ's 68 % and 95 % intervals.
    pub lambda: [[f64; 2]; 2],
    /// P_2's range over them.
    pub p2: [[f64; 2]; 2],
    /// P_1's range over them.
    pub p1: [[f64; 2]; 2],
    /// Whether the 95 % interval of λ lies inside the scan (λ determined).
    pub determined: bool,
}

/// The scan of [`PMinProfile`]: per node (λ, P_1, P_2, SSE).
fn p_min_scan(points: &[(f64, f64)]) -> Vec<(f64, f64, f64, f64)> {
    let c = centre(points);
    (0..=3000)
        .filter_map(|k| {
            let lambda = 1e-2 * (1e6f64).powf(f64::from(k) / 3000.0);
            let (a, b, sse) = linear_at(points, c, lambda)?;
            let p2 = b * (lambda * c).exp();
            (p2.is_finite() && sse.is_finite()).then_some((lambda, a, p2, sse))
        })
        .collect()
}

/// The profile intervals of the P_min fit `fit` of `points` (see [`PMinProfile`]).
pub fn p_min_profile(points: &[(f64, f64)], fit: &ExponentialFit) -> Option<PMinProfile> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let sse_min = fit.rms * fit.rms * n as f64;
    let s2 = sse_min / (n - 3) as f64;
    if !(s2 > 0.0) {
        return None;
    }
    let mut scan = p_min_scan(points);
    let (first, last) = (scan.first()?.0, scan.last()?.0);
    // the best fit itself, so that an interval narrower than the grid's step is not empty
    scan.push((fit.params[2], fit.params[0], fit.params[1], sse_min));
    let range = |level: f64| -> Option<([f64; 2], [f64; 2], [f64; 2])> {
        let inside: Vec<&(f64, f64, f64, f64)> = scan
            .iter()
            .filter(|q| (q.3 - sse_min) / s2 <= level)
            .collect();
        let fold = |f: &dyn Fn(&(f64, f64, f64, f64)) -> f64| {
            inside
                .iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |r, q| {
                    [r[0].min(f(q)), r[1].max(f(q))]
                })
        };
        (!inside.is_empty()).then(|| (fold(&|q| q.0), fold(&|q| q.1), fold(&|q| q.2)))
    };
    let (l68, a68, b68) = range(1.0)?;
    let (l95, a95, b95) = range(4.0)?;
    Some(PMinProfile {
        lambda: [l68, l95],
        p2: [b68, b95],
        p1: [a68, a95],
        determined: l95[0] > first && l95[1] < last,
    })
}

/// Δχ² of the triple `params` (P_1, P_2, λ) against the best fit `fit` of `points`, in units
/// of the best fit's residual variance (as [`PMinProfile`]); to compare with the χ² law of 3
/// degrees of freedom (3.53 at 68 %, 8.02 at 95 %).
pub fn p_min_delta_chi2(points: &[(f64, f64)], fit: &ExponentialFit, params: [f64; 3]) -> f64 {
    let n = points.len() as f64;
    let sse_min = fit.rms * fit.rms * n;
    let s2 = sse_min / (n - 3.0);
    let sse: f64 = points
        .iter()
        .map(|&(th, p)| (p - params[0] - params[1] * (-params[2] * th).exp()).powi(2))
        .sum();
    (sse - sse_min) / s2
}

/// The falling branch of P_min(θ) (levels by increasing θ): from its largest value up, the part
/// an exponential P_1 + P_2·exp(−λθ) with P_2, λ > 0 can describe. Just above jamming all
/// θ(t) curves pass near one point (thesis: t ≈ 12, θ ≈ 0.878), t_θ hardly depends on P_des
/// there, and P_min(θ) is poorly determined and rises with θ.
pub fn falling_branch(levels: &[(f64, f64)]) -> &[(f64, f64)] {
    let top = levels
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map_or(0, |(k, _)| k);
    &levels[top..]
}

/// The t_θ levels of the model, θ_k = 0.880 + 0.005k, k = 0..[`LEVELS`].
pub fn levels() -> Vec<f64> {
    (0..LEVELS).map(level).collect()
}

/// The constant points with P_des > 0, by P_des, one per P_des: where runs repeat a P_des,
/// the largest ensemble (sites × lattices; then the longer run) stands for it.
pub fn constants<'a>(points: &[&'a RsaPoint]) -> Vec<(f64, &'a RsaPoint)> {
    let mut c: Vec<(f64, &RsaPoint)> = Vec::new();
    for p in points {
        let Some(v) = p.constant.filter(|&v| v > 0.0) else {
            continue;
        };
        let size = |q: &RsaPoint| (q.sites * q.lattices, q.late().map_or(0.0, |l| l.t));
        match c.iter_mut().find(|(q, _)| (q - v).abs() < 1e-12) {
            Some(slot) => {
                let (a, b) = (size(p), size(slot.1));
                if a.0 > b.0 || (a.0 == b.0 && a.1 > b.1) {
                    slot.1 = p;
                }
            }
            None => c.push((v, p)),
        }
    }
    c.sort_by(|a, b| a.0.total_cmp(&b.0));
    c
}

/// Among `points`, the constant point at `p` that runs longest, if it runs longer than
/// `chosen` (a run made to see where the coverage settles).
pub fn longest_at<'a>(points: &[&'a RsaPoint], p: f64, chosen: &RsaPoint) -> Option<&'a RsaPoint> {
    let end = |q: &RsaPoint| q.late().map_or(0.0, |l| l.t);
    points
        .iter()
        .copied()
        .filter(|q| q.constant.is_some_and(|v| (v - p).abs() < 1e-12))
        .filter(|q| end(q) > end(chosen))
        .max_by(|a, b| end(a).total_cmp(&end(b)))
}

#[cfg(test)]
mod tests;
