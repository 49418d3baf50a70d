//! Reversible random sequential adsorption of dimers on a periodic 1D lattice (SPEC §2, thesis
//! ch. 9).
//!
//! L sites on a ring; the clock is t = (adsorption attempts)/L. An elementary step is an
//! adsorption attempt (site i and direction ±1 uniform; a dimer is placed if both sites are
//! empty) followed by a desorption attempt (site j uniform; if covered, its dimer leaves with
//! probability P_des). P_des follows a [`Protocol`]. The state at time t is the lattice after
//! ⌊t·L⌋ steps.
//!
//! Two algorithms produce the same process: [`literal`] makes every step (the reference),
//! [`fast`] jumps from event to event (see its documentation for why it is exact).
//!
//! Observables per lattice:
//! - `coverage` on the time bins: θ = 2D/L at each bin's geometric centre, sent as the dimer
//!   count D (quantum 2/L, exact);
//! - `t_theta` on the coverage levels θ_k = 0.880 + 0.005·k (k = 0..=23): the first time the
//!   coverage after a step is ≥ θ_k, sent as the attempt count (quantum 1/L), or
//!   [`proto::wire::ABSENT`] if the level is not reached by t_max.
//!
//! Exact oracles (this convention): jamming at P_des = 0, θ_jam = 1 − e^(−2); equilibrium at
//! constant P_des (detailed balance, dimer activity z = 1/(2·P_des)),
//! θ_eq = 1 − (1 + 2/P_des)^(−1/2).

pub mod fast;
pub mod lattice;
pub mod literal;
pub mod protocol;

pub use fast::Fast;
pub use literal::Literal;
pub use protocol::{Protocol, Schedule, parse_protocol};

use super::{Model, ModelError, Observable, Progress, SampleSink, WholeRealization};
use proto::LogBins;
use proto::wire::ABSENT;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Parameters of reversible random sequential adsorption of dimers (SPEC §2) at one point.
/// `Default` is the thesis's chapter-9 ensemble at constant P_des = 0.01.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RsaParams {
    /// Lattice size L (sites, periodic, 3 ≤ L < 2^32 − 1). Default 1e5 (thesis).
    pub lattice: u64,
    /// Desorption-probability protocol P_des(t) (forms in [`protocol`]). Default `const:0.01`.
    pub protocol: ProtocolSpec,
    /// `literal` (attempt by attempt) or `fast` (rejection-free). Default `fast`.
    pub algorithm: Algorithm,
    /// Coverage θ_start in [0, 1] whose first passage starts a stepwise protocol's steps and
    /// switches the density-controlled protocol from its initial P_des to P_min(θ); unused by
    /// `const` and `linear`. Default 0.87 (just above jamming).
    pub theta_start: f64,
}

impl Default for RsaParams {
    fn default() -> Self {
        Self {
            lattice: 100_000,
            protocol: "const:0.01".parse().expect("a valid protocol"),
            algorithm: Algorithm::Fast,
            theta_start: 0.87,
        }
    }
}

/// A protocol parsed once, at the edge, that keeps the text it was given: the text is what
/// labels the point and what the seed derivation hashes (so `const:0.010` and `const:0.01`
/// are different points, as they always were).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub struct ProtocolSpec {
    text: String,
    protocol: Protocol,
}

impl ProtocolSpec {
    /// The parsed protocol.
    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// The text as given.
    pub fn text(&self) -> &str {
        &self.text
    }
}

impl FromStr for ProtocolSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(Self {
            protocol: parse_protocol(s)?,
            text: s.to_string(),
        })
    }
}

impl TryFrom<String> for ProtocolSpec {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<ProtocolSpec> for String {
    fn from(p: ProtocolSpec) -> String {
        p.text
    }
}

impl fmt::Display for ProtocolSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Number of coverage levels of `t_theta`: θ_k = 0.880 + 0.005·k for k = 0..LEVELS (< 1).
pub const LEVELS: usize = 24;

/// Largest lattice the indexes hold (sites are `u32`).
pub const MAX_LATTICE: u64 = (u32::MAX - 1) as u64;

/// Largest number of attempts of a run (t_max·L).
pub const MAX_ATTEMPTS: f64 = 4.0e18;

/// Coverage level θ_k = (880 + 5k)/1000 of `t_theta`.
pub fn level(k: usize) -> f64 {
    (880 + 5 * k) as f64 / 1000.0
}

/// Smallest dimer count D with coverage 2D/L ≥ θ_k, in exact integer arithmetic.
pub fn level_dimers(k: usize, lattice: u64) -> u64 {
    let num = (880 + 5 * k as u128) * u128::from(lattice);
    num.div_ceil(2000) as u64
}

/// Jamming coverage of irreversible dimer RSA, 1 − e^(−2) (Flory).
pub fn jamming_coverage() -> f64 {
    1.0 - (-2.0f64).exp()
}

/// Equilibrium coverage at constant P_des > 0: 1 − (1 + 2/P_des)^(−1/2).
pub fn equilibrium_coverage(p_des: f64) -> f64 {
    1.0 - (1.0 + 2.0 / p_des).powf(-0.5)
}

/// The algorithm of a point. Serialised as its name (`literal`, `fast`), which is also what
/// the seed derivation hashes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Algorithm {
    /// Attempt by attempt (the reference).
    Literal,
    /// Rejection-free, exact in distribution.
    Fast,
}

