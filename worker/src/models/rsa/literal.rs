//! The reference algorithm: the elementary steps of the module documentation one by one, with
//! the draws they name, in either [`Convention`].

use super::convention::Convention;
use super::lattice::Site;
use super::protocol::Schedule;
use super::recorder::Recorder;
use crate::uniform::{below, half_open01};
use rand_chacha::ChaCha20Rng;

/// A lattice advanced attempt by attempt.
#[derive(Debug, Clone)]
pub struct Literal {
    sites: Vec<Site>,
    /// `thesis`: whether the site is the origin of the dimer covering it (the site its
    /// adsorption attempt picked); unused by `text`.
    origin: Vec<bool>,
    convention: Convention,
    dimers: u64,
    attempts: u64,
    schedule: Schedule,
}

impl Literal {
    /// An empty lattice of `l` ≥ 3 sites under `schedule`.
    pub fn new(l: usize, convention: Convention, schedule: Schedule) -> Self {
        Self::from_sites(vec![Site::Empty; l], convention, 0, schedule)
    }

    /// A lattice in state `sites` after `attempts` attempts (benchmarks start from a dense
    /// state). For `thesis` each dimer's origin is taken to be its left site: which of its two
    /// sites it is does not change the law (one of the L sites is its origin either way).
    pub fn from_sites(
        sites: Vec<Site>,
        convention: Convention,
        attempts: u64,
        mut schedule: Schedule,
    ) -> Self {
        let dimers = sites.iter().filter(|&&s| s == Site::Left).count() as u64;
        schedule.observe(attempts, dimers);
        Self {
            origin: sites.iter().map(|&s| s == Site::Left).collect(),
            sites,
            convention,
            dimers,
            attempts,
            schedule,
        }
    }

    /// Number of dimers.
    pub fn dimer_count(&self) -> u64 {
        self.dimers
    }

    /// Attempts made so far.
    pub fn attempts(&self) -> u64 {
        self.attempts
    }

    /// Site occupancy.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Makes elementary steps until `until` attempts have been made, reporting to `rec`.
    pub fn advance(&mut self, rng: &mut ChaCha20Rng, until: u64, rec: &mut Recorder) {
        match self.convention {
            Convention::Text => self.advance_text(rng, until, rec),
            Convention::Thesis => self.advance_thesis(rng, until, rec),
        }
    }

    /// `text`: site i and direction ±1 in one draw; a dimer iff both sites are empty. Then
    /// site j; if covered, its dimer leaves with probability P_des.
    fn advance_text(&mut self, rng: &mut ChaCha20Rng, until: u64, rec: &mut Recorder) {
        let l = self.sites.len();
        let last = l - 1;
        while self.attempts < until {
            let n = self.attempts + 1;
            rec.before_step(n, self.dimers);
            let p_des = self.schedule.p_des(self.attempts, self.dimers);
            let before = self.dimers;
            // 1. adsorption attempt: site i, direction ±1
            let x = below(rng, 2 * l as u64);
            let i = (x >> 1) as usize;
            let left = if x & 1 == 0 {
                i // pair {i, i + 1}
            } else if i == 0 {
                last
            } else {
                i - 1
            };
            let right = if left == last { 0 } else { left + 1 };
            if self.sites[left] == Site::Empty && self.sites[right] == Site::Empty {
                self.sites[left] = Site::Left;
                self.sites[right] = Site::Right;
                self.dimers += 1;
            }
            // 2. desorption attempt: site j
            let j = below(rng, l as u64) as usize;
            let covered = self.sites[j];
            if covered != Site::Empty && half_open01(rng) < p_des {
                self.remove_covering(j);
            }
            self.attempts = n;
            if self.dimers != before {
                rec.after_step(n, self.dimers);
                self.schedule.observe(n, self.dimers);
            }
        }
    }

    /// `thesis`: site i and direction d in one draw; if i is empty, a dimer on {i, i + d} if
    /// that site is empty, else on {i, i − d} if that one is; i is its origin. Then site j; if
    /// j is a dimer's origin, the dimer leaves with probability P_des.
    fn advance_thesis(&mut self, rng: &mut ChaCha20Rng, until: u64, rec: &mut Recorder) {
        let l = self.sites.len();
        let last = l - 1;
        while self.attempts < until {
            let n = self.attempts + 1;
            rec.before_step(n, self.dimers);
            let p_des = self.schedule.p_des(self.attempts, self.dimers);
            let before = self.dimers;
            // 1. adsorption attempt: site i, direction d
            let x = below(rng, 2 * l as u64);
            let i = (x >> 1) as usize;
            if self.sites[i] == Site::Empty {
                let next = if i == last { 0 } else { i + 1 };
                let prev = if i == 0 { last } else { i - 1 };
                let (ahead, behind) = if x & 1 == 0 {
                    (next, prev)
                } else {
                    (prev, next)
                };
                let partner = if self.sites[ahead] == Site::Empty {
                    Some(ahead)
                } else if self.sites[behind] == Site::Empty {
                    Some(behind)
                } else {
                    None
                };
                if let Some(p) = partner {
                    let (left, right) = if p == next { (i, p) } else { (p, i) };
                    self.sites[left] = Site::Left;
                    self.sites[right] = Site::Right;
                    self.origin[i] = true;
                    self.dimers += 1;
                }
            }
            // 2. desorption attempt: site j, a dimer's origin or not
            let j = below(rng, l as u64) as usize;
            if self.origin[j] && half_open01(rng) < p_des {
                self.remove_covering(j);
            }
            self.attempts = n;
            if self.dimers != before {
                rec.after_step(n, self.dimers);
                self.schedule.observe(n, self.dimers);
            }
        }
    }

    /// Removes the dimer covering site `j` (covered).
    #[inline]
    fn remove_covering(&mut self, j: usize) {
        let last = self.sites.len() - 1;
        let left = match self.sites[j] {
            Site::Left => j,
            _ if j == 0 => last,
            _ => j - 1,
        };
        let right = if left == last { 0 } else { left + 1 };
        self.sites[left] = Site::Empty;
        self.sites[right] = Site::Empty;
        self.origin[left] = false;
        self.origin[right] = false;
        self.dimers -= 1;
    }
}
