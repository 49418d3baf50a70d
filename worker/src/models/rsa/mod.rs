//! Reversible random sequential adsorption of dimers on a periodic 1D lattice (thesis ch. 9;
//! docs/rsa.md#definition).
//!
//! L sites on a ring; the clock is t = (adsorption attempts)/L. An elementary step is an
//! adsorption attempt followed by a desorption attempt; P_des follows a [`Protocol`]. The state
//! at time t is the lattice after ⌊t·L⌋ steps. The step has two readings, the [`Convention`]s:
//! - `thesis` (the default; the rules the thesis's numbers follow): adsorption picks site i
//!   uniformly and fails if it is occupied; otherwise a direction d = ±1 uniformly, and the
//!   dimer goes on {i, i + d} if that site is empty, else on {i, i − d} if that one is, else
//!   the attempt fails. Desorption picks site j uniformly; if j is the *origin* of a dimer (the
//!   site its adsorption picked), the dimer leaves with probability P_des. In rates: every
//!   empty site with an empty neighbour adsorbs at rate 1, every dimer leaves at rate P_des.
//! - `text` (the thesis's algorithm paragraph read to the letter): adsorption picks site i and
//!   direction ±1 uniformly and places a dimer iff both sites are empty; desorption picks site
//!   j uniformly and, if j is covered, its dimer leaves with probability P_des. In rates: every
//!   empty pair adsorbs at rate 1, every dimer leaves at rate 2·P_des.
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
//! Exact oracles: jamming at P_des = 0 ([`jamming_coverage`]): `text` 1 − e^(−2) (Flory),
//! `thesis` 2 − √(2πe)·[erf(√2) − erf(1/√2)] = 0.876681 (a ring of L sites differs from either
//! by less than 10^−8 from L = 20 on, the difference falling like 2^L/L!); equilibrium at constant P_des ([`equilibrium_coverage`]), `text` only
//! (detailed balance, dimer activity z = 1/(2·P_des)): θ_eq = 1 − (1 + 2/P_des)^(−1/2). The
//! `thesis` convention breaks detailed balance and has no closed-form θ_eq.

mod convention;
pub mod fast;
pub mod lattice;
pub mod literal;
pub mod protocol;
mod recorder;
pub mod stream;

pub use convention::Convention;
pub use fast::Fast;
pub use literal::Literal;
pub use protocol::{Protocol, Schedule, parse_protocol};
pub use recorder::{LEVELS, Recorder, Series, level, level_dimers};
pub use stream::{Draws, Stream2, StreamVersion};

use super::contract::{
    Footprint, Model, ModelError, Observable, Progress, SampleSink, WholeRealization,
};
use proto::LogBins;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Parameters of reversible random sequential adsorption of dimers at one point
/// (docs/rsa.md#parameters). `Default` is the thesis's chapter-9 ensemble at constant
/// P_des = 0.01.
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
    /// `const` and `linear`. Default 0.88 (just above the jamming coverage, 0.8767 in the
    /// `thesis` convention, 0.8647 in `text`).
    pub theta_start: f64,
    /// The rules of the elementary step ([`Convention`]). Default `thesis`; a plan written
    /// before the field existed reads as `text`, the only rules there were then.
    #[serde(default = "Convention::before_conventions")]
    pub convention: Convention,
    /// The version of the `fast` algorithm's random stream ([`stream`]). Default 2; a plan
    /// written before versions existed reads as 1, the only stream there was then. `literal`
    /// has one stream and ignores it.
    #[serde(default = "StreamVersion::before_versions")]
    pub stream: StreamVersion,
}

impl Default for RsaParams {
    fn default() -> Self {
        Self {
            lattice: 100_000,
            protocol: "const:0.01".parse().expect("a valid protocol"),
            algorithm: Algorithm::Fast,
            theta_start: 0.88,
            convention: Convention::Thesis,
            stream: StreamVersion::default(),
        }
    }
}

impl RsaParams {
    /// The bytes the seed derivation hashes: the postcard encoding of the fields, except that
    /// the `text` convention leaves its field out, so a `text` point keeps the seeds (and the
    /// sample digests) it had before conventions existed, and the stream version is hashed
    /// only where it matters and differs from 1 (`fast`, version 2), so every point that
    /// existed before versions keeps its seeds.
    pub fn seed_bytes(&self) -> Vec<u8> {
        let legacy = (
            self.lattice,
            &self.protocol,
            self.algorithm,
            self.theta_start,
        );
        let mut bytes = postcard::to_allocvec(&legacy).expect("parameters always serialise");
        if self.convention != Convention::Text {
            bytes.extend(postcard::to_allocvec(&self.convention).expect("a name serialises"));
        }
        if self.effective_stream() != StreamVersion::V1 {
            bytes.extend(postcard::to_allocvec(&self.stream).expect("a number serialises"));
        }
        bytes
    }

