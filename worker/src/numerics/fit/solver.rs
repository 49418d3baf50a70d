//! The least-squares machinery of [`super::fit`]: the window's points, the solver's box, the
//! start values (a variable-projection grid) and the Levenberg–Marquardt iteration. Nothing
//! here knows the public types of the fit; the caller hands it the points and the options it
//! needs ([`Iteration`]).

use super::law::{ALPHA_MIN, K, Law, Model};
use crate::numerics::linalg::spd_solve;

type Mat = crate::numerics::linalg::Mat<K>;

/// What the iteration takes from the fit's options.
pub(super) struct Iteration {
    /// Parameters held at a value.
    pub(super) fixed: [Option<f64>; K],
    /// Largest number of iterations.
    pub(super) max_iterations: usize,
    /// Convergence tolerance on the expected decrease of χ².
    pub(super) tolerance: f64,
}

/// The points of the fit window.
pub(super) struct Points {
    pub(super) t: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) w: Vec<f64>, // 1/σ
}

impl Points {
    pub(super) fn len(&self) -> usize {
        self.t.len()
    }

    /// Smallest positive and largest time.
    pub(super) fn positive_range(&self) -> (f64, f64) {
        let lo = self
            .t
            .iter()
            .copied()
            .filter(|&t| t > 0.0)
            .fold(f64::INFINITY, f64::min);
        let hi = self.t.iter().copied().fold(0.0, f64::max);
        (lo, hi)
    }
}

/// Box on the solver scale: keeps ln τ within 25 e-folds of the data's times and ln B within
/// ±30, so that a run-away along a flat valley stays finite (it is then undetermined).
pub(super) fn solver_bounds(model: &Model, t_lo: f64, t_hi: f64) -> [(f64, f64); K] {
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let ln_tau = (t_lo.ln() - 25.0, t_hi.ln() + 25.0);
    match model.law {
        Law::MittagLeffler | Law::Kww => [free, free, ln_tau, (ALPHA_MIN, model.alpha_max)],
        Law::InverseLog => [free, free, (-30.0, 30.0), ln_tau],
    }
}

/// Variable-projection grid: for each (θ₀, θ₁) the weighted linear least squares for the
/// first two parameters, on at most 64 points spread evenly over the window. A fixed θ takes
/// only its value; fixed linear parameters are set by the caller after the search.
pub(super) fn start_values(
    model: &Model,
    points: &Points,
    fixed: &[Option<f64>; K],
) -> Option<[f64; K]> {
    let n = points.len();
    let stride = n.div_ceil(64);
    let idx: Vec<usize> = (0..n).step_by(stride).collect();
    let (t_lo, t_hi) = points.positive_range();
    let ln10 = std::f64::consts::LN_10;
    let third = ln10 / 3.0;
    let it = model.tau_index();
    let tau_grid: Vec<f64> = match fixed[it] {
        Some(tau) => vec![tau],
        None => {
            let (a, b) = (t_lo.ln() - 2.0 * ln10, t_hi.ln() + ln10);
            let m = ((b - a) / third).ceil() as usize;
            (0..=m).map(|i| (a + i as f64 * third).exp()).collect()
        }
    };
    // the other nonlinear parameter: α (Mittag-Leffler, KWW) or B (inverse log)
    let other = if it == 2 { 3 } else { 2 };
    let grid2: Vec<f64> = match (fixed[other], model.law) {
        (Some(v), _) => vec![v],
        (None, Law::MittagLeffler | Law::Kww) => {
            let m = ((model.alpha_max - 0.1) / 0.1 + 1e-9).floor() as usize;
            (0..=m).map(|i| 0.1 + 0.1 * i as f64).collect()
        }
        (None, Law::InverseLog) => (-6..=6).map(|i| (i as f64 * third).exp()).collect(),
    };
    let mut best: Option<(f64, [f64; K])> = None;
    for &tau in &tau_grid {
        for &g in &grid2 {
            let theta = match model.law {
                Law::MittagLeffler | Law::Kww => [tau, g.min(model.alpha_max)],
                Law::InverseLog => [g, tau],
            };
            // normal equations of the 2-parameter linear problem
            let (mut a00, mut a01, mut a11, mut r0, mut r1) = (0.0, 0.0, 0.0, 0.0, 0.0);
            let mut basis = Vec::with_capacity(idx.len());
            for &i in &idx {
                let b = model.basis(theta, points.t[i]);
                let w2 = points.w[i] * points.w[i];
                a00 += w2 * b[0] * b[0];
                a01 += w2 * b[0] * b[1];
                a11 += w2 * b[1] * b[1];
                r0 += w2 * b[0] * points.y[i];
                r1 += w2 * b[1] * points.y[i];
                basis.push(b);
            }
            let det = a00 * a11 - a01 * a01;
            if !(det > 1e-12 * a00 * a11) {
                continue;
            }
            let c0 = (a11 * r0 - a01 * r1) / det;
            let c1 = (a00 * r1 - a01 * r0) / det;
            let mut chi2 = 0.0;
            for (k, &i) in idx.iter().enumerate() {
                let r = (points.y[i] - c0 * basis[k][0] - c1 * basis[k][1]) * points.w[i];
                chi2 += r * r;
            }
            if chi2.is_finite() && best.is_none_or(|(c, _)| chi2 < c) {
                best = Some((chi2, [c0, c1, theta[0], theta[1]]));
            }
        }
    }
    best.map(|(_, q)| q)
}

