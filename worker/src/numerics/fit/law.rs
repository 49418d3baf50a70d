//! The three relaxation laws, their parameters on the natural scale q and on the unconstrained
//! scale p the solver walks on, and their values and gradients.
//!
//! Every law is linear in its first two parameters:
//!   Mittag-Leffler, KWW:  f = q₀ − q₁·φ(t; τ, α),   φ = E_α(−(t/τ)^α) or exp(−(t/τ)^α)
//!   inverse log:          f = q₀ + (q₁ − q₀)·h(t; B, τ),   h = 1/(1 + B ln(1 + t/τ))
//! so the start-value search can solve for (q₀, q₁) exactly on a grid of the other two.
//!
//! Transforms p → q: q₀, q₁ and α as they are; τ = e^p and B = e^p. The order α keeps its
//! natural scale because it may sit on a bound (α = 1 is the exponential): the solver handles
//! it as a box constraint with an active set. A smooth map onto [lo, hi] (logistic, sine) would
//! make the Gauss–Newton model wrong near the bound, where the map's curvature dominates, and
//! the iteration would creep instead of converging.

use serde::Serialize;

/// Number of parameters of every law.
pub(crate) const K: usize = 4;

/// A relaxation law ρ(t).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Law {
    /// ρ∞ − Δρ·E_α(−(t/τ)^α), parameters (ρ∞, Δρ, τ, α), 0 < α ≤ 1.
    MittagLeffler,
    /// Kohlrausch–Williams–Watts ρ∞ − Δρ·exp(−(t/τ)^α), parameters (ρ∞, Δρ, τ, α).
    Kww,
    /// Inverse logarithmic law ρ∞ + (ρ₀ − ρ∞)/(1 + B ln(1 + t/τ)), parameters (ρ∞, ρ₀, B, τ).
    InverseLog,
}

impl Law {
    /// The parameter names in the order of [`super::FitResult::params`] and of [`super::evaluate`].
    pub fn param_names(self) -> [&'static str; 4] {
        match self {
            Law::MittagLeffler | Law::Kww => ["rho_inf", "delta_rho", "tau", "alpha"],
            Law::InverseLog => ["rho_inf", "rho_0", "B", "tau"],
        }
    }
}

/// Lower end of the order α for the Mittag-Leffler and KWW laws.
pub(crate) const ALPHA_MIN: f64 = 0.02;
/// Upper end of α for the Mittag-Leffler law (E_α is completely monotone only for α ≤ 1).
pub(crate) const ML_ALPHA_MAX: f64 = 1.0;
/// Relative step for the finite differences of E_α(−x) in x, and absolute step in α.
const FD_STEP: f64 = 1e-5;

/// A law with its bounds and its E_α(−x) evaluator.
#[derive(Clone, Copy)]
pub(crate) struct Model<'f> {
    pub law: Law,
    pub alpha_max: f64,
    pub ml: &'f dyn Fn(f64, f64) -> f64,
}

