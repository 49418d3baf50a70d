//! The chain of one realization: the state N_d and the clock, advanced step by step
//! ([`Chain::step`]) or flip by flip ([`Chain::flip`], rejection-free; see the module
//! documentation of [`super`]), drawing from a stream version ([`super::stream`]).

use super::memo::{Memo, memo};
use super::params::{FractionalParams, alpha_of_gamma, nu};
use super::stream::{COARSE_SCALE, StepStream, below};
use crate::numerics::waiting_time::BATCH;
use crate::numerics::waiting_time::MittagLefflerWaitingTime;
use std::cell::RefCell;
use std::rc::Rc;

/// The intensity in force at clock time `t`.
#[derive(Debug, Clone, Copy)]
struct Regime {
    waiting: MittagLefflerWaitingTime,
    /// p_ud = γ/(1+γ): probability that a step attempts down → up.
    p_up: f64,
}

impl Regime {
    fn new(p: &FractionalParams, gamma: f64) -> Self {
        let alpha = alpha_of_gamma(gamma);
        Self {
            waiting: MittagLefflerWaitingTime::new(alpha, nu(p.objects, p.omega, alpha)),
            p_up: gamma / (1.0 + gamma),
        }
    }
}

/// Largest N for which a chain tabulates its flip probabilities per N_d.
const FLIP_TABLE_MAX: u32 = 1 << 12;

/// The draws of the next steps, made ahead a batch at a time in the stream's order, with their
/// waiting times computed for the whole batch ([`MittagLefflerWaitingTime::from_uniforms_batch`],
/// vectorised, the bits of the scalar form) — for the regime of the step that starts the batch,
/// and again for the rest of the batch when a switch changes the regime. A realization owns its
/// stream, so the draws left unused at its end change nothing else.
struct Ahead {
    u: [f64; BATCH],
    v: [f64; BATCH],
    x: [f64; BATCH],
    wait: [f64; BATCH],
    /// The distribution `wait` was computed for.
    waits_of: MittagLefflerWaitingTime,
    next: usize,
}

impl Ahead {
    fn new(waiting: MittagLefflerWaitingTime) -> Self {
        Self {
            u: [0.0; BATCH],
            v: [0.0; BATCH],
            x: [0.0; BATCH],
            wait: [0.0; BATCH],
            waits_of: waiting,
            next: BATCH,
        }
    }

    /// The index of the next step's draws, whose waiting time is one of `waiting`: the batch is
    /// refilled when it is used up, and (only if `may_change`: a chain with a switch) its
    /// waiting times recomputed when `waiting` is not the distribution they are of.
    #[inline(always)]
    fn take<S: StepStream>(
        &mut self,
        waiting: &MittagLefflerWaitingTime,
        may_change: bool,
        s: &mut S,
    ) -> usize {
        if self.next == BATCH {
            self.refill(waiting, s);
        } else if may_change && self.waits_of != *waiting {
            self.waits(waiting);
        }
        self.next += 1;
        self.next - 1
    }

    #[inline(never)]
    fn refill<S: StepStream>(&mut self, waiting: &MittagLefflerWaitingTime, s: &mut S) {
        s.fill(&mut self.u, &mut self.v, &mut self.x);
        self.waits(waiting);
        self.next = 0;
    }

    #[inline(never)]
    fn waits(&mut self, waiting: &MittagLefflerWaitingTime) {
        waiting.from_uniforms_batch(&self.u, &self.v, &mut self.wait);
        self.waits_of = *waiting;
    }
}

/// Probabilities of a down → up and of an up → down flip in one step at regime `r` with `down`
/// of the `objects` down.
#[inline]
fn flip_probabilities(objects: u32, r: &Regime, down: u32) -> (f64, f64) {
    let frac_down = f64::from(down) / f64::from(objects);
    (r.p_up * frac_down, (1.0 - r.p_up) * (1.0 - frac_down))
}