/// Outcome of the iteration.
pub(super) struct Lm {
    pub(super) p: [f64; K],
    pub(super) chi2: f64,
    pub(super) converged: bool,
    pub(super) iterations: usize,
}

/// χ² at solver parameters p (∞ if the model is not finite).
pub(super) fn chi2_at(model: &Model, points: &Points, p: &[f64; K]) -> f64 {
    let q = model.natural(p);
    let mut chi2 = 0.0;
    for i in 0..points.len() {
        let r = (points.y[i] - model.value(&q, points.t[i])) * points.w[i];
        chi2 += r * r;
    }
    if chi2.is_finite() {
        chi2
    } else {
        f64::INFINITY
    }
}

/// Normal matrix JᵀWJ and gradient JᵀW r on the natural scale, with χ².
pub(super) fn normal_equations(
    model: &Model,
    points: &Points,
    q: &[f64; K],
) -> (Mat, [f64; K], f64) {
    let mut a = [[0.0; K]; K];
    let mut g = [0.0; K];
    let mut chi2 = 0.0;
    for i in 0..points.len() {
        let (f, df) = model.value_grad(q, points.t[i]);
        let w = points.w[i];
        let r = (points.y[i] - f) * w;
        chi2 += r * r;
        for j in 0..K {
            let jj = df[j] * w;
            g[j] += jj * r;
            for k in 0..=j {
                a[j][k] += jj * df[k] * w;
            }
        }
    }
    for j in 0..K {
        for k in 0..j {
            a[k][j] = a[j][k];
        }
    }
    (a, g, chi2)
}

/// Levenberg–Marquardt with Marquardt's diagonal scaling (floored so that a parameter without
/// influence does not make the damped matrix singular) and Nielsen's update of the damping.
pub(super) fn levenberg_marquardt(
    model: &Model,
    points: &Points,
    mut p: [f64; K],
    bounds: &[(f64, f64); K],
    options: &Iteration,
) -> Lm {
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let mut iterations = 0;
    let mut converged = false;
    let mut chi2 = chi2_at(model, points, &p);
    if !chi2.is_finite() {
        return Lm {
            p,
            chi2,
            converged,
            iterations,
        };
    }
    'outer: while iterations < options.max_iterations {
        iterations += 1;
        // Jacobian on the solver scale = natural Jacobian × dq/dp
        let q = model.natural(&p);
        let (aq, gq, _) = normal_equations(model, points, &q);
        let d = model.dq_dp(&p);
        let mut a = [[0.0; K]; K];
        let mut g = [0.0; K];
        for j in 0..K {
            g[j] = gq[j] * d[j];
            for k in 0..K {
                a[j][k] = aq[j][k] * d[j] * d[k];
            }
        }
        // active set: a parameter on its bound whose descent direction (+g) points out of the
        // box is held; its row and column become the identity, its gradient zero
        for j in 0..K {
            let out = options.fixed[j].is_some()
                || (p[j] <= bounds[j].0 && g[j] < 0.0)
                || (p[j] >= bounds[j].1 && g[j] > 0.0);
            if out {
                g[j] = 0.0;
                for k in 0..K {
                    a[j][k] = 0.0;
                    a[k][j] = 0.0;
                }
                a[j][j] = 1.0;
            }
        }
        // estimated distance to minimum, gᵀA⁻¹g (predicted χ² decrease of a Gauss–Newton step)
        if let Some(step) = spd_solve(&a, &g, 1e-15) {
            let edm: f64 = (0..K).map(|j| g[j] * step[j]).sum();
            if edm.abs() < options.tolerance {
                converged = true;
                break;
            }
        }
        let max_diag = (0..K).map(|j| a[j][j]).fold(0.0, f64::max);
        let floor = 1e-12 * max_diag.max(f64::MIN_POSITIVE);
        loop {
            let mut damped = a;
            for j in 0..K {
                damped[j][j] += lambda * a[j][j].max(floor);
            }
            let step = spd_solve(&damped, &g, 0.0);
            if let Some(step) = step {
                let mut trial = p;
                for j in 0..K {
                    trial[j] = (p[j] + step[j]).clamp(bounds[j].0, bounds[j].1);
                }
                let chi2_trial = chi2_at(model, points, &trial);
                // gain ratio: actual over predicted decrease (predicted for the damped step)
                let predicted: f64 =
                    (0..K).map(|j| 2.0 * g[j] * step[j]).sum::<f64>() - quad(&a, &step);
                let actual = chi2 - chi2_trial;
                if actual > 0.0 && chi2_trial.is_finite() {
                    let rho = if predicted > 0.0 {
                        actual / predicted
                    } else {
                        1.0
                    };
                    lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                    nu = 2.0;
                    p = trial;
                    let small = actual < 0.1 * options.tolerance;
                    chi2 = chi2_trial;
                    if small {
                        // the step no longer changes χ²: at the minimum within rounding
                        converged = true;
                        break 'outer;
                    }
                    break;
                }
            }
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e16 {
                // no downhill step: at a minimum to the precision of χ², or stuck
                break 'outer;
            }
        }
    }
    Lm {
        p,
        chi2,
        converged,
        iterations,
    }
}

/// xᵀ A x.
pub(super) fn quad(a: &Mat, x: &[f64; K]) -> f64 {
    let mut s = 0.0;
    for j in 0..K {
        for k in 0..K {
            s += x[j] * a[j][k] * x[k];
        }
    }
    s
}
