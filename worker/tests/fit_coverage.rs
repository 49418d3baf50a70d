//! Coverage of the fit intervals (`worker::numerics::intervals`,
//! docs/analyses.md#fit-uncertainties-and-statuses): on synthetic ensembles of eq. 4.1 with
//! noise like the tapping replicas', the 68 % and 95 % intervals must cover the true τ and α
//! about as often as they say, and the statuses must fire where they should.
//!
//! The noise is measured from a real run (type A, ξ = 0.5 %, 64 replicas × 500 taps,
//! `figures/tapping/table-4.2/a-0.5.csv.gz`): per replica and tap the global density departs
//! from the ensemble mean by sd ≈ 0.0045–0.006, with autocorrelation 0.90, 0.82, 0.74, 0.59 at
//! lags 1, 5, 10, 20 taps. Here: sd 0.005, of which 90 % of the variance an AR(1) process with
//! φ = 0.975 per tap and 10 % white (autocorrelation 0.88, 0.79, 0.70, 0.54 at those lags).
//! A replica: ρ(t) = ρ∞ − Δρ·E_α(−(t/τ)^α) + noise, ρ∞ = 0.881, Δρ = 0.11, taps 0 … T.
//!
//! The CI test runs a few configurations at 200 ensembles each; `cargo test --release -p
//! granular-worker --test fit_coverage -- --ignored --nocapture` prints the whole table
//! (8 and 32 replicas, α from 0.7 to 1, τ from 5 to 200 taps, windows from tap 10 and from
//! τ/2).

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::SeedableRng;
use worker::numerics::fit::{Curve, FitOptions, Law, fit};
use worker::numerics::intervals::{Group, Status, jackknife};
use worker::numerics::mittag_leffler::ml_neg;
use worker::uniform::open01;

