//! The reference algorithm: SPEC §2's elementary steps one by one, with the draws they name.

use super::Recorder;
use super::lattice::Site;
use super::protocol::Schedule;
use crate::uniform::{below, half_open01};
use rand_chacha::ChaCha20Rng;

/// A lattice advanced attempt by attempt.
#[derive(Debug, Clone)]
pub struct Literal {
    sites: Vec<Site>,
    dimers: u64,
    attempts: u64,
    schedule: Schedule,
}

impl Literal {
    /// An empty lattice of `l` ≥ 3 sites under `schedule`.
    pub fn new(l: usize, schedule: Schedule) -> Self {
        Self::from_sites(vec![Site::Empty; l], 0, schedule)
    }

    /// A lattice in state `sites` after `attempts` attempts (benchmarks start from a dense
    /// state).
    pub fn from_sites(sites: Vec<Site>, attempts: u64, mut schedule: Schedule) -> Self {
        let dimers = sites.iter().filter(|&&s| s == Site::Left).count() as u64;
        schedule.observe(attempts, dimers);
        Self {
            sites,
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
                let left = match covered {
                    Site::Left => j,
                    _ if j == 0 => last,
                    _ => j - 1,
                };
                let right = if left == last { 0 } else { left + 1 };
                self.sites[left] = Site::Empty;
                self.sites[right] = Site::Empty;
                self.dimers -= 1;
            }
            self.attempts = n;
            if self.dimers != before {
                rec.after_step(n, self.dimers);
                self.schedule.observe(n, self.dimers);
            }
        }
    }
}
