//! The versions of a lattice's random stream under the rejection-free algorithm
//! (docs/rsa.md#stream-versions): how the words of the lattice's generator become the draws of
//! an event. The `literal` algorithm has one stream (the realization's ChaCha20 words, as the
//! elementary steps name them) and ignores the version.
//!
//! - **1**: ChaCha20, the realization's stream of the seed derivation (`proto::seed`). The steps
//!   to the next candidate are ⌊ln u / ln q̄⌋ (one word and a logarithm); a uniform in [0, 1)
//!   takes the high 53 bits of a word; an index in 0..n is Lemire's multiply-and-reject on
//!   64-bit words; a direction is an index in 0..2. Every run before version 2 existed used it.
//! - **2** (default): ChaCha8 of the same key and stream id (eight rounds instead of twenty).
//!   The steps to the next candidate are ⌊E / (−ln q̄)⌋ with E exponential, drawn by the
//!   ziggurat method (`rand_distr::Exp1`: one word, no logarithm, in all but about 1 % of
//!   draws); an index is Lemire's method on 32-bit words (a lattice has fewer than 2^32 sites);
//!   a direction is the top bit of a 32-bit word; a choice of probability x/r compares a 32-bit
//!   word with 2^32·x/r and draws a further word only when the two fall in the same step of
//!   2^−32. Each draw is exact in distribution, as in
//!   version 1; only the words differ, so the trajectories do.

use crate::uniform::{below, half_open01, open01};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::{ChaCha8Rng, ChaCha20Rng};
use rand_distr::{Distribution, Exp1};

pub use crate::models::stream_version::StreamVersion;

/// The draws the rejection-free algorithm makes, in a stream version's words.
pub trait Draws {
    /// The number of failed steps before the next candidate, as a real whose floor it is:
    /// geometric with success probability 1 − q̄, given ln q̄ < 0.
    fn steps_before(&mut self, ln_q: f64) -> f64;
    /// Whether u·r < x for a fresh uniform u in [0, 1) (0 < r): an event of probability
    /// x/r, clipped to [0, 1].
    fn chance(&mut self, x: f64, r: f64) -> bool;
    /// A uniform index in `0..n` (1 ≤ n < 2^32).
    fn index(&mut self, n: usize) -> usize;
    /// A fair coin.
    fn coin(&mut self) -> bool;
}

/// Version 1: the realization's ChaCha20 stream.
impl Draws for ChaCha20Rng {
    #[inline]
    fn steps_before(&mut self, ln_q: f64) -> f64 {
        open01(self).ln() / ln_q
    }
    #[inline]
    fn chance(&mut self, x: f64, r: f64) -> bool {
        half_open01(self) * r < x
    }
    #[inline]
    fn index(&mut self, n: usize) -> usize {
        below(self, n as u64) as usize
    }
    #[inline]
    fn coin(&mut self) -> bool {
        below(self, 2) == 0
    }
}

/// 2^32.
const TWO_32: f64 = 4_294_967_296.0;

/// Whether (w + f)·r < x·2^32, that is u·r < x for u = (w + f)/2^32, with f in [0, 1) drawn
/// by `refine` only if the first word w cannot settle it.
#[inline(always)]
fn decide(w: u32, x: f64, r: f64, refine: impl FnOnce() -> f64) -> bool {
    let w = f64::from(w);
    let scaled = x * TWO_32;
    if (w + 1.0) * r <= scaled {
        true
    } else if w * r >= scaled {
        false
    } else {
        refine() * r < scaled - w * r
    }
}

/// Version 2: ChaCha8 of the realization's key and stream id.
#[derive(Debug, Clone)]
pub struct Stream2(ChaCha8Rng);

impl Stream2 {
    /// Version 2 of the realization whose version-1 stream `rng` is (at its start).
    pub fn new(rng: &ChaCha20Rng) -> Self {
        let mut words = ChaCha8Rng::from_seed(rng.get_seed());
        words.set_stream(rng.get_stream());
        Self(words)
    }

    /// 32-bit words drawn so far (benchmarks).
    pub fn words(&self) -> u128 {
        self.0.get_word_pos()
    }
}

impl Draws for Stream2 {
    #[inline]
    fn steps_before(&mut self, ln_q: f64) -> f64 {
        let e: f64 = Exp1.sample(&mut self.0);
        e / -ln_q
    }
    /// The first 32 bits of u decide unless they fall in the one step of 2^−32 that holds
    /// x/r (probability 2^−32 per draw); then u is refined by a further word, so u is exact to
    /// 53 + 32 bits where it matters.
    #[inline]
    fn chance(&mut self, x: f64, r: f64) -> bool {
        let w = self.0.next_u32();
        decide(w, x, r, || half_open01(&mut self.0))
    }
    #[inline]
    fn index(&mut self, n: usize) -> usize {
        debug_assert!(n > 0 && n <= u32::MAX as usize);
        let n = n as u32;
        let mut m = u64::from(self.0.next_u32()) * u64::from(n);
        if (m as u32) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u32) < threshold {
                m = u64::from(self.0.next_u32()) * u64::from(n);
            }
        }
        (m >> 32) as usize
    }
    #[inline]
    fn coin(&mut self) -> bool {
        self.0.next_u32() >> 31 == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_two_draws_have_their_laws() {
        let mut s = Stream2::new(&proto::seed::realization_rng(7, 1, 0));
        let n = 200_000;
        // geometric with q = 0.99: mean failures q/(1 − q) = 99, variance q/(1 − q)² = 9900
        let ln_q = 0.99f64.ln();
        let mean = (0..n).map(|_| s.steps_before(ln_q).floor()).sum::<f64>() / n as f64;
        let se = (9900.0 / n as f64).sqrt();
        assert!((mean - 99.0).abs() < 5.0 * se, "mean failures {mean}");
        // indices uniform on 0..7, coins fair
        let mut counts = [0u32; 7];
        let mut heads = 0u32;
        for _ in 0..70_000 {
            counts[s.index(7)] += 1;
            heads += u32::from(s.coin());
        }
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 5.0 * 93.0, "{counts:?}");
        }
        assert!((heads as f64 - 35_000.0).abs() < 5.0 * 132.0, "{heads}");
        // chances: probability 0.3 (and the edges 0 and 1)
        let hits = (0..200_000).filter(|_| s.chance(0.3, 1.0)).count() as f64;
        assert!((hits - 60_000.0).abs() < 5.0 * 205.0, "{hits}");
        assert!((0..1000).all(|_| s.chance(2.0, 2.0)));
        assert!((0..1000).all(|_| !s.chance(0.0, 2.0)));
        // a threshold inside the first word's step is settled by the refining uniform
        // (x/r = 7.25·2^−32: true below 7, false from 8, inside word 7 true for f < 0.25)
        let (x, r) = (7.25 / TWO_32 * 2.0, 2.0);
        assert!(decide(7, x, r, || 0.2));
        assert!(!decide(7, x, r, || 0.3));
        assert!(decide(6, x, r, || unreachable!()));
        assert!(!decide(8, x, r, || unreachable!()));
        // an index range near 2^32 stays in range
        for _ in 0..1000 {
            assert!(s.index(u32::MAX as usize) < u32::MAX as usize);
        }
    }
}
