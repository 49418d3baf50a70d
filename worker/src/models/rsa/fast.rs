//! The rejection-free algorithm: exact in distribution for the attempt-by-attempt process, in
//! either convention.
//!
//! In a state with A adsorption places (`text`: empty pairs; `thesis`: open sites, empty with
//! an empty neighbour) and D dimers, an elementary step's adsorption attempt (site i,
//! direction ±1: 2L equally likely choices) succeeds with probability a = A/L. `text`: it
//! succeeds iff it names an empty pair, and each pair is named by exactly two choices (L ≥ 3),
//! so the pair is uniform among the empty ones. `thesis`: it succeeds iff i is open, whatever
//! the direction, so i is uniform among the open sites; the dimer goes towards i's empty
//! neighbour, or towards either with probability 1/2 if both are empty. If it fails, the
//! desorption attempt removes a dimer with probability b_n = c·D·p_n/L, the dimer uniform
//! among the D, where p_n is the step's P_des and c the number of a dimer's sites that count
//! (`text`: both, c = 2; `thesis`: its origin, c = 1). If it succeeds, the desorption attempt
//! of the same step sees D + 1 dimers.
//!
//! Over a window of steps in which the state is fixed and p_n ≤ p̄, a step is a *candidate*
//! with probability 1 − q̄, q̄ = (1 − a)(1 − b̄), b̄ = c·D·p̄/L: either the adsorption succeeds
//! (probability a), or it fails and the desorption attempt finds a dimer and passes a p̄-coin
//! (probability (1 − a)·b̄). Steps are independent, so the number of steps up to the next
//! candidate is geometric(1 − q̄). At a candidate the kind is drawn with the conditional weights
//! a : (1 − a)·b̄; a desorption candidate is accepted with probability p_n/p̄ (thinning), which
//! makes its total probability (1 − a)·c·D·p_n/L as in the literal step; a rejected one is a
//! failed step and the search goes on from there. An adsorption is followed by the same step's
//! desorption attempt, drawn directly. A window ends at the next event, at most one time unit
//! later when P_des depends on the clock (geometric draws are memoryless, so restarting at a
//! window's end is exact), and at the end of the run.

use super::convention::Convention;
use super::lattice::{IndexedLattice, Site};
use super::protocol::Schedule;
use super::recorder::Recorder;
use crate::uniform::{half_open01, open01};
use rand_chacha::ChaCha20Rng;

/// A lattice advanced event by event.
#[derive(Debug, Clone)]
pub struct Fast {
    lattice: IndexedLattice,
    attempts: u64,
    schedule: Schedule,
    /// Events (steps that changed the state, plus rejected candidates) so far.
    events: u64,
    /// Memo of ln(1 − A/L) by A (NaN: not yet computed).
    ln_no_adsorption: Vec<f64>,
    /// Memo of ln(1 − c·D·p̄/L) by D, with the p̄ it holds for (NaN: none).
    ln_no_desorption: Vec<(f64, f64)>,
}

impl Fast {
    /// An empty lattice of `l` ≥ 3 sites under `schedule`.
    pub fn new(l: usize, convention: Convention, mut schedule: Schedule) -> Self {
        schedule.observe(0, 0);
        Self::with_lattice(IndexedLattice::empty(l, convention), 0, schedule)
    }

    fn with_lattice(lattice: IndexedLattice, attempts: u64, schedule: Schedule) -> Self {
        let l = lattice.sites().len();
        Self {
            lattice,
            attempts,
            schedule,
            events: 0,
            ln_no_adsorption: vec![f64::NAN; l + 1],
            ln_no_desorption: vec![(f64::NAN, 0.0); l / 2 + 1],
        }
    }

    /// A lattice in state `sites` after `attempts` attempts.
    pub fn from_sites(
        sites: &[Site],
        convention: Convention,
        attempts: u64,
        mut schedule: Schedule,
    ) -> Self {
        let lattice = IndexedLattice::from_sites(sites, convention);
        schedule.observe(attempts, lattice.dimer_count());
        Self::with_lattice(lattice, attempts, schedule)
    }

    /// Number of dimers.
    pub fn dimer_count(&self) -> u64 {
        self.lattice.dimer_count()
    }

    /// Attempts made so far.
    pub fn attempts(&self) -> u64 {
        self.attempts
    }

    /// Candidate steps drawn so far (a cost measure).
    pub fn events(&self) -> u64 {
        self.events
    }

    /// The lattice and its indexes.
    pub fn lattice(&self) -> &IndexedLattice {
        &self.lattice
    }

    /// Advances until `until` attempts have been made, reporting to `rec`.
    pub fn advance(&mut self, rng: &mut ChaCha20Rng, until: u64, rec: &mut Recorder) {
        let l = self.lattice.sites().len() as u64;
        let lf = l as f64;
        let c = self.lattice.convention().sites_per_dimer();
        while self.attempts < until {
            // window: steps attempts+1 ..= window_end, state fixed
            let window_end = if self.schedule.depends_on_time() {
                until.min(self.attempts + l)
            } else {
                until
            };
            let e = self.lattice.adsorbing_count();
            let d = self.lattice.dimer_count();
            let p_bar = self.schedule.p_des_bound(self.attempts, window_end - 1, d);
            let a = e as f64 / lf;
            let b = (c * d) as f64 * p_bar / lf;
            // ln q̄ = ln(1 − a) + ln(1 − b̄), accurate when q̄ is close to 1; both terms are
            // memoised (a deterministic function of A, resp. of D and p̄)
            let ln_a = match self.ln_no_adsorption[e as usize] {
                v if v.is_nan() => {
                    let v = (-a).ln_1p();
                    self.ln_no_adsorption[e as usize] = v;
                    v
                }
                v => v,
            };
            let ln_b = match self.ln_no_desorption[d as usize] {
                (p, v) if p == p_bar => v,
                _ => {
                    let v = (-b).ln_1p();
                    self.ln_no_desorption[d as usize] = (p_bar, v);
                    v
                }
            };
            let ln_q = ln_a + ln_b;
            if ln_q == 0.0 {
                // no step of the window can change the state
                self.attempts = window_end;
                continue;
            }
            let remaining = window_end - self.attempts;
            let k_minus_1 = open01(rng).ln() / ln_q; // ≥ 0; +inf impossible (u < 1)
            if k_minus_1 >= remaining as f64 {
                self.attempts = window_end;
                continue;
            }
            let k = k_minus_1 as u64 + 1;
            if k > remaining {
                self.attempts = window_end;
                continue;
            }
            let n = self.attempts + k; // the candidate step
            self.events += 1;
            let p_n = self.schedule.p_des(n - 1, d);
            // candidate probability 1 − q̄ = a + (1 − a)·b̄, split by kind
            let r = a + (1.0 - a) * b;
            if half_open01(rng) * r < a {
                rec.before_step(n, d);
                self.lattice.adsorb_random(rng);
                // the same step's desorption attempt, on D + 1 dimers
                let d1 = d + 1;
                if half_open01(rng) * lf < (c * d1) as f64 * p_n {
                    self.lattice.desorb_random(rng);
                }
            } else {
                // desorption candidate: thinning against p̄
                if p_n < p_bar && half_open01(rng) * p_bar >= p_n {
                    self.attempts = n;
                    continue;
                }
                rec.before_step(n, d);
                self.lattice.desorb_random(rng);
            }
            self.attempts = n;
            let d_after = self.lattice.dimer_count();
            if d_after != d {
                rec.after_step(n, d_after);
                self.schedule.observe(n, d_after);
            }
        }
    }
}