impl Algorithm {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Literal => "literal",
            Algorithm::Fast => "fast",
        }
    }
}

impl FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "literal" => Ok(Algorithm::Literal),
            "fast" => Ok(Algorithm::Fast),
            other => Err(format!("algorithm `{other}`: expected `literal` or `fast`")),
        }
    }
}

impl TryFrom<String> for Algorithm {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<Algorithm> for String {
    fn from(a: Algorithm) -> String {
        a.name().to_string()
    }
}

/// Checks an RSA point's parameters; the message is meant for the user.
pub fn validate(p: &RsaParams) -> Result<(), String> {
    if p.lattice < 3 {
        return Err(format!(
            "lattice L = {} must be ≥ 3 (a dimer needs two distinct pairs of neighbours)",
            p.lattice
        ));
    }
    if p.lattice > MAX_LATTICE {
        return Err(format!(
            "lattice L = {} exceeds the maximum {MAX_LATTICE}",
            p.lattice
        ));
    }
    if !(0.0..=1.0).contains(&p.theta_start) {
        return Err(format!(
            "theta_start = {} must be a coverage in [0, 1]",
            p.theta_start
        ));
    }
    Ok(())
}

/// Checks a point's parameters together with its time bins.
pub fn validate_with_bins(p: &RsaParams, bins: &LogBins) -> Result<(), String> {
    validate(p)?;
    let attempts = bins.t_max * p.lattice as f64;
    if !(attempts.is_finite() && attempts <= MAX_ATTEMPTS) {
        return Err(format!(
            "t_max·L = {attempts:e} attempts is too many (max {MAX_ATTEMPTS:e})"
        ));
    }
    Ok(())
}

/// The observables of an RSA point: 0 = `coverage` (time bins), 1 = `t_theta` (levels).
pub fn observables(p: &RsaParams, bins: &LogBins) -> Vec<Observable> {
    let l = p.lattice.max(1) as f64;
    vec![
        Observable {
            name: "coverage",
            axis_name: "t",
            axis: bins.centres(),
            quantum: 2.0 / l,
            offset: 0.0,
            relaxes: true,
        },
        Observable {
            name: "t_theta",
            axis_name: "theta",
            axis: (0..LEVELS).map(level).collect(),
            quantum: 1.0 / l,
            offset: 0.0,
            relaxes: false,
        },
    ]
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

/// Runs one lattice to `bins.t_max` and returns its series.
pub fn simulate(
    p: &RsaParams,
    bins: &LogBins,
    rng: &mut ChaCha20Rng,
) -> Result<Series, ModelError> {
    validate_with_bins(p, bins).map_err(ModelError::InvalidParameters)?;
    let schedule = Schedule::new(*p.protocol.protocol(), p.lattice, p.theta_start);
    let until = (bins.t_max * p.lattice as f64).ceil() as u64;
    let mut rec = Recorder::new(bins, p.lattice);
    let l = p.lattice as usize;
    // the empty lattice may already pass levels (never: θ_0 > 0) — no initial after_step
    let dimers = match p.algorithm {
        Algorithm::Literal => {
            let mut lattice = Literal::new(l, schedule);
            lattice.advance(rng, until, &mut rec);
            lattice.dimer_count()
        }
        Algorithm::Fast => {
            let mut lattice = Fast::new(l, schedule);
            lattice.advance(rng, until, &mut rec);
            lattice.dimer_count()
        }
    };
    Ok(rec.finish(dimers))
}

/// Runs one lattice, writing `coverage` (observable 0) and `t_theta` (observable 1).
pub fn run(
    p: &RsaParams,
    bins: &LogBins,
    rng: &mut ChaCha20Rng,
    sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    let series = simulate(p, bins, rng)?;
    sink.series(0, &series.coverage);
    sink.series(1, &series.t_theta);
    Ok(())
}

/// RSA on the seam. One lattice is one realization; one [`Model::advance`] runs it whole (a
/// lattice of the thesis takes seconds).
pub struct Rsa;

impl Model for Rsa {
    const NAME: &'static str = "rsa";
    type Params = RsaParams;
    type State = WholeRealization;

    fn validate(p: &RsaParams, bins: Option<&LogBins>) -> Result<(), String> {
        let bins = bins.ok_or("the rsa model needs time bins")?;
        validate_with_bins(p, bins)
    }

    fn observables(p: &RsaParams, bins: Option<&LogBins>) -> Vec<Observable> {
        observables(p, bins.expect("validated: rsa points have bins"))
    }

    fn start(
        _p: &RsaParams,
        _bins: Option<&LogBins>,
        rng: ChaCha20Rng,
    ) -> Result<WholeRealization, ModelError> {
        Ok(WholeRealization::new(rng))
    }

    fn advance(
        p: &RsaParams,
        bins: Option<&LogBins>,
        state: &mut WholeRealization,
        _budget: u64,
        sink: &mut dyn SampleSink,
    ) -> Result<Progress, ModelError> {
        state.run_once(bins, |bins, rng| run(p, bins, rng, sink))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::SeriesVec;
    use lattice::Site;

    fn params(l: u64, protocol: &str, algorithm: &str) -> RsaParams {
        RsaParams {
            lattice: l,
            protocol: protocol.parse().unwrap(),
            algorithm: algorithm.parse().unwrap(),
            theta_start: 0.86,
        }
    }

    #[test]
    fn levels_are_exact() {
        assert_eq!(level_dimers(0, 1000), 440);
        assert_eq!(level_dimers(0, 1001), 441); // 440.44 → 441
        assert_eq!(level_dimers(23, 100_000), 49_750);
        assert!((level(23) - 0.995).abs() < 1e-15);
    }

    #[test]
    fn indexes_stay_consistent_on_tiny_lattices() {
        for l in [3usize, 4, 5, 7] {
            let mut rng = proto::seed::realization_rng(5, l as u64, 0);
            let schedule = Schedule::new(Protocol::Constant { p: 0.3 }, l as u64, 0.0);
            let mut f = Fast::new(l, schedule);
            let mut rec = Recorder::none();
            for step in 1..2000u64 {
                f.advance(&mut rng, step * 3, &mut rec);
                f.lattice()
                    .check()
                    .unwrap_or_else(|e| panic!("L = {l}: {e}"));
            }
        }
    }

    #[test]
    fn literal_and_fast_share_states() {
        let sites = [
            Site::Left,
            Site::Right,
            Site::Empty,
            Site::Empty,
            Site::Left,
            Site::Right,
        ];
        let f = Fast::from_sites(
            &sites,
            0,
            Schedule::new(Protocol::Constant { p: 0.1 }, 6, 0.0),
        );
        assert_eq!(f.dimer_count(), 2);
        assert_eq!(f.lattice().empty_pair_count(), 1);
        let l = Literal::from_sites(
            sites.to_vec(),
            0,
            Schedule::new(Protocol::Constant { p: 0.1 }, 6, 0.0),
        );
        assert_eq!(l.dimer_count(), 2);
    }

    #[test]
    fn run_writes_both_observables() {
        let bins = LogBins {
            t_min: 0.1,
            t_max: 20.0,
            count: 8,
        };
        for alg in ["literal", "fast"] {
            let p = params(500, "const:0.0", alg);
            let mut sink = SeriesVec::default();
            let mut rng = proto::seed::realization_rng(1, 2, 3);
            run(&p, &bins, &mut rng, &mut sink).unwrap();
            assert_eq!(sink.0.len(), 2);
            assert_eq!(sink.0[0].1.len(), 8);
            assert_eq!(sink.0[1].1.len(), LEVELS);
            let obs = observables(&p, &bins);
            let theta_end = obs[0].value(*sink.0[0].1.last().unwrap() as f64);
            assert!(
                (0.82..0.91).contains(&theta_end),
                "{alg}: θ(20) = {theta_end}"
            );
            // coverage is non-decreasing without desorption
            assert!(
                sink.0[0].1.windows(2).all(|w| w[0] <= w[1]),
                "{alg}: {:?}",
                sink.0[0].1
            );
        }
    }

    #[test]
    fn validation_rejects_bad_points() {
        assert!(validate(&params(2, "const:0.1", "fast")).is_err());
        assert!("const:1.5".parse::<ProtocolSpec>().is_err());
        assert!("quick".parse::<Algorithm>().is_err());
        let mut p = params(10, "const:0.1", "fast");
        p.theta_start = 1.2;
        assert!(validate(&p).is_err());
        assert!(validate(&params(10, "const:0.1", "literal")).is_ok());
    }
}