fn gauss(rng: &mut ChaCha20Rng) -> f64 {
    let u = open01(rng);
    let v = open01(rng);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// One configuration of the synthetic ensembles.
#[derive(Clone, Copy, Debug)]
struct Case {
    replicas: usize,
    tau: f64,
    alpha: f64,
    /// First tap of the fit window.
    from: f64,
    /// Last tap (the run length).
    taps: usize,
}

/// Outcome counts of one case.
#[derive(Default, Debug)]
struct Tally {
    n: usize,
    determined: [usize; 2],
    at_bound: [usize; 2],
    undetermined: [usize; 2],
    /// Covered by the 68 % / 95 % interval, among the ensembles not undetermined, per
    /// parameter (τ, α).
    cover68: [usize; 2],
    cover95: [usize; 2],
    /// Ensembles not undetermined, per parameter.
    scored: [usize; 2],
    /// Why parameters were undetermined (the first words of the reason), with counts.
    reasons: std::collections::BTreeMap<String, usize>,
}

/// One ensemble's replica curves (taps 0..=taps).
fn ensemble(case: Case, rng: &mut ChaCha20Rng) -> Vec<Vec<f64>> {
    let (rho_inf, delta) = (0.881, 0.11);
    let (sd, phi, ar_share) = (0.005f64, 0.975f64, 0.9f64);
    let law: Vec<f64> = (0..=case.taps)
        .map(|t| rho_inf - delta * ml_neg(case.alpha, (t as f64 / case.tau).powf(case.alpha)))
        .collect();
    (0..case.replicas)
        .map(|_| {
            let mut a = gauss(rng) * sd * ar_share.sqrt();
            law.iter()
                .map(|&f| {
                    a = phi * a + (1.0 - phi * phi).sqrt() * sd * ar_share.sqrt() * gauss(rng);
                    f + a + sd * (1.0 - ar_share).sqrt() * gauss(rng)
                })
                .collect()
        })
        .collect()
}

/// Fits one ensemble as `granular fit` does a tapping run: the mean curve with its standard
/// errors over the replicas, intervals by the jackknife over the run file's 16 batches
/// (replica r in batch r mod 16).
fn score(case: Case, seed: u64, tally: &mut Tally) {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let reps = ensemble(case, &mut rng);
    let r = reps.len() as f64;
    let bins = case.taps + 1;
    let t: Vec<f64> = (0..bins).map(|k| k as f64).collect();
    let mean: Vec<f64> = (0..bins)
        .map(|k| reps.iter().map(|c| c[k]).sum::<f64>() / r)
        .collect();
    let sem: Vec<f64> = (0..bins)
        .map(|k| {
            let v = reps.iter().map(|c| (c[k] - mean[k]).powi(2)).sum::<f64>() / (r - 1.0);
            (v / r).sqrt()
        })
        .collect();
    let groups = 16.min(reps.len());
    let mut gm = vec![vec![0.0; bins]; groups];
    let mut gc = vec![vec![0.0; bins]; groups];
    for (i, c) in reps.iter().enumerate() {
        for k in 0..bins {
            gm[i % groups][k] += c[k];
            gc[i % groups][k] += 1.0;
        }
    }
    for (m, c) in gm.iter_mut().zip(&gc) {
        for k in 0..bins {
            m[k] /= c[k];
        }
    }
    let group: Vec<Group> = gm
        .iter()
        .zip(&gc)
        .map(|(m, c)| Group { mean: m, count: c })
        .collect();
    let curve = Curve {
        t: &t,
        y: &mean,
        sigma: &sem,
    };
    let options = FitOptions {
        from: case.from,
        ..FitOptions::default()
    };
    tally.n += 1;
    let Ok(full) = fit(Law::MittagLeffler, &curve, &options) else {
        tally.undetermined[0] += 1;
        tally.undetermined[1] += 1;
        return;
    };
    let iv = jackknife(Law::MittagLeffler, &curve, &group, &options, &full);
    for (j, (name, truth)) in [("tau", case.tau), ("alpha", case.alpha)]
        .iter()
        .enumerate()
    {
        let p = iv.params.iter().find(|p| p.name == *name).unwrap();
        match p.status {
            Status::Determined => tally.determined[j] += 1,
            Status::AtBound => tally.at_bound[j] += 1,
            Status::Undetermined => {
                tally.undetermined[j] += 1;
                let why: String = p
                    .reason
                    .clone()
                    .unwrap_or_default()
                    .chars()
                    .take(40)
                    .collect();
                *tally.reasons.entry(format!("{name}: {why}")).or_default() += 1;
            }
        }
        // every interval the jackknife made is scored, whatever its status (an undetermined
        // parameter's interval, clipped to the range, must cover too); those without one
        // (a failed fit, too few refits) are not
        if p.jackknife_se.is_none() {
            continue;
        }
        tally.scored[j] += 1;
        let inside = |[lo, hi]: [f64; 2]| lo <= *truth && *truth <= hi;
        tally.cover68[j] += usize::from(inside(p.interval_68));
        tally.cover95[j] += usize::from(inside(p.interval_95));
    }
}

fn run(case: Case, ensembles: usize, seed: u64) -> Tally {
    let mut tally = Tally::default();
    for e in 0..ensembles {
        score(case, seed * 1_000_003 + e as u64, &mut tally);
    }
    tally
}

fn row(case: Case, t: &Tally) -> String {
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "–".to_string()
        } else {
            format!("{:.0} %", 100.0 * a as f64 / b as f64)
        }
    };
    format!(
        "| {} | {} | {} | {} | {} | {} / {} / {} | {} | {} | {} / {} / {} | {} | {} |",
        case.replicas,
        case.tau,
        case.alpha,
        case.from,
        case.taps,
        t.determined[0],
        t.at_bound[0],
        t.undetermined[0],
        pct(t.cover68[0], t.scored[0]),
        pct(t.cover95[0], t.scored[0]),
        t.determined[1],
        t.at_bound[1],
        t.undetermined[1],
        pct(t.cover68[1], t.scored[1]),
        pct(t.cover95[1], t.scored[1]),
    )
}

