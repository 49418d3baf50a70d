//! What a lattice records while it runs (docs/rsa.md#observables): the dimer count at the bin
//! centres and the first passages through the coverage levels θ_k of `t_theta`.

use proto::LogBins;
use proto::wire::ABSENT;

/// Number of coverage levels of `t_theta`: θ_k = 0.880 + 0.005·k for k = 0..LEVELS (< 1).
pub const LEVELS: usize = 24;

/// Coverage level θ_k = (880 + 5k)/1000 of `t_theta`.
pub fn level(k: usize) -> f64 {
    (880 + 5 * k) as f64 / 1000.0
}

/// Smallest dimer count D with coverage 2D/L ≥ θ_k, in exact integer arithmetic.
pub fn level_dimers(k: usize, lattice: u64) -> u64 {
    let num = (880 + 5 * k as u128) * u128::from(lattice);
    num.div_ceil(2000) as u64
}

/// What a lattice reports while it runs: the dimer count at the bin centres and the first
/// passages through the coverage levels.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// Attempts ⌊c_m·L⌋ at which bin centre c_m samples the state.
    centre_attempts: Vec<u64>,
    coverage: Vec<i64>,
    next_centre_attempts: u64,
    levels: Vec<u64>,
    first_passage: Vec<i64>,
    /// Levels passed so far (first passages are ordered: the levels increase).
    passed: usize,
    next_level_dimers: u64,
}

impl Recorder {
    /// A recorder for `bins` and the `t_theta` levels on a lattice of `lattice` sites.
    pub fn new(bins: &LogBins, lattice: u64) -> Self {
        let centre_attempts: Vec<u64> = bins
            .centres()
            .iter()
            .map(|&c| (c * lattice as f64).floor() as u64)
            .collect();
        let levels: Vec<u64> = (0..LEVELS).map(|k| level_dimers(k, lattice)).collect();
        let mut r = Self {
            coverage: Vec::with_capacity(centre_attempts.len()),
            next_centre_attempts: u64::MAX,
            centre_attempts,
            first_passage: vec![ABSENT; levels.len()],
            passed: 0,
            next_level_dimers: u64::MAX,
            levels,
        };
        r.next_centre_attempts = r.centre_attempts.first().copied().unwrap_or(u64::MAX);
        r.next_level_dimers = r.levels.first().copied().unwrap_or(u64::MAX);
        r
    }

    /// A recorder that records nothing (benchmarks).
    pub fn none() -> Self {
        Self {
            centre_attempts: Vec::new(),
            coverage: Vec::new(),
            next_centre_attempts: u64::MAX,
            levels: Vec::new(),
            first_passage: Vec::new(),
            passed: 0,
            next_level_dimers: u64::MAX,
        }
    }

    /// Step `n` is about to change the state, which has `dimers` dimers: every centre that
    /// samples before step n sees it.
    #[inline]
    pub fn before_step(&mut self, n: u64, dimers: u64) {
        while self.next_centre_attempts < n {
            self.coverage.push(dimers as i64);
            self.next_centre_attempts = self
                .centre_attempts
                .get(self.coverage.len())
                .copied()
                .unwrap_or(u64::MAX);
        }
    }

    /// Step `n` left `dimers` dimers.
    #[inline]
    pub fn after_step(&mut self, n: u64, dimers: u64) {
        while dimers >= self.next_level_dimers {
            self.first_passage[self.passed] = n as i64;
            self.passed += 1;
            self.next_level_dimers = self.levels.get(self.passed).copied().unwrap_or(u64::MAX);
        }
    }

    /// The run ended with `dimers` dimers: the remaining centres see it.
    pub fn finish(mut self, dimers: u64) -> Series {
        self.before_step(u64::MAX, dimers);
        Series {
            coverage: self.coverage,
            t_theta: self.first_passage,
        }
    }
}

/// The two observables of one lattice, in quanta.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Series {
    /// Dimer count D at each bin centre (θ = 2D/L).
    pub coverage: Vec<i64>,
    /// Attempts at first passage through each level θ_k, or [`ABSENT`].
    pub t_theta: Vec<i64>,
}
