//! The fractional two-state compaction model (docs/fractional.md#definition, thesis ch. 8).
//!
//! N non-interacting objects, each up (length a) or down (length b); the state is the number
//! N_d of down objects, so a Monte-Carlo step is O(1). Steps happen at the renewal epochs of a
//! Mittag-Leffler renewal process: the clock first advances by a waiting time τ ~ ML(α, ν), then
//! one object picked uniformly is set up with probability p_ud (if it was down) or down with
//! probability p_du (if it was up). With the step at the epoch, the number of steps by time t is
//! the fractional Poisson count n(t), and E[ρ(t)] = ρ_∞ − (ρ_∞ − ρ_0)·E_α(−(t/τ_r)^α) exactly.
//!
//! Rejection-free steps (point estimator): a step flips nothing with probability 1 − q(N_d),
//! where q = p_ud·N_d/N + p_du·(N − N_d)/N. The steps up to and including the next flip are a
//! Geometric(q) number of ML(α, ν) waits, whose sum is exactly ML(α, ν·q^(−1/α)) (geometric
//! stability of the Mittag-Leffler law). So the state path N_d(t), the only thing the point
//! estimator reads, is drawn flip by flip with one waiting time each, exact in distribution and
//! about 1/q ≈ 2 times faster. The thesis estimator averages over every step, null ones
//! included, and so draws every step. So does a switch point before t_w, where a wait that
//! straddles t_w must keep γ_1's parameters.
//!
//! Intensity switch (thesis §8.3): the parameters of a waiting time are those of the clock at
//! its start (the wait that straddles t_w is drawn with γ_1's α and ν); the flip at an epoch
//! uses the γ of the epoch's time (γ_2 once the epoch is past t_w).

use super::contract::{
    Footprint, Model, ModelError, Observable, Progress, SampleSink, WholeRealization,
};
use chain::Chain;
use memo::{Memo, memo};
pub use params::{Estimator, FractionalParams, Switch, THESIS_GAMMAS, alpha_of_gamma, nu};
use proto::LogBins;
use rand_chacha::ChaCha20Rng;
use std::cell::RefCell;
use std::rc::Rc;
use stream::StepStream;
pub use stream::StreamVersion;

mod chain;
mod memo;
mod params;
pub mod stream;

/// The fractional model on the seam. A realization is short (milliseconds), so one
/// [`Model::advance`] runs it whole.
pub struct Fractional;

impl Model for Fractional {
    const NAME: &'static str = "fractional";
    type Params = FractionalParams;
    type State = WholeRealization;

    fn validate(p: &FractionalParams, bins: Option<&LogBins>) -> Result<(), String> {
        if p.objects == 0 || p.objects > 1 << 30 {
            return Err(format!(
                "objects N = {} is outside the allowed range 1..=2^30",
                p.objects
            ));
        }
        if !(p.ratio > 0.0 && p.ratio < 1.0) {
            return Err(format!("ratio a/b = {} is outside (0, 1)", p.ratio));
        }
        if !(p.omega > 0.0 && p.omega.is_finite()) {
            return Err(format!("omega = {} is not a finite number > 0", p.omega));
        }
        if !(p.gamma > 0.0 && p.gamma.is_finite()) {
            return Err(format!("gamma = {} is not a finite number > 0", p.gamma));
        }
        if bins.is_none() {
            return Err("the fractional model needs time bins".into());
        }
        // each regime's waiting-time scale ν = (N·ω)^(−1/α) must be a number: a small γ (α =
        // γ/(1+γ) → 0) with N·ω < 1 overflows it
        let gammas = std::iter::once(p.gamma)
            .chain(p.switch.iter().flat_map(|s| [s.gamma_from, s.gamma_to]));
        for gamma in gammas {
            if !(gamma > 0.0 && gamma.is_finite()) {
                return Err(format!("gamma = {gamma} is not a finite number > 0"));
            }
            let alpha = params::alpha_of_gamma(gamma);
            let nu = params::nu(p.objects, p.omega, alpha);
            if !(nu > 0.0 && nu.is_finite()) {
                return Err(format!(
                    "gamma = {gamma} (α = {alpha:.4}) with N·ω = {} gives a waiting-time scale \
                     ν = (N·ω)^(−1/α) = {nu:e}, not a usable number: raise gamma, or N·ω \
                     (--objects, --omega) towards 1",
                    f64::from(p.objects) * p.omega
                ));
            }
        }
        Ok(())
    }

