//! The versions of a fractional realization's random stream: how its words become the draws of
//! each step — the uniforms u, v of the waiting time and the uniform x in [0, 1) that picks the
//! flip. Both versions start from the realization's ChaCha20 stream of the seed derivation
//! (`proto::seed`); a version-1 point keeps the seed key it always had, a version-2 point's key
//! also hashes the version (`Fractional::key_bytes`).
//!
//! - **1**: ChaCha20, three words per step: u, v from the high 52 bits of the first two, x from
//!   the high 53 bits of the third. Every run before version 2 existed used it.
//! - **2** (default): ChaCha8 of the same key and stream id, two words per step: u, v from
//!   their high 52 bits as in version 1, the first 24 bits of x from their low 12 bits (the
//!   first word's, then the second's). A comparison that 24 bits cannot settle (probability
//!   2^−24 per comparison) refines x with one more word, drawn from the same ChaCha8 stream at
//!   word 2^64 on, so the steps' words do not depend on when that happens. Eight ChaCha rounds
//!   instead of twenty and two words instead of three make the generator about a quarter of
//!   version 1's cost (measured: 0.5 s against 2.1 s of the default run), which was the
//!   largest part of a realization (issue 17, item 6); x is still exact: it is compared, never
//!   rounded.

use crate::numerics::waiting_time::BATCH;
use crate::uniform::{half_open01, half_open01_from, open01_from};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::{ChaCha8Rng, ChaCha20Rng};

pub use crate::models::stream_version::StreamVersion;

/// How a stream version lays out the draws of a step.
pub(super) trait StepStream {
    /// Whether x holds only its first 24 bits, refined by [`StepStream::refine`] when a
    /// comparison needs more.
    const COARSE: bool;

    /// The draws of the next [`BATCH`] steps, in the stream's order.
    fn fill(&mut self, u: &mut [f64; BATCH], v: &mut [f64; BATCH], x: &mut [f64; BATCH]);

    /// A uniform in [0, 1): the bits of a coarse x beyond its 24th.
    fn refine(&mut self) -> f64;
}

/// `N` words of `rng` at once: the same words, in the same order, as `N` calls of `next_u64`.
#[inline]
fn words<const N: usize>(rng: &mut impl Rng) -> [u64; N] {
    let mut bytes = [[0u8; 8]; N];
    rng.fill_bytes(bytes.as_flattened_mut());
    bytes.map(u64::from_le_bytes)
}

/// Version 1.
impl StepStream for ChaCha20Rng {
    const COARSE: bool = false;

    #[inline]
    fn fill(&mut self, u: &mut [f64; BATCH], v: &mut [f64; BATCH], x: &mut [f64; BATCH]) {
        let w: [u64; 3 * BATCH] = words(self);
        for i in 0..BATCH {
            u[i] = open01_from(w[3 * i]);
            v[i] = open01_from(w[3 * i + 1]);
            x[i] = half_open01_from(w[3 * i + 2]);
        }
    }

    fn refine(&mut self) -> f64 {
        unreachable!("stream version 1 draws x whole")
    }
}

/// Version 2: the steps' words and, made when first needed, the refining words.
pub(super) struct Stream2 {
    steps: ChaCha8Rng,
    refining: Option<ChaCha8Rng>,
}

/// One step of a coarse x: 2^−24.
pub(super) const COARSE_STEP: f64 = 1.0 / COARSE_SCALE;

/// 2^24: a coarse x times this is its first 24 bits as an integer.
pub(super) const COARSE_SCALE: f64 = 16_777_216.0;

impl Stream2 {
    /// Version 2 of the realization whose version-1 stream `rng` is (at its start).
    pub(super) fn new(rng: &ChaCha20Rng) -> Self {
        let mut steps = ChaCha8Rng::from_seed(rng.get_seed());
        steps.set_stream(rng.get_stream());
        Self {
            steps,
            refining: None,
        }
    }
}

impl StepStream for Stream2 {
    const COARSE: bool = true;

