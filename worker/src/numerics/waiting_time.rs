//! Mittag-Leffler waiting times (SPEC §1, thesis eq. 8.2.2): P(τ > t) = E_α(−(t/ν)^α), drawn by
//! the Kozubowski–Rachev inversion
//!   τ = −ν · ln(u) · ( sin(απ)/tan(απ·v) − cos(απ) )^(1/α),   u, v ~ U(0,1) independent,
//! which for α = 1 is the exponential τ = −ν ln u. The bracket equals
//! sin(απ(1−v))/sin(απ·v) > 0, the form used here: it has no pole at απv = π/2 (α > 1/2) and
//! stays positive and finite for every v in (0, 1).

use crate::uniform::open01;
use rand_chacha::rand_core::Rng;
use std::f64::consts::PI;

/// sin(x) for 0 ≤ x ≤ π, written out so that the kernel does not depend on the platform's libm:
/// reflected onto [0, π/2] with a two-part π (so values near π keep their relative accuracy),
/// then the Taylor series through x^21, whose truncation error on [0, π/2] is below 2e-18.
/// Accurate to a few ulp (tested against `f64::sin`).
#[inline]
pub fn sin_0_pi(x: f64) -> f64 {
    const PI_LO: f64 = 1.224_646_799_147_353_2e-16; // π − f64(π)
    const C: [f64; 10] = [
        -0.166_666_666_666_666_66,
        0.008_333_333_333_333_333,
        -0.000_198_412_698_412_698_4,
        2.755_731_922_398_589_3e-6,
        -2.505_210_838_544_172e-8,
        1.605_904_383_682_161_3e-10,
        -7.647_163_731_819_816e-13,
        2.811_457_254_345_520_6e-15,
        -8.220_635_246_624_33e-18,
        1.957_294_106_339_126_3e-20,
    ];
    let y = if x > std::f64::consts::FRAC_PI_2 {
        (PI - x) + PI_LO
    } else {
        x
    };
    let y2 = y * y;
    let mut p = C[9];
    for &c in C[..9].iter().rev() {
        p = p * y2 + c;
    }
    y + y * y2 * p
}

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
        let w = sin_0_pi(ap * (1.0 - v)) / sin_0_pi(ap * v);
        self.nu * e * ((w * inv_q).ln() * self.inv_alpha).exp()
    }

    /// Draws one waiting time.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u = open01(rng);
        let v = open01(rng);
        self.from_uniforms(u, v)
    }
}

#[cfg(test)]
mod sin_tests {
    use super::sin_0_pi;

    #[test]
    fn sin_matches_libm_to_a_few_ulp_over_zero_to_pi() {
        let mut worst = 0.0f64;
        for i in 1..200_000 {
            let x = std::f64::consts::PI * f64::from(i) / 200_000.0;
            let rel = (sin_0_pi(x) - x.sin()).abs() / x.sin();
            worst = worst.max(rel);
        }
        for x in [1e-300, 1e-20, 1e-8, std::f64::consts::PI - 1e-9] {
            let rel = (sin_0_pi(x) - x.sin()).abs() / x.sin();
            worst = worst.max(rel);
        }
        assert!(worst < 1e-15, "worst relative difference {worst:e}");
    }
}