    /// A realization keeps a few values per bin (measured: 16 bytes per bin at 2–4·10⁶
    /// bins; estimated at 64) and nothing per object (N_d is a count).
    fn footprint(_p: &FractionalParams, bins: Option<&LogBins>) -> Footprint {
        let bins = bins.map_or(0, |b| u64::from(b.count));
        Footprint {
            realization_bytes: bins.saturating_mul(64),
            bins,
            size: format!("{bins} time bins (64 bytes each)"),
        }
    }

    fn observables(p: &FractionalParams, bins: Option<&LogBins>) -> Vec<Observable> {
        observables(p, bins.expect("validated: fractional points have bins"))
    }

    fn start(
        _p: &FractionalParams,
        _bins: Option<&LogBins>,
        rng: ChaCha20Rng,
    ) -> Result<WholeRealization, ModelError> {
        Ok(WholeRealization::new(rng))
    }

    fn advance(
        p: &FractionalParams,
        bins: Option<&LogBins>,
        state: &mut WholeRealization,
        _budget: u64,
        sink: &mut dyn SampleSink,
    ) -> Result<Progress, ModelError> {
        state.run_once(bins, |bins, rng| run(p, bins, rng, sink))
    }

    /// The parameters as before stream versions existed, then the version unless it is 1: a
    /// point of version 1 keeps the seed key it always had.
    fn key_bytes(p: &FractionalParams) -> Vec<u8> {
        let legacy = (p.objects, p.ratio, p.omega, p.gamma, p.switch, p.estimator);
        let mut bytes = postcard::to_allocvec(&legacy).expect("parameters always serialise");
        if p.stream != StreamVersion::V1 {
            bytes.push(p.stream.number());
        }
        bytes
    }

    fn exact_mean(p: &FractionalParams, observable: usize, t: f64) -> Option<f64> {
        (observable == 0 && p.switch.is_none() && p.estimator == Estimator::Point)
            .then(|| exact_mean_density(p, t, crate::numerics::mittag_leffler::ml_neg))
    }
}

/// Fixed-point scale of the thesis estimator: a bin's mean N_d is sent as round(mean · 2^24).
pub const THESIS_SCALE: f64 = 16_777_216.0;

/// Relaxation time τ_r = ω^(−1/α) of the ensemble mean.
pub fn relaxation_time(omega: f64, alpha: f64) -> f64 {
    omega.powf(-1.0 / alpha)
}

/// Initial density ρ_0 = ρ_u = a/b (all objects up).
pub fn initial_density(p: &FractionalParams) -> f64 {
    p.ratio
}

/// Stationary density ρ_∞ = (ρ_d + ρ_u·γ)/(1 + γ) at intensity γ (eq. 8.1.29).
pub fn stationary_density(ratio: f64, gamma: f64) -> f64 {
    (1.0 + ratio * gamma) / (1.0 + gamma)
}

/// The exact ensemble mean E[ρ(t)] for a point without a switch, given the Mittag-Leffler
/// function `ml(α, x) = E_α(−x)`.
pub fn exact_mean_density(p: &FractionalParams, t: f64, ml: impl Fn(f64, f64) -> f64) -> f64 {
    let alpha = alpha_of_gamma(p.gamma);
    let rho_inf = stationary_density(p.ratio, p.gamma);
    let rho_0 = initial_density(p);
    let x = (t / relaxation_time(p.omega, alpha)).powf(alpha);
    rho_inf - (rho_inf - rho_0) * ml(alpha, x)
}

/// The latest time in [`lo`, `hi`] at which the exact mean densities of the thesis's model at
/// intensities `gamma_a` and `gamma_b` cross (they reach the same ρ: the start of the thesis's
/// figure 8.3.2 memory runs), to machine precision: a scan of 200 log-spaced points, then
/// bisection in ln t. `None` if they do not cross there.
pub fn exact_crossing_time(gamma_a: f64, gamma_b: f64, lo: f64, hi: f64) -> Option<f64> {
    let ml = crate::numerics::mittag_leffler::ml_neg;
    let d = |t: f64| {
        exact_mean_density(&FractionalParams::thesis(gamma_a), t, ml)
            - exact_mean_density(&FractionalParams::thesis(gamma_b), t, ml)
    };
    let grid: Vec<f64> = (0..=200)
        .map(|i| lo * (hi / lo).powf(f64::from(i) / 200.0))
        .collect();
    let k = (0..200)
        .rev()
        .find(|&i| d(grid[i]) * d(grid[i + 1]) < 0.0)?;
    let (mut a, mut b) = (grid[k].ln(), grid[k + 1].ln());
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if d(a.exp()) * d(m.exp()) <= 0.0 {
            b = m
        } else {
            a = m
        }
    }
    Some((0.5 * (a + b)).exp())
}