/// What a flip at one N_d needs (an entry of [`Chain::flips`]).
#[derive(Debug, Clone, Copy)]
struct FlipEntry {
    /// p_du: the probability of a down → up flip in one step.
    p_du: f64,
    /// q: the probability of any flip in one step.
    q: f64,
    /// q^(−1/α): scales one waiting time to the wait for the next flip.
    scale: f64,
    /// p_du/q, a flip's chance to be down → up (1 exactly when no up → down flip is possible:
    /// p_du·(1/p_du) may round below it).
    to_up: f64,
    /// ⌊(p_du/q)·2^24⌋: a coarse x of first bits k is surely below `to_up` when k is less than
    /// this, surely not when k is more, and needs its further bits when k equals it (unless
    /// (p_du/q)·2^24 is an integer: then surely not).
    to_up_coarse: u32,
    /// Whether (p_du/q)·2^24 is an integer.
    to_up_whole: bool,
}

/// The [`FlipEntry`] at regime `r` with `down` of the `objects` down.
#[inline]
fn flip_entry(objects: u32, r: &Regime, down: u32) -> FlipEntry {
    let (du, ud) = flip_probabilities(objects, r, down);
    let q = du + ud;
    let inv_q = 1.0 / q;
    let to_up = if ud == 0.0 { 1.0 } else { du * inv_q };
    let scaled = to_up * COARSE_SCALE; // exact: a power of two
    FlipEntry {
        p_du: du,
        q,
        scale: r.waiting.geometric_scale(inv_q),
        to_up,
        to_up_coarse: scaled.floor() as u32,
        to_up_whole: scaled.floor() == scaled,
    }
}

/// Whether a coarse x is below `e.to_up`: the answer of [`below`], from an integer comparison
/// of x's first 24 bits except when they equal ⌊to_up·2^24⌋.
#[inline(always)]
fn coarse_below<S: StepStream>(e: &FlipEntry, x: f64, s: &mut S) -> bool {
    let k = (x * COARSE_SCALE) as u32; // exact: x is k·2^−24
    if k == e.to_up_coarse && !e.to_up_whole {
        below(x, e.to_up, &mut None, s)
    } else {
        k < e.to_up_coarse
    }
}

thread_local! {
    /// The flip table of the latest parameters: a unit runs its realizations one after
    /// another at one point.
    static FLIPS: Memo<FractionalParams, Vec<FlipEntry>> = const { RefCell::new(None) };
}

/// The model's state and clock, advanced epoch by epoch.
pub(super) struct Chain<'a, S: StepStream> {
    p: &'a FractionalParams,
    before: Regime,
    after: Option<(Regime, f64)>,
    /// Per N_d, for N ≤ [`FLIP_TABLE_MAX`]: [`flip_entry`] of the regime that [`Chain::flip`]
    /// draws with (the one after the switch, if any) — the same expressions as on the fly, so
    /// the same bits, without two divisions and a power per flip; shared by the realizations of
    /// a thread ([`FLIPS`]). Empty for larger N.
    flips: Rc<Vec<FlipEntry>>,
    ahead: Ahead,
    stream: &'a mut S,
    /// N_d, the number of objects down.
    pub(super) down: u32,
    /// The clock: the time of the latest epoch.
    pub(super) t: f64,
}

impl<'a, S: StepStream> Chain<'a, S> {
    /// All objects up (N_d = 0) at time 0, drawing from `stream`.
    pub(super) fn new(p: &'a FractionalParams, stream: &'a mut S) -> Self {
        let before = Regime::new(p, p.gamma);
        let after = p.switch.map(|s| (Regime::new(p, s.gamma_to), s.t_w));
        let flips = memo(&FLIPS, p, || {
            let r = after.map_or(before, |(r, _)| r);
            if p.objects > FLIP_TABLE_MAX {
                return Vec::new();
            }
            (0..=p.objects)
                .map(|d| flip_entry(p.objects, &r, d))
                .collect()
        });
        Chain {
            p,
            before,
            after,
            flips,
            ahead: Ahead::new(before.waiting),
            stream,
            down: 0,
            t: 0.0,
        }
    }