impl Model<'_> {
    /// Natural parameters from solver parameters.
    pub fn natural(&self, p: &[f64; K]) -> [f64; K] {
        match self.law {
            Law::MittagLeffler | Law::Kww => [p[0], p[1], p[2].exp(), p[3]],
            Law::InverseLog => [p[0], p[1], p[2].exp(), p[3].exp()],
        }
    }

    /// Solver parameters from natural parameters.
    pub fn solver(&self, q: &[f64; K]) -> [f64; K] {
        match self.law {
            Law::MittagLeffler | Law::Kww => {
                [q[0], q[1], q[2].ln(), q[3].clamp(ALPHA_MIN, self.alpha_max)]
            }
            Law::InverseLog => [q[0], q[1], q[2].ln(), q[3].ln()],
        }
    }

    /// dq/dp, the diagonal of the Jacobian of p → q.
    pub fn dq_dp(&self, p: &[f64; K]) -> [f64; K] {
        match self.law {
            Law::MittagLeffler | Law::Kww => [1.0, 1.0, p[2].exp(), 1.0],
            Law::InverseLog => [1.0, 1.0, p[2].exp(), p[3].exp()],
        }
    }

    /// Index of the time scale τ among the natural parameters.
    pub fn tau_index(&self) -> usize {
        match self.law {
            Law::MittagLeffler | Law::Kww => 2,
            Law::InverseLog => 3,
        }
    }

    /// The two linear basis functions at t for the nonlinear pair θ = (q₂, q₃):
    /// f = q₀·b₀ + q₁·b₁.
    pub fn basis(&self, theta: [f64; 2], t: f64) -> [f64; 2] {
        match self.law {
            Law::MittagLeffler | Law::Kww => [1.0, -self.shape(theta, t)],
            Law::InverseLog => {
                let h = self.shape(theta, t);
                [1.0 - h, h]
            }
        }
    }

    /// φ(t; τ, α) or h(t; B, τ).
    pub fn shape(&self, theta: [f64; 2], t: f64) -> f64 {
        match self.law {
            Law::MittagLeffler => {
                let (tau, alpha) = (theta[0], theta[1]);
                (self.ml)(alpha, (t / tau).powf(alpha))
            }
            Law::Kww => {
                let (tau, alpha) = (theta[0], theta[1]);
                (-(t / tau).powf(alpha)).exp()
            }
            Law::InverseLog => {
                let (b, tau) = (theta[0], theta[1]);
                1.0 / (1.0 + b * (t / tau).ln_1p())
            }
        }
    }

    /// The shape and its gradient with respect to θ (natural scale).
    fn shape_grad(&self, theta: [f64; 2], t: f64) -> (f64, [f64; 2]) {
        match self.law {
            Law::MittagLeffler => {
                let (tau, alpha) = (theta[0], theta[1]);
                let ml = self.ml;
                let x = (t / tau).powf(alpha);
                let phi = ml(alpha, x);
                // ∂φ/∂τ = φ'(x)·(−αx/τ); the central difference in x carries the factor x
                let h = FD_STEP;
                let dphi_dlnx = (ml(alpha, x * (1.0 + h)) - ml(alpha, x * (1.0 - h))) / (2.0 * h);
                let dtau = -alpha / tau * dphi_dlnx;
                // ∂φ/∂α with x = (t/τ)^α moving along; one-sided at the upper bound
                let at = |a: f64| ml(a, (t / tau).powf(a));
                let dalpha = if alpha + h <= self.alpha_max {
                    (at(alpha + h) - at((alpha - h).max(f64::MIN_POSITIVE))) / (2.0 * h)
                } else {
                    (3.0 * phi - 4.0 * at(alpha - h) + at(alpha - 2.0 * h)) / (2.0 * h)
                };
                (phi, [dtau, dalpha])
            }
            Law::Kww => {
                let (tau, alpha) = (theta[0], theta[1]);
                let r = t / tau;
                let x = r.powf(alpha);
                let phi = (-x).exp();
                let dtau = phi * alpha * x / tau;
                let dalpha = if x > 0.0 { -phi * x * r.ln() } else { 0.0 };
                (phi, [dtau, dalpha])
            }
            Law::InverseLog => {
                let (b, tau) = (theta[0], theta[1]);
                let l = (t / tau).ln_1p();
                let h = 1.0 / (1.0 + b * l);
                let db = -l * h * h;
                let dtau = b * h * h * t / (tau * (tau + t));
                (h, [db, dtau])
            }
        }
    }

    /// f(t; q).
    pub fn value(&self, q: &[f64; K], t: f64) -> f64 {
        let b = self.basis([q[2], q[3]], t);
        q[0] * b[0] + q[1] * b[1]
    }

    /// f(t; q) and ∂f/∂q.
    pub fn value_grad(&self, q: &[f64; K], t: f64) -> (f64, [f64; K]) {
        let (s, ds) = self.shape_grad([q[2], q[3]], t);
        match self.law {
            Law::MittagLeffler | Law::Kww => {
                (q[0] - q[1] * s, [1.0, -s, -q[1] * ds[0], -q[1] * ds[1]])
            }
            Law::InverseLog => {
                let c = q[1] - q[0];
                (q[0] + c * s, [1.0 - s, s, c * ds[0], c * ds[1]])
            }
        }
    }

    /// The time by which the law has done half of its change (φ or h = 1/2).
    pub fn half_time(&self, q: &[f64; K]) -> f64 {
        match self.law {
            Law::Kww => q[2] * std::f64::consts::LN_2.powf(1.0 / q[3]),
            Law::InverseLog => q[3] * (1.0 / q[2]).exp_m1(),
            Law::MittagLeffler => {
                // E_α(−x) = 1/2 by bisection in ln x over [1e−3, 1e3] (E_α(−x) is monotone)
                let alpha = q[3];
                let (mut lo, mut hi) = ((1e-3f64).ln(), (1e3f64).ln());
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if (self.ml)(alpha, mid.exp()) > 0.5 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                q[2] * (0.5 * (lo + hi)).exp().powf(1.0 / alpha)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::mittag_leffler::ml_neg;

    /// ∂f/∂q of every law against central differences of f (step 10⁻⁶ relative). The
    /// Mittag-Leffler case stays at x = (t/τ)^α ≤ 1, where even a plain series is accurate.
    #[test]
    fn gradients_match_central_differences() {
        let cases = [
            (Law::MittagLeffler, [0.8, 0.3, 50.0, 0.6], 1.0),
            (Law::MittagLeffler, [0.8, 0.3, 50.0, 1.0], 1.0),
            (Law::Kww, [0.8, 0.3, 50.0, 0.6], 1.5),
            (Law::Kww, [0.8, 0.3, 50.0, 1.3], 1.5),
            (Law::InverseLog, [0.85, 0.55, 0.4, 20.0], 1.0),
        ];
        for (law, q, alpha_max) in cases {
            let model = Model {
                law,
                alpha_max,
                ml: &ml_neg,
            };
            for t in [0.0, 0.5, 3.0, 20.0, 50.0] {
                let (f, df) = model.value_grad(&q, t);
                assert!((f - model.value(&q, t)).abs() < 1e-15, "{law:?} t = {t}");
                for j in 0..K {
                    let h = 1e-6 * q[j].abs();
                    let (mut up, mut down) = (q, q);
                    up[j] += h;
                    down[j] -= h;
                    if j == 3 && matches!(law, Law::MittagLeffler) && up[j] > 1.0 {
                        // one-sided at the Mittag-Leffler bound α = 1
                        up[j] = q[j];
                        down[j] = q[j] - 2.0 * h;
                    }
                    let fd = (model.value(&up, t) - model.value(&down, t)) / (up[j] - down[j]);
                    let scale = df[j].abs().max(1e-3);
                    assert!(
                        (fd - df[j]).abs() < 2e-5 * scale + 1e-9,
                        "{law:?} q = {q:?}, t = {t}: ∂f/∂q{j} = {} vs difference {fd}",
                        df[j]
                    );
                }
            }
        }
    }
}
