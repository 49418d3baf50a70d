//! Mittag-Leffler waiting times (SPEC §1, thesis eq. 8.2.2): P(τ > t) = E_α(−(t/ν)^α), drawn by
//! the Kozubowski–Rachev inversion
//!   τ = −ν · ln(u) · ( sin(απ)/tan(απ·v) − cos(απ) )^(1/α),   u, v ~ U(0,1) independent,
//! which for α = 1 is the exponential τ = −ν ln u. The bracket equals
//! sin(απ(1−v))/sin(απ·v) > 0, the form used here: it has no pole at απv = π/2 (α > 1/2) and
//! stays positive and finite for every v in (0, 1).

use crate::uniform::open01;
use rand_chacha::rand_core::Rng;
use std::f64::consts::PI;

/// A Mittag-Leffler waiting-time distribution ML(α, ν) with its constants precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MittagLefflerWaitingTime {
    alpha: f64,
    nu: f64,
    inv_alpha: f64,
}

impl MittagLefflerWaitingTime {
    /// ML(α, ν) for 0 < α ≤ 1 and scale ν > 0.
    pub fn new(alpha: f64, nu: f64) -> Self {
        assert!(
            alpha > 0.0 && alpha <= 1.0,
            "alpha = {alpha} outside (0, 1]"
        );
        assert!(
            nu > 0.0 && nu.is_finite(),
            "nu = {nu} not positive and finite"
        );
        Self {
            alpha,
            nu,
            inv_alpha: 1.0 / alpha,
        }
    }

    /// The order α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The scale ν.
    pub fn nu(&self) -> f64 {
        self.nu
    }

    /// τ from two uniforms in (0, 1).
    #[inline]
    pub fn from_uniforms(&self, u: f64, v: f64) -> f64 {
        self.from_uniforms_geometric(u, v, 1.0)
    }

    /// The sum of a Geometric(q) number (≥ 1) of independent ML(α, ν) waiting times, from two
    /// uniforms: by the geometric stability of the Mittag-Leffler law it is ML(α, ν·q^(−1/α)),
    /// drawn here as τ = ν·E·(W/q)^(1/α). `inv_q` = 1/q ≥ 1; `inv_q` = 1 is one waiting time.
    #[inline]
    pub fn from_uniforms_geometric(&self, u: f64, v: f64, inv_q: f64) -> f64 {
        let e = -u.ln();
        if self.alpha == 1.0 {
            return self.nu * e * inv_q;
        }
        let ap = self.alpha * PI;
        let w = (ap * (1.0 - v)).sin() / (ap * v).sin();
        self.nu * e * (w * inv_q).powf(self.inv_alpha)
    }

    /// Draws one waiting time.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u = open01(rng);
        let v = open01(rng);
        self.from_uniforms(u, v)
    }
}