    /// The stream version the point's lattices draw from: `stream` for `fast`, 1 for
    /// `literal` (which has one stream).
    pub fn effective_stream(&self) -> StreamVersion {
        match self.algorithm {
            Algorithm::Fast => self.stream,
            Algorithm::Literal => StreamVersion::V1,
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

/// Largest lattice the indexes hold (sites are `u32`).
pub const MAX_LATTICE: u64 = (u32::MAX - 1) as u64;

/// Largest number of attempts of a run (t_max·L).
pub const MAX_ATTEMPTS: f64 = 4.0e18;

/// Jamming coverage of irreversible dimer RSA (P_des = 0) on an infinite lattice: `text`
/// 1 − e^(−2) (Flory); `thesis` 2 − √(2πe)·[erf(√2) − erf(1/√2)] = 0.8766813 (the gap
/// recursion of [`jamming_empty_sites`] solved by its generating function).
pub fn jamming_coverage(convention: Convention) -> f64 {
    match convention {
        Convention::Text => 1.0 - (-2.0f64).exp(),
        Convention::Thesis => {
            let e = std::f64::consts::E;
            2.0 - (2.0 * std::f64::consts::PI * e).sqrt()
                * (erf(std::f64::consts::SQRT_2) - erf(std::f64::consts::FRAC_1_SQRT_2))
        }
    }
}

/// Expected numbers E_0..=E_n of sites left empty when a gap of k sites between two occupied
/// sites (or lattice ends) jams at P_des = 0. A dimer lands on the pair {j, j+1} of the gap
/// with probability 1/(k − 1) (`text`), or, for `thesis`, 1/k per interior pair and 3/(2k) per
/// end pair (an end site can only go inwards), which gives
/// `text`: (k − 1)·E_k = 2·Σ_{j ≤ k−2} E_j, `thesis`: k·E_k = 2·Σ_{j ≤ k−2} E_j + E_{k−2},
/// with E_0 = 0, E_1 = 1. On a ring of L sites the first dimer leaves one such gap of L − 2
/// sites, so the exact mean jamming coverage of the ring is 1 − E_{L−2}/L.
pub fn jamming_empty_sites(convention: Convention, n: usize) -> Vec<f64> {
    let mut e = vec![0.0; n + 1];
    if n >= 1 {
        e[1] = 1.0;
    }
    // running Σ_{j ≤ k−2} E_j
    let mut below = 0.0;
    for k in 2..=n {
        below += e[k - 2];
        e[k] = match convention {
            Convention::Text => 2.0 * below / (k - 1) as f64,
            Convention::Thesis => (2.0 * below + e[k - 2]) / k as f64,
        };
    }
    e
}

/// The error function, by its Maclaurin series (|x| ≤ 2 here: relative error below 10^−15).
fn erf(x: f64) -> f64 {
    let (mut term, mut sum) = (x, x);
    for k in 1..60 {
        term *= -x * x / k as f64;
        let add = term / (2 * k + 1) as f64;
        sum += add;
        if add.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    sum * 2.0 / std::f64::consts::PI.sqrt()
}

/// Equilibrium coverage at constant P_des > 0 where it is known exactly: for `text`,
/// 1 − (1 + 2/P_des)^(−1/2) (detailed balance, dimer activity z = 1/(2·P_des), the 1D
/// hard-dimer gas); `None` for `thesis` (no detailed balance, no closed form).
pub fn equilibrium_coverage(convention: Convention, p_des: f64) -> Option<f64> {
    match convention {
        Convention::Text => Some(1.0 - (1.0 + 2.0 / p_des).powf(-0.5)),
        Convention::Thesis => None,
    }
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
            unit: "1",
            long_name: "coverage theta(t) = 2 dimers / L",
            edges: bins.edges(),
        },
        Observable {
            name: "t_theta",
            axis_name: "theta",
            axis: (0..LEVELS).map(level).collect(),
            quantum: 1.0 / l,
            offset: 0.0,
            relaxes: false,
            unit: "attempts per site",
            long_name: "first-passage time t_theta of the coverage level theta",
            edges: Vec::new(),
        },
    ]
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
            let mut lattice = Literal::new(l, p.convention, schedule);
            lattice.advance(rng, until, &mut rec);
            lattice.dimer_count()
        }
        Algorithm::Fast => {
            let mut lattice = Fast::new(l, p.convention, schedule);
            match p.stream {
                StreamVersion::V1 => lattice.advance(rng, until, &mut rec),
                StreamVersion::V2 => lattice.advance(&mut Stream2::new(rng), until, &mut rec),
            }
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

    /// A lattice holds its sites and, for the fast algorithm, per-site rate tables and the
    /// open-site sets (measured: 30 bytes per site at L = 10⁷ and 2·10⁷; estimated at 40),
    /// and the recorder 16 bytes per time bin (estimated at 64).
    fn footprint(p: &RsaParams, bins: Option<&LogBins>) -> Footprint {
        let time_bins = bins.map_or(0, |b| u64::from(b.count));
        Footprint {
            realization_bytes: p
                .lattice
                .saturating_mul(40)
                .saturating_add(time_bins.saturating_mul(64)),
            bins: time_bins.saturating_add(LEVELS as u64),
            size: format!("a lattice of {} sites (40 bytes each)", p.lattice),
        }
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

    fn key_bytes(p: &RsaParams) -> Vec<u8> {
        p.seed_bytes()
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
            convention: Convention::Thesis,
            stream: StreamVersion::default(),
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
        for convention in Convention::ALL {
            for l in [3usize, 4, 5, 7, 12] {
                let mut rng = proto::seed::realization_rng(5, l as u64, 0);
                let schedule = Schedule::new(Protocol::Constant { p: 0.3 }, l as u64, 0.0);
                let mut f = Fast::new(l, convention, schedule);
                let mut rec = Recorder::none();
                for step in 1..2000u64 {
                    f.advance(&mut rng, step * 3, &mut rec);
                    f.lattice()
                        .check()
                        .unwrap_or_else(|e| panic!("{convention}, L = {l}: {e}"));
                }
            }
        }
    }

    #[test]
    fn indexes_stay_consistent_under_every_protocol() {
        // both conventions and stream versions, every protocol, from empty through jamming to
        // late times: the lattice's unchecked indexing checks every index here (unit tests)
        for convention in Convention::ALL {
            for text in [
                "const:0.05",
                "step:0.21..0.01/0.05@0.5",
                "linear:0.3..0.01@1+3",
                "density",
            ] {
                let l = 601usize;
                let protocol = parse_protocol(text).unwrap();
                for version in [StreamVersion::V1, StreamVersion::V2] {
                    let mut rng = proto::seed::realization_rng(11, l as u64, 0);
                    let mut s2 = Stream2::new(&rng);
                    let mut f = Fast::new(l, convention, Schedule::new(protocol, l as u64, 0.8));
                    let mut rec = Recorder::none();
                    for chunk in 1..=60u64 {
                        let until = chunk * chunk * l as u64 / 4;
                        match version {
                            StreamVersion::V1 => f.advance(&mut rng, until, &mut rec),
                            StreamVersion::V2 => f.advance(&mut s2, until, &mut rec),
                        }
                        f.lattice()
                            .check()
                            .unwrap_or_else(|e| panic!("{convention}, {text}: {e}"));
                    }
                    assert!(f.events() > 2_000, "{convention}, {text}: {}", f.events());
                }
            }
        }
    }

    #[test]
    fn literal_and_fast_share_states() {
        // sites 2, 3 empty, 6 empty between two dimers
        let sites = [
            Site::Left,
            Site::Right,
            Site::Empty,
            Site::Empty,
            Site::Left,
            Site::Right,
            Site::Empty,
        ];
        let schedule = || Schedule::new(Protocol::Constant { p: 0.1 }, 7, 0.0);
        // text: one empty pair {2, 3}; thesis: open sites 2 and 3 (6 has no empty neighbour)
        for (convention, places) in [(Convention::Text, 1), (Convention::Thesis, 2)] {
            let f = Fast::from_sites(&sites, convention, 0, schedule());
            assert_eq!(f.dimer_count(), 2);
            assert_eq!(f.lattice().adsorbing_count(), places, "{convention}");
            let l = Literal::from_sites(sites.to_vec(), convention, 0, schedule());
            assert_eq!(l.dimer_count(), 2);
        }
    }

    #[test]
    fn jamming_coverages_are_the_recursions_limits() {
        // the gap recursion's ring value 1 − E_{L−2}/L against the closed forms
        for convention in Convention::ALL {
            let e = jamming_empty_sites(convention, 998);
            let ring = 1.0 - e[998] / 1000.0;
            let exact = jamming_coverage(convention);
            assert!(
                (ring - exact).abs() < 1e-13,
                "{convention}: ring of 1000 sites {ring}, closed form {exact}"
            );
        }
        assert!((jamming_coverage(Convention::Text) - 0.864_665).abs() < 1e-6);
        assert!((jamming_coverage(Convention::Thesis) - 0.876_681_3).abs() < 1e-7);
        // small gaps by hand: a gap of 2 fills, one of 3 keeps one empty site
        let t = jamming_empty_sites(Convention::Thesis, 4);
        assert_eq!(t[2], 0.0);
        assert_eq!(t[3], 1.0);
        // thesis E_4: an end pair (3/8 each) leaves a gap of 2, which fills; the middle pair
        // (1/4) leaves two single sites: E_4 = (1/4)·2 = 0.5
        assert!((t[4] - 0.5).abs() < 1e-15, "{}", t[4]);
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