    fn regime_at(&self, t: f64) -> &Regime {
        match &self.after {
            Some((r, t_w)) if t > *t_w => r,
            _ => &self.before,
        }
    }

    /// One waiting time of regime `r` and the uniform x that picks the step's flip.
    #[inline(always)]
    fn draw(&mut self, r: &Regime) -> (f64, f64) {
        let i = self
            .ahead
            .take(&r.waiting, self.after.is_some(), self.stream);
        (self.ahead.wait[i], self.ahead.x[i])
    }

    /// Advances to the next epoch and performs its step (one Monte-Carlo step: the picked
    /// object is down with probability N_d/N; a down → up attempt has probability p_ud).
    #[inline]
    pub(super) fn step(&mut self) {
        let r = *self.regime_at(self.t);
        let (tau, x) = self.draw(&r);
        self.t += tau;
        let (p_du_flip, p_ud_flip) =
            flip_probabilities(self.p.objects, self.regime_at(self.t), self.down);
        let mut fine = None;
        if below(x, p_du_flip, &mut fine, self.stream) {
            self.down -= 1
        } else if below(x, p_du_flip + p_ud_flip, &mut fine, self.stream) {
            self.down += 1
        }
    }

    /// Advances to the next epoch at which the state changes and performs that flip; exact in
    /// distribution for the path N_d(t) (see the module docs). Falls back to [`Chain::step`]
    /// before a switch.
    #[inline(always)]
    pub(super) fn flip(&mut self) {
        if matches!(self.after, Some((_, t_w)) if self.t <= t_w) {
            return self.step();
        }
        let r = *self.regime_at(self.t);
        let e = match self.flips.get(self.down as usize) {
            Some(&e) => e,
            None => flip_entry(self.p.objects, &r, self.down),
        };
        let (tau, x) = self.draw(&r);
        self.t += tau * e.scale;
        // down → up (never at N_d = 0, where p_du = 0), else up → down; stream 1 compares
        // x·q with p_du, as it always did; stream 2 compares x's first 24 bits as an integer
        // (the same answer as `below(x, to_up)`, without a floating-point add on the chain
        // from one flip's state to the next)
        let to_up = if S::COARSE {
            coarse_below(&e, x, self.stream)
        } else {
            x * e.q < e.p_du
        };
        // without a branch, which would be mispredicted half the time
        self.down = self.down + 1 - 2 * u32::from(to_up);
    }
}

#[cfg(test)]
mod tests {
    use super::super::stream::{COARSE_STEP, Stream2};
    use super::*;

    /// The integer comparison gives the answers of `below` at every N_d of a few points, for
    /// x's first bits just below, at and above the threshold's and at random, with the same
    /// refining words.
    #[test]
    fn coarse_below_answers_as_below() {
        let mut rng = proto::seed::realization_rng(5, 0xc0a5, 0);
        let (mut a, mut b) = (Stream2::new(&rng), Stream2::new(&rng));
        for (objects, gamma) in [(100, 1.0), (100, 3.0 / 7.0), (7, 1.5), (1, 2.0 / 3.0)] {
            let p = FractionalParams {
                objects,
                ..FractionalParams::thesis(gamma)
            };
            let r = Regime::new(&p, gamma);
            for d in 0..=objects {
                let e = flip_entry(objects, &r, d);
                let k0 = f64::from(e.to_up_coarse);
                let random = (crate::uniform::half_open01(&mut rng) * COARSE_SCALE).floor();
                for k in [k0 - 1.0, k0, k0 + 1.0, random] {
                    if !(0.0..COARSE_SCALE).contains(&k) {
                        continue;
                    }
                    let x = k * COARSE_STEP;
                    let want = below(x, e.to_up, &mut None, &mut a);
                    assert_eq!(
                        coarse_below(&e, x, &mut b),
                        want,
                        "N {objects}, d {d}, k {k}"
                    );
                }
            }
        }
    }
}