    #[inline]
    fn fill(&mut self, u: &mut [f64; BATCH], v: &mut [f64; BATCH], x: &mut [f64; BATCH]) {
        let w: [u64; 2 * BATCH] = words(&mut self.steps);
        for i in 0..BATCH {
            let (a, b) = (w[2 * i], w[2 * i + 1]);
            u[i] = open01_from(a);
            v[i] = open01_from(b);
            x[i] = (((a & 0xfff) << 12) | (b & 0xfff)) as f64 * COARSE_STEP;
        }
    }

    #[cold]
    fn refine(&mut self) -> f64 {
        let steps = &self.steps;
        let r = self.refining.get_or_insert_with(|| {
            let mut r = steps.clone();
            r.set_word_pos(1u128 << 64);
            r
        });
        half_open01(r)
    }
}

/// Whether the step's x is below `a` (in [0, 1]). A coarse x (the first 24 bits, so x is in
/// [x, x + 2^−24)) is refined only when `a` falls inside that interval, once per step: `fine`
/// keeps the refinement for the step's other comparisons.
#[inline(always)]
pub(super) fn below<S: StepStream>(x: f64, a: f64, fine: &mut Option<f64>, s: &mut S) -> bool {
    if !S::COARSE {
        return x < a;
    }
    let sure = x + COARSE_STEP <= a;
    if !sure && x < a {
        // a − x is exact (x ≤ a < 2x, or x = 0) and so is its scaling by 2^24
        let f = *fine.get_or_insert_with(|| s.refine());
        return f < (a - x) * COARSE_SCALE;
    }
    sure
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_one_fill_is_the_words_in_order() {
        let mut a = proto::seed::realization_rng(4, 5, 6);
        let mut b = a.clone();
        let (mut u, mut v, mut x) = ([0.0; BATCH], [0.0; BATCH], [0.0; BATCH]);
        a.fill(&mut u, &mut v, &mut x);
        for i in 0..BATCH {
            assert_eq!(u[i], crate::uniform::open01(&mut b));
            assert_eq!(v[i], crate::uniform::open01(&mut b));
            assert_eq!(x[i], half_open01(&mut b));
        }
    }

    /// A coarse x compared through [`below`] is a uniform: over many steps the fraction below
    /// a threshold is the threshold, and thresholds inside a coarse interval are resolved by
    /// the refining words.
    #[test]
    fn coarse_comparisons_are_those_of_an_exact_uniform() {
        let mut s = Stream2::new(&proto::seed::realization_rng(7, 8, 9));
        let n = 200_000;
        let (mut u, mut v, mut x) = ([0.0; BATCH], [0.0; BATCH], [0.0; BATCH]);
        let (mut below_third, mut below_edge) = (0u32, 0u32);
        for _ in 0..n / BATCH {
            s.fill(&mut u, &mut v, &mut x);
            for &xi in &x {
                let mut fine = None;
                below_third += u32::from(below(xi, 1.0 / 3.0, &mut fine, &mut s));
                // a threshold half-way inside the coarse interval of x itself: always refined
                let mut fine = None;
                below_edge += u32::from(below(xi, xi + 0.5 * COARSE_STEP, &mut fine, &mut s));
                assert!(fine.is_some());
            }
        }
        let n = f64::from((n / BATCH * BATCH) as u32);
        // binomial standard errors: 1.05e-3 and 1.12e-3; 5 sigma
        assert!((f64::from(below_third) / n - 1.0 / 3.0).abs() < 5.3e-3);
        assert!((f64::from(below_edge) / n - 0.5).abs() < 5.6e-3);
        // and u, v use the high bits, x the low ones: they are not the same numbers
        assert!(u.iter().zip(&x).all(|(a, b)| a != b));
    }

    #[test]
    fn versions_read_and_write_as_their_numbers() {
        assert_eq!(serde_json::to_string(&StreamVersion::V2).unwrap(), "2");
        let v: StreamVersion = serde_json::from_str("1").unwrap();
        assert_eq!(v, StreamVersion::V1);
        assert!(serde_json::from_str::<StreamVersion>("3").is_err());
        assert_eq!(StreamVersion::default(), StreamVersion::V2);
    }
}
