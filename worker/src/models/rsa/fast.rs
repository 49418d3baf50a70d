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
use super::lattice::{IndexedLattice, Site, get, set};
use super::protocol::Schedule;
use super::recorder::Recorder;
use super::stream::Draws;

/// A lattice advanced event by event.
#[derive(Debug, Clone)]
pub struct Fast {
    lattice: IndexedLattice,
    attempts: u64,
    schedule: Schedule,
    /// Events (steps that changed the state, plus rejected candidates) so far.
    events: u64,
    /// Memo of a = A/L and ln(1 − a) by A (NaN: not yet computed).
    adsorption: Vec<(f64, f64)>,
    /// Memo of b̄ = c·D·p̄/L and ln(1 − b̄) by D, with the p̄ they hold for (NaN: none).
    desorption: Vec<(f64, f64, f64)>,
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
            adsorption: vec![(0.0, f64::NAN); l + 1],
            desorption: vec![(f64::NAN, 0.0, 0.0); l / 2 + 1],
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

    /// b̄ = c·D·p̄/L and ln(1 − b̄), memoised for D at p̄.
    #[cold]
    fn memo_desorption(&mut self, d: u64, p_bar: f64, c: u64, lf: f64) -> (f64, f64) {
        let b = (c * d) as f64 * p_bar / lf;
        let v = (-b).ln_1p();
        self.desorption[d as usize] = (p_bar, b, v);
        (b, v)
    }

    /// Advances until `until` attempts have been made, reporting to `rec`.
    pub fn advance<R: Draws>(&mut self, rng: &mut R, until: u64, rec: &mut Recorder) {
        // the loop compiled for each convention (the lattice's updates differ)
        match self.lattice.convention() {
            Convention::Thesis => self.advance_as::<true, R>(rng, until, rec),
            Convention::Text => self.advance_as::<false, R>(rng, until, rec),
        }
    }

    /// [`Self::advance`] on a lattice of the convention `THESIS` says (`IndexedLattice::adsorb`).
    fn advance_as<const THESIS: bool, R: Draws>(
        &mut self,
        rng: &mut R,
        until: u64,
        rec: &mut Recorder,
    ) {
        let l = self.lattice.sites().len() as u64;
        let lf = l as f64;
        let c = self.lattice.convention().sites_per_dimer();
        let constant = self.schedule.constant_p_des();
        let mut attempts = self.attempts;
        while attempts < until {
            // window: steps attempts+1 ..= window_end, state fixed
            let time_dependent = constant.is_none() && self.schedule.depends_on_time();
            let window_end = if time_dependent {
                until.min(attempts + l)
            } else {
                until
            };
            let e = self.lattice.adsorbing_count();
            let d = self.lattice.dimer_count();
            let p_bar = match constant {
                Some(p) => p,
                None => self.schedule.p_des_bound(attempts, window_end - 1, d),
            };
            // a, b̄ and ln q̄ = ln(1 − a) + ln(1 − b̄), accurate when q̄ is close to 1; the
            // terms are memoised (deterministic functions of A, resp. of D and p̄)
            // (A ≤ L and D ≤ ⌊L/2⌋ index the memos, of L + 1 and ⌊L/2⌋ + 1 entries)
            let (a, ln_a) = match get(&self.adsorption, e as usize) {
                (_, v) if v.is_nan() => {
                    let a = e as f64 / lf;
                    let memo = (a, (-a).ln_1p());
                    set(&mut self.adsorption, e as usize, memo);
                    memo
                }
                memo => memo,
            };
            let (b, ln_b) = match constant {
                // one P_des for the whole run: the memo is keyed by D alone
                Some(_) => match get(&self.desorption, d as usize) {
                    (p, _, _) if p.is_nan() => self.memo_desorption(d, p_bar, c, lf),
                    (_, b, v) => (b, v),
                },
                None => match get(&self.desorption, d as usize) {
                    (p, b, v) if p == p_bar => (b, v),
                    _ => self.memo_desorption(d, p_bar, c, lf),
                },
            };
            let ln_q = ln_a + ln_b;
            let remaining = window_end - attempts;
            // no step of the window can change the state (ln q̄ = 0), or none does
            if ln_q == 0.0 {
                attempts = window_end;
                continue;
            }
            let k_minus_1 = rng.steps_before(ln_q); // ≥ 0
            // (remaining ≤ 4·10^18 < 2^63: signed conversions, which x86 does in one
            // instruction, give the same values as unsigned ones; the negated comparison also
            // sends a NaN, which no draw gives, to the window's end)
            if !(k_minus_1 < remaining as i64 as f64) {
                attempts = window_end;
                continue;
            }
            #[allow(unsafe_code)]
            // SAFETY: 0 ≤ k_minus_1 < remaining < 2^63 here (finite, in i64's range), so the
            // conversion is exact and the saturating `as` (several instructions per event)
            // would give the same value.
            let k = unsafe { k_minus_1.to_int_unchecked::<i64>() } as u64 + 1;
            if k > remaining {
                attempts = window_end;
                continue;
            }
            let n = attempts + k; // the candidate step
            attempts = n;
            self.events += 1;
            // (a protocol that does not depend on the clock has P_des = p̄ at every step)
            let p_n = if time_dependent {
                self.schedule.p_des(n - 1, d)
            } else {
                p_bar
            };
            // candidate probability 1 − q̄ = a + (1 − a)·b̄, split by kind
            let r = a + (1.0 - a) * b;
            if rng.chance(a, r) {
                rec.before_step(n, d);
                self.lattice.adsorb::<THESIS, R>(rng);
                // the same step's desorption attempt, on D + 1 dimers
                let d1 = d + 1;
                if rng.chance((c * d1) as f64 * p_n, lf) {
                    self.lattice.desorb::<THESIS, R>(rng);
                }
            } else {
                // desorption candidate: thinning against p̄
                if p_n < p_bar && !rng.chance(p_n, p_bar) {
                    continue;
                }
                rec.before_step(n, d);
                self.lattice.desorb::<THESIS, R>(rng);
            }
            let d_after = self.lattice.dimer_count();
            if d_after != d {
                rec.after_step(n, d_after);
                // (a constant P_des has no use for the passage of θ_start)
                if constant.is_none() {
                    self.schedule.observe(n, d_after);
                }
            }
        }
        self.attempts = attempts;
    }
}
