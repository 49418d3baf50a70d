//! Mittag-Leffler waiting times (docs/fractional.md#waiting-times-and-the-order-of-a-step;
//! thesis eqs. 8.2.1–8.2.2): P(τ > t) = E_α(−(t/ν)^α), drawn by the Kozubowski–Rachev inversion
//!   τ = −ν · ln(u) · ( sin(απ)/tan(απ·v) − cos(απ) )^(1/α),   u, v ~ U(0,1) independent,
//! which for α = 1 is the exponential τ = −ν ln u. The bracket equals
//! sin(απ(1−v))/sin(απ·v) > 0, the form used here: it has no pole at απv = π/2 (α > 1/2) and
//! stays positive and finite for every v in (0, 1).

use super::elementary;
use crate::uniform::open01;
use rand_chacha::rand_core::Rng;
use std::f64::consts::PI;

/// The number of waiting times [`MittagLefflerWaitingTime::from_uniforms_batch`] computes at
/// once.
pub const BATCH: usize = 32;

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

    /// τ from two uniforms in (0, 1), with the portable [`elementary`] functions (so the same
    /// bits on every platform).
    #[inline(always)]
    pub fn from_uniforms(&self, u: f64, v: f64) -> f64 {
        let e = -elementary::ln(u);
        if self.alpha == 1.0 {
            return self.nu * e;
        }
        let ap = self.alpha * PI;
        let w = elementary::sin_0_pi(ap * (1.0 - v)) / elementary::sin_0_pi(ap * v);
        self.nu * e * elementary::exp(elementary::ln(w) * self.inv_alpha)
    }

    /// `out[i] = from_uniforms(u[i], v[i])` for a batch of [`BATCH`], bit for bit: the loop
    /// has no branch, so it is vectorised (with AVX-512 or AVX2 where the processor has them;
    /// Rust never fuses a multiply and an add, so every lane rounds as the scalar form does).
    pub fn from_uniforms_batch(&self, u: &[f64; BATCH], v: &[f64; BATCH], out: &mut [f64; BATCH]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            #[allow(unsafe_code)]
            // SAFETY: the processor has AVX-512F (checked on the line above).
            unsafe {
                self.batch_avx512(u, v, out)
            };
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            #[allow(unsafe_code)]
            // SAFETY: the processor has AVX2 (checked on the line above).
            unsafe {
                self.batch_avx2(u, v, out)
            };
            return;
        }
        self.batch(u, v, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn batch_avx512(&self, u: &[f64; BATCH], v: &[f64; BATCH], out: &mut [f64; BATCH]) {
        self.batch(u, v, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn batch_avx2(&self, u: &[f64; BATCH], v: &[f64; BATCH], out: &mut [f64; BATCH]) {
        self.batch(u, v, out)
    }

    #[inline(always)]
    fn batch(&self, u: &[f64; BATCH], v: &[f64; BATCH], out: &mut [f64; BATCH]) {
        // (the test of α = 1 inside `from_uniforms` is the same for every i: the compiler
        // takes it out of the loop)
        for i in 0..BATCH {
            out[i] = self.from_uniforms(u[i], v[i]);
        }
    }

    /// q^(−1/α) for `inv_q` = 1/q ≥ 1: the factor that turns one waiting time into the sum of
    /// a Geometric(q) number (≥ 1) of independent ones, which by the geometric stability of the
    /// Mittag-Leffler law is ML(α, ν·q^(−1/α)).
    #[inline]
    pub fn geometric_scale(&self, inv_q: f64) -> f64 {
        if self.alpha == 1.0 {
            inv_q
        } else {
            elementary::exp(elementary::ln(inv_q) * self.inv_alpha)
        }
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
mod tests {
    use super::*;
    use crate::uniform::open01;

    /// Every code path of the batch — the portable loop, AVX2 and AVX-512 where this processor
    /// has them, and the dispatching entry — gives the bits of the scalar form, including at
    /// the ends of the uniforms' range and for α = 1.
    #[test]
    fn batches_are_bit_identical_to_the_scalar_form() {
        let mut rng = proto::seed::realization_rng(3, 0xba7c, 0);
        let ends = [2f64.powi(-53), 1.0 - 2f64.powi(-53), 0.5, 1e-9];
        for alpha in [0.05, 0.3, 0.5, 0.6, 0.9, 0.999, 1.0] {
            let d = MittagLefflerWaitingTime::new(alpha, 0.7);
            for round in 0..50 {
                let (mut u, mut v) = ([0.0; BATCH], [0.0; BATCH]);
                for i in 0..BATCH {
                    u[i] = open01(&mut rng);
                    v[i] = open01(&mut rng);
                }
                if round == 0 {
                    for (i, &a) in ends.iter().enumerate() {
                        for (j, &b) in ends.iter().enumerate() {
                            u[4 * i + j] = a;
                            v[4 * i + j] = b;
                        }
                    }
                }
                let want: Vec<u64> = (0..BATCH)
                    .map(|i| d.from_uniforms(u[i], v[i]).to_bits())
                    .collect();
                let mut got = [0.0; BATCH];
                let check = |name: &str, got: &[f64; BATCH]| {
                    let bits: Vec<u64> = got.iter().map(|x| x.to_bits()).collect();
                    assert_eq!(bits, want, "{name}, alpha = {alpha}");
                };
                d.batch(&u, &v, &mut got);
                check("portable", &got);
                d.from_uniforms_batch(&u, &v, &mut got);
                check("dispatched", &got);
                #[cfg(target_arch = "x86_64")]
                #[allow(unsafe_code)]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        // SAFETY: the processor has AVX2.
                        unsafe { d.batch_avx2(&u, &v, &mut got) };
                        check("avx2", &got);
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        // SAFETY: the processor has AVX-512F.
                        unsafe { d.batch_avx512(&u, &v, &mut got) };
                        check("avx512", &got);
                    }
                }
                // (at α = 0.05 the bracket's 20th power of v = 2^−53 overflows to +∞)
                assert!(
                    got.iter()
                        .all(|t| *t >= 0.0 && (t.is_finite() || alpha < 0.1)),
                    "{got:?}"
                );
            }
        }
    }
}