const HEADER: &str = "| replicas | τ | α | from | taps | τ: det / bound / undet | τ 68 % | τ 95 % \
                      | α: det / bound / undet | α 68 % | α 95 % |\n|---|---|---|---|---|---|---|---|---|---|---|";

/// Coverage of a case, over the ensembles whose parameter is not undetermined: 68 % within
/// 60–76 % and 95 % within 90–98 % (the binomial spread at 200 ensembles is ±3.3 % and
/// ±1.5 %).
fn assert_covers(case: Case, t: &Tally, j: usize) {
    let s = t.scored[j] as f64;
    assert!(
        s >= 0.8 * t.n as f64,
        "{case:?}: only {s} of {} scored: {t:?}",
        t.n
    );
    let c68 = t.cover68[j] as f64 / s;
    let c95 = t.cover95[j] as f64 / s;
    assert!(
        (0.60..=0.76).contains(&c68) && (0.90..=0.98).contains(&c95),
        "{case:?}, parameter {j}: coverage 68 % → {c68:.3}, 95 % → {c95:.3}\n{HEADER}\n{}\n{:?}",
        row(case, t),
        t.reasons
    );
}

#[test]
fn intervals_cover_the_true_parameters_of_tapping_like_ensembles() {
    // 8 replicas (the thesis's ensembles), α < 1 and the window from tap 10
    let a = Case {
        replicas: 8,
        tau: 20.0,
        alpha: 0.85,
        from: 10.0,
        taps: 160,
    };
    let ta = run(a, 200, 1);
    eprintln!("{HEADER}\n{}", row(a, &ta));
    // 32 replicas (16 groups of 2), a faster relaxation
    let b = Case {
        replicas: 32,
        tau: 5.0,
        alpha: 0.7,
        from: 1.0,
        taps: 100,
    };
    let tb = run(b, 200, 2);
    eprintln!("{}", row(b, &tb));
    assert_covers(a, &ta, 0);
    assert_covers(a, &ta, 1);
    assert_covers(b, &tb, 0);
    assert_covers(b, &tb, 1);
}

#[test]
fn alpha_one_is_reported_on_its_bound_and_a_relaxation_beyond_the_window_undetermined() {
    // α = 1 (an exponential): about half the estimates sit on the bound, and those intervals
    // are one-sided and contain 1
    let c = Case {
        replicas: 8,
        tau: 10.0,
        alpha: 1.0,
        from: 1.0,
        taps: 80,
    };
    let t = run(c, 100, 3);
    eprintln!("{HEADER}\n{}", row(c, &t));
    assert!(
        t.at_bound[1] >= 20,
        "α = 1 on its bound only {} times: {t:?}",
        t.at_bound[1]
    );
    assert!(
        t.cover95[1] as f64 >= 0.9 * t.scored[1] as f64,
        "α = 1 covered {} of {}",
        t.cover95[1],
        t.scored[1]
    );
    // a run of 20 taps of a relaxation with τ = 2000 taps: τ cannot be measured
    let slow = Case {
        replicas: 8,
        tau: 2000.0,
        alpha: 0.8,
        from: 1.0,
        taps: 20,
    };
    let t = run(slow, 40, 4);
    eprintln!("{}", row(slow, &t));
    assert!(
        t.undetermined[0] as f64 >= 0.9 * t.n as f64,
        "τ = 2000 from 20 taps called determined: {t:?}"
    );
}

/// The whole coverage table (not in CI: about 10 min on 2 cores).
#[test]
#[ignore]
fn coverage_table() {
    println!("{HEADER}");
    let mut seed = 100;
    for replicas in [8, 32] {
        for alpha in [0.7, 0.85, 1.0] {
            for tau in [5.0, 20.0, 50.0, 200.0] {
                for from in [10.0, tau / 2.0] {
                    let case = Case {
                        replicas,
                        tau,
                        alpha,
                        from,
                        taps: (8.0 * tau).max(100.0) as usize,
                    };
                    seed += 1;
                    let t = run(case, 200, seed);
                    println!("{}", row(case, &t));
                }
            }
        }
    }
}
