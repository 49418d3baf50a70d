//! Uniform variates from a ChaCha20 stream, with the ends of the range made explicit.

use rand_chacha::rand_core::Rng;

/// A uniform variate in the open interval (0, 1): 52 random bits, offset by half a step, so
/// the extremes are 2^−53 and 1 − 2^−53 and `ln(u)`, `ln(1 − u)`, `1/u` are always finite.
#[inline]
pub fn open01<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    open01_from(rng.next_u64())
}

/// [`open01`] of the word `w`.
#[inline(always)]
pub fn open01_from(w: u64) -> f64 {
    ((w >> 12) as f64 + 0.5) * (1.0 / 4_503_599_627_370_496.0)
}

/// A uniform variate in [0, 1) with 53 random bits.
#[inline]
pub fn half_open01<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    half_open01_from(rng.next_u64())
}

/// [`half_open01`] of the word `w`.
#[inline(always)]
pub fn half_open01_from(w: u64) -> f64 {
    (w >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// A uniform integer in `0..n` (n ≥ 1), unbiased (Lemire's multiply-and-reject).
#[inline]
pub fn below<R: Rng + ?Sized>(rng: &mut R, n: u64) -> u64 {
    debug_assert!(n > 0);
    let mut m = u128::from(rng.next_u64()) * u128::from(n);
    if (m as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (m >> 64) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_interval_ends_are_excluded() {
        struct Fixed(u64);
        impl rand_chacha::rand_core::TryRng for Fixed {
            type Error = core::convert::Infallible;
            fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
                Ok(self.0 as u32)
            }
            fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
                Ok(self.0)
            }
            fn try_fill_bytes(&mut self, _: &mut [u8]) -> Result<(), Self::Error> {
                Ok(())
            }
        }
        let lo = open01(&mut Fixed(0));
        let hi = open01(&mut Fixed(u64::MAX));
        assert!(lo > 0.0 && lo.ln().is_finite(), "lo = {lo}");
        assert!(hi < 1.0 && (1.0 - hi) > 0.0, "hi = {hi}");
    }

    #[test]
    fn below_is_uniform_on_small_ranges() {
        let mut rng = proto::seed::realization_rng(1, 2, 3);
        let mut counts = [0u32; 7];
        for _ in 0..70_000 {
            counts[below(&mut rng, 7) as usize] += 1;
        }
        for c in counts {
            assert!(
                (c as f64 - 10_000.0).abs() < 5.0 * 100.0,
                "counts {counts:?}"
            );
        }
    }
}