/// The one observable, `density`, on the point's time bins.
pub fn observables(p: &FractionalParams, bins: &LogBins) -> Vec<Observable> {
    let per_down = (1.0 - p.ratio) / f64::from(p.objects);
    let quantum = match p.estimator {
        Estimator::Point => per_down,
        Estimator::Thesis => per_down / THESIS_SCALE,
    };
    vec![Observable {
        name: "density",
        axis_name: "t",
        axis: bins.centres(),
        quantum,
        offset: p.ratio,
        relaxes: true,
        unit: "1",
        long_name: "density rho(t) of the layer (a layer of down objects has 1)",
        edges: bins.edges(),
    }]
}

/// Runs `body` on a chain of `p` drawing from the stream version of `p`, which starts from the
/// realization's ChaCha20 stream `rng`.
fn with_chain<T>(p: &FractionalParams, rng: &mut ChaCha20Rng, body: impl ChainBody<T>) -> T {
    match p.stream {
        StreamVersion::V1 => body.run(Chain::new(p, rng)),
        StreamVersion::V2 => body.run(Chain::new(p, &mut stream::Stream2::new(rng))),
    }
}

/// What runs on a chain, whichever its stream version.
trait ChainBody<T> {
    fn run<S: StepStream>(self, chain: Chain<'_, S>) -> T;
}

/// Runs the chain alone (no binning) until the clock passes `t_end`; returns the number of
/// waiting times drawn (flips when `rejection_free`, Monte-Carlo steps otherwise). For kernel
/// benchmarks: the same kernel as [`run`].
pub fn steps_until(
    p: &FractionalParams,
    t_end: f64,
    rejection_free: bool,
    rng: &mut ChaCha20Rng,
) -> u64 {
    struct Until {
        t_end: f64,
        rejection_free: bool,
    }
    impl ChainBody<u64> for Until {
        fn run<S: StepStream>(self, mut chain: Chain<'_, S>) -> u64 {
            let mut steps = 0;
            while chain.t < self.t_end {
                if self.rejection_free {
                    chain.flip();
                } else {
                    chain.step();
                }
                steps += 1;
            }
            steps
        }
    }
    with_chain(
        p,
        rng,
        Until {
            t_end,
            rejection_free,
        },
    )
}

/// The centres and edges of a set of bins.
struct Grid {
    centres: Vec<f64>,
    edges: Vec<f64>,
}

thread_local! {
    /// The bins of the latest realization and their grid: a unit runs its realizations one
    /// after another over the same bins, whose centres and edges (two `powf` each) are then
    /// computed once instead of once per realization.
    static GRID: Memo<LogBins, Grid> = const { RefCell::new(None) };
}

/// The grid of `bins`, from [`GRID`] when it holds the same bins.
fn grid(bins: &LogBins) -> Rc<Grid> {
    memo(&GRID, bins, || Grid {
        centres: bins.centres(),
        edges: bins.edges(),
    })
}

/// Runs one realization over `bins`, writing the `density` series (quanta of N_d for `point`,
/// of N_d/2^24 for `thesis`).
pub fn run(
    p: &FractionalParams,
    bins: &LogBins,
    rng: &mut ChaCha20Rng,
    sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    if p.objects == 0 || !(p.gamma > 0.0) || !(p.omega > 0.0) {
        return Err(ModelError::InvalidParameters(format!("{p:?}")));
    }
    struct Series<'b> {
        p: &'b FractionalParams,
        bins: &'b LogBins,
    }
    impl ChainBody<Vec<i64>> for Series<'_> {
        fn run<S: StepStream>(self, mut chain: Chain<'_, S>) -> Vec<i64> {
            let (p, bins) = (self.p, self.bins);
            let m = bins.count as usize;
            let mut values = Vec::with_capacity(m);
            let grid = grid(bins);
            match p.estimator {
                Estimator::Point => {
                    let centres = &grid.centres;
                    let mut next = 0;
                    while next < m {
                        // The state just before the step about to happen holds on [t, t + τ).
                        let state = chain.down;
                        chain.flip();
                        while next < m && centres[next] < chain.t {
                            values.push(i64::from(state));
                            next += 1;
                        }
                    }
                }
                Estimator::Thesis => {
                    let edges = &grid.edges;
                    let mut last = 0i64; // ρ_0 ↔ N_d = 0
                    let (mut sum, mut count) = (0u64, 0u64);
                    let mut bin = 0usize;
                    // events before the first edge do not enter any bin
                    loop {
                        chain.step();
                        while bin < m && chain.t >= edges[bin + 1] {
                            if count > 0 {
                                last = ((sum as f64 / count as f64) * THESIS_SCALE).round() as i64;
                            }
                            values.push(last);
                            sum = 0;
                            count = 0;
                            bin += 1;
                        }
                        if bin >= m {
                            break;
                        }
                        if chain.t >= edges[bin] {
                            sum += u64::from(chain.down);
                            count += 1;
                        }
                    }
                }
            }
            values
        }
    }
    let values = with_chain(p, rng, Series { p, bins });
    sink.series(0, &values);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::SeriesVec;

    fn params(gamma: f64, estimator: Estimator) -> FractionalParams {
        FractionalParams {
            estimator,
            ..FractionalParams::thesis(gamma)
        }
    }

    #[test]
    fn starts_all_up_and_stays_within_zero_and_n() {
        let bins = LogBins {
            t_min: 1.0,
            t_max: 1e6,
            count: 50,
        };
        for (est, stream) in [Estimator::Point, Estimator::Thesis]
            .into_iter()
            .flat_map(|e| [(e, StreamVersion::V1), (e, StreamVersion::V2)])
        {
            let p = FractionalParams {
                stream,
                ..params(1.5, est)
            };
            let top = if est == Estimator::Point {
                100
            } else {
                100 * THESIS_SCALE as i64
            };
            // one realization may stall (a heavy-tailed wait); the mean of 20 at t = 1e6 is
            // near ρ_∞ (N_d ≈ 60 of 100)
            let mut last = 0;
            for r in 0..20 {
                let mut rng = proto::seed::realization_rng(1, 2, r);
                let mut s = SeriesVec::default();
                run(&p, &bins, &mut rng, &mut s).unwrap();
                let v = &s.0[0].1;
                assert_eq!(v.len(), 50);
                assert!(v.iter().all(|&q| (0..=top).contains(&q)), "{v:?}");
                last += v[49];
            }
            assert!(
                last / 20 > top / 4,
                "{est:?}, {stream:?}: density did not rise"
            );
        }
    }

    #[test]
    fn a_plan_from_before_stream_versions_reads_as_version_1_with_its_old_key() {
        let mut old = serde_json::to_value(FractionalParams::thesis(1.0)).unwrap();
        old.as_object_mut().unwrap().remove("stream");
        let read: FractionalParams = serde_json::from_value(old).unwrap();
        assert_eq!(read.stream, StreamVersion::V1);
        // the key hashes the fields a plan had then, and version 2's also its number
        let v1 = Fractional::key_bytes(&read);
        let legacy = (
            read.objects,
            read.ratio,
            read.omega,
            read.gamma,
            read.switch,
            read.estimator,
        );
        assert_eq!(v1, postcard::to_allocvec(&legacy).unwrap());
        let v2 = Fractional::key_bytes(&FractionalParams::thesis(1.0));
        assert_eq!(v2[..v1.len()], v1[..]);
        assert_eq!(v2[v1.len()..], [2]);
    }

    #[test]
    fn alpha_and_scales_follow_the_thesis() {
        assert!((alpha_of_gamma(3.0 / 7.0) - 0.3).abs() < 1e-15);
        assert!((alpha_of_gamma(1.5) - 0.6).abs() < 1e-15);
        assert!((nu(100, 1e-2, 0.4) - 1.0).abs() < 1e-15);
        assert!((relaxation_time(1e-2, 0.5) - 1e4).abs() < 1e-9);
        assert!((stationary_density(1.0 / 3.0, 1.0) - 2.0 / 3.0).abs() < 1e-15);
    }
}
