//! Weighted least-squares fits of the relaxation laws (docs/analyses.md#relaxation-law-fits), on
//! synthetic ensemble curves with known parameters and Gaussian noise of known σ (fixed seeds).
//!
//! The synthetic Mittag-Leffler curves are generated with the reference `mittagleffler` crate
//! (a dev-dependency); the fits go through `worker::numerics::fit::fit`, i.e. through
//! `ml_neg`, and span x = (t/τ)^α up to ~10³, so the Mittag-Leffler tests need an `ml_neg`
//! accurate on the whole negative axis.

use mittagleffler::MittagLeffler;
use rand_chacha::ChaCha20Rng;
use worker::numerics::fit::{
    Curve, FitError, FitOptions, FitResult, Law, Param, evaluate, fit, fit_with_ml,
};
use worker::uniform::open01;

/// Seed key of this test file's streams.
const KEY: u64 = 0xF17;

/// E_α(−x) from the reference crate.
fn reference_ml(alpha: f64, x: f64) -> f64 {
    if x == 0.0 {
        return 1.0;
    }
    (-x).mittag_leffler(alpha, 1.0)
        .map(|c| c.re)
        .unwrap_or(f64::NAN)
}

/// The fit under test.
fn fit_law(law: Law, curve: &Curve, options: &FitOptions) -> Result<FitResult, FitError> {
    fit(law, curve, options)
}

/// A standard normal variate (Box–Muller).
fn gauss(rng: &mut ChaCha20Rng) -> f64 {
    let u = open01(rng);
    let v = open01(rng);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// n log-spaced times from t0 to t1.
fn log_times(t0: f64, t1: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| t0 * (t1 / t0).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// True law values (Mittag-Leffler from the reference crate) plus noise σ.
struct Synthetic {
    t: Vec<f64>,
    y: Vec<f64>,
    sigma: Vec<f64>,
}

impl Synthetic {
    fn new(law: Law, q: [f64; 4], t: Vec<f64>, sigma: f64, seed: u64, index: u64) -> Self {
        let mut rng = proto::seed::realization_rng(seed, KEY, index);
        let y = t
            .iter()
            .map(|&t| truth(law, &q, t) + sigma * gauss(&mut rng))
            .collect();
        let sigma = vec![sigma; t.len()];
        Self { t, y, sigma }
    }

    fn curve(&self) -> Curve<'_> {
        Curve {
            t: &self.t,
            y: &self.y,
            sigma: &self.sigma,
        }
    }
}

fn truth(law: Law, q: &[f64; 4], t: f64) -> f64 {
    match law {
        Law::MittagLeffler => q[0] - q[1] * reference_ml(q[3], (t / q[2]).powf(q[3])),
        _ => evaluate(law, q, t),
    }
}

/// (fitted − true) / stderr for every parameter. A parameter held on a bound has no standard
/// error: its pull is 0 when the truth is that bound, NaN (failing every bound) otherwise.
fn pulls(r: &FitResult, q: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|j| {
        let p = &r.params[j];
        match p.at_bound {
            Some(b) if b == q[j] => 0.0,
            Some(_) => f64::NAN,
            None => (p.value - q[j]) / p.stderr,
        }
    })
}

fn describe(r: &FitResult) -> String {
    let ps: Vec<String> = r
        .params
        .iter()
        .map(|p| {
            let flag = if p.determined { "" } else { " (undetermined)" };
            format!("{} = {:.6e} ± {:.2e}{flag}", p.name, p.value, p.stderr)
        })
        .collect();
    format!(
        "{:?}: {}; chi2/dof = {:.3}, converged {}, {} iterations, notes {:?}",
        r.law,
        ps.join(", "),
        r.chi2_per_dof,
        r.converged,
        r.iterations,
        r.notes
    )
}

/// Fits `n` noisy curves of `law` (200 points log-spaced over 1…10⁷, σ = 10⁻³) and returns
/// the fraction of 1σ intervals that cover the truth, per parameter, after checking that each
/// fit converged and is determined and that the mean χ²/dof is 1.
fn coverage(law: Law, n: usize, make_q: impl Fn(usize) -> [f64; 4], seed: u64) -> [f64; 4] {
    let t = log_times(1.0, 1e7, 200);
    let mut covered = [0usize; 4];
    let mut pull2 = [0.0f64; 4];
    let mut chi2_sum = 0.0;
    for k in 0..n {
        let q = make_q(k);
        let data = Synthetic::new(law, q, t.clone(), 1e-3, seed, k as u64);
        let r = fit_law(law, &data.curve(), &FitOptions::default()).expect("fit");
        assert!(
            r.converged && r.determined,
            "curve {k}, truth {q:?}: {}",
            describe(&r)
        );
        let pull = pulls(&r, &q);
        for j in 0..4 {
            assert!(
                pull[j].abs() < 6.0,
                "curve {k}, truth {q:?}: pulls {pull:?}; {}",
                describe(&r)
            );
            pull2[j] += pull[j] * pull[j];
            if pull[j].abs() <= 1.0 {
                covered[j] += 1;
            }
        }
        chi2_sum += r.chi2_per_dof;
    }
    let mean_chi2 = chi2_sum / n as f64;
    let rms = pull2.map(|s| (s / n as f64).sqrt());
    println!("{law:?}: rms pulls {rms:.3?}, mean chi2/dof {mean_chi2:.4}");
    // the mean of n χ²/dof values has standard deviation √(2/(196 n)) ≈ 0.007 for n = 200
    assert!(
        (mean_chi2 - 1.0).abs() < 0.03,
        "{law:?}: mean chi2/dof = {mean_chi2} over {n} curves"
    );
    covered.map(|c| c as f64 / n as f64)
}

/// (a) 400 Mittag-Leffler curves, ρ∞ = 0.8, Δρ = 0.3, τ = 10³, α from 0.5 to 0.7, 200 points
/// log-spaced over 1…10⁷, σ = 10⁻³: the unscaled 1σ intervals cover the truth in
/// 68 ± 5 % of the curves, for every parameter. (With n curves the coverage of a correct
/// interval scatters by √(0.68·0.32/n): 2.3 % for n = 400, so ± 5 % is a 2σ band; with the
/// 200 curves of the issue it would be 1.5σ and a correct fit would fail one seed in four.)
#[test]
fn mittag_leffler_intervals_cover_the_truth() {
    let n = 400;
    let q = |k: usize| [0.8, 0.3, 1e3, 0.5 + 0.2 * k as f64 / (n - 1) as f64];
    let cov = coverage(Law::MittagLeffler, n, q, 2024);
    println!(
        "Mittag-Leffler coverage of 1σ intervals over {n} curves: rho_inf {:.3}, delta_rho {:.3}, tau {:.3}, alpha {:.3}",
        cov[0], cov[1], cov[2], cov[3]
    );
    for (name, c) in ["rho_inf", "delta_rho", "tau", "alpha"].iter().zip(cov) {
        assert!(
            (c - 0.683).abs() <= 0.05,
            "{name}: coverage {c} (expected 0.683 ± 0.05)"
        );
    }
}

/// (a) KWW: the same design, 1000 curves (cheap: no Mittag-Leffler function) with α from 0.4
/// to 1.2 and τ = 10³; the coverage scatters by 1.5 %.
#[test]
fn kww_intervals_cover_the_truth() {
    let n = 1000;
    let q = |k: usize| [0.8, 0.3, 1e3, 0.4 + 0.8 * k as f64 / (n - 1) as f64];
    let cov = coverage(Law::Kww, n, q, 77);
    println!(
        "KWW coverage of 1σ intervals over {n} curves: rho_inf {:.3}, delta_rho {:.3}, tau {:.3}, alpha {:.3}",
        cov[0], cov[1], cov[2], cov[3]
    );
    for (name, c) in ["rho_inf", "delta_rho", "tau", "alpha"].iter().zip(cov) {
        assert!(
            (c - 0.683).abs() <= 0.05,
            "{name}: coverage {c} (expected 0.683 ± 0.05)"
        );
    }
}

/// (a) Inverse log law: known parameters are recovered within 4σ, χ²/dof ≈ 1.
#[test]
fn inverse_log_law_is_recovered() {
    let cases = [
        [0.85, 0.55, 0.5, 10.0],
        [0.80, 0.60, 0.2, 1.0],
        [0.90, 0.50, 2.0, 100.0],
    ];
    for (k, q) in cases.into_iter().enumerate() {
        let t = log_times(1.0, 1e7, 200);
        let data = Synthetic::new(Law::InverseLog, q, t, 1e-3, 5, k as u64);
        let r = fit_law(Law::InverseLog, &data.curve(), &FitOptions::default()).expect("fit");
        assert!(r.converged && r.determined, "truth {q:?}: {}", describe(&r));
        let pull = pulls(&r, &q);
        assert!(
            pull.iter().all(|p| p.abs() < 4.0),
            "truth {q:?}: pulls {pull:?}; {}",
            describe(&r)
        );
        assert!(
            (r.chi2_per_dof - 1.0).abs() < 0.4,
            "truth {q:?}: {}",
            describe(&r)
        );
    }
}

/// (b) A curve that stops at t ≪ τ has not relaxed: it is reported undetermined, not fitted
/// silently.
#[test]
fn curve_cut_long_before_tau_is_undetermined() {
    let q = [0.8, 0.3, 1e5, 0.6];
    for law in [Law::MittagLeffler, Law::Kww] {
        let data = Synthetic::new(law, q, log_times(1.0, 1e3, 100), 1e-3, 9, 0);
        let r = fit_law(law, &data.curve(), &FitOptions::default()).expect("fit runs");
        assert!(
            !r.determined,
            "cut at t = 1e3 ≪ tau = 1e5 but reported determined: {}",
            describe(&r)
        );
        println!("{}", describe(&r));
        let tau = r.param("tau").unwrap();
        assert!(
            !tau.determined && tau.reason.is_some(),
            "tau not flagged: {}",
            describe(&r)
        );
        assert!(!r.notes.is_empty());
    }
    // the inverse log law cut before its half change
    let q = [0.85, 0.55, 0.3, 1e4];
    let data = Synthetic::new(Law::InverseLog, q, log_times(1.0, 1e3, 100), 1e-3, 9, 1);
    let r = fit_law(Law::InverseLog, &data.curve(), &FitOptions::default()).expect("fit runs");
    println!("{}", describe(&r));
    assert!(
        !r.determined,
        "inverse log cut early reported determined: {}",
        describe(&r)
    );
}

/// (b) The same law, now followed well past τ, is determined: the flag is about the data.
#[test]
fn the_same_law_followed_past_tau_is_determined() {
    let q = [0.8, 0.3, 1e5, 0.6];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e9, 200), 1e-3, 9, 2);
    let r = fit_law(Law::MittagLeffler, &data.curve(), &FitOptions::default()).expect("fit");
    assert!(r.converged && r.determined, "{}", describe(&r));
}

/// (c) Start values from the data alone: converges for α from 0.3 to 1 and τ over six
/// decades, to within 4.5σ of the truth.
#[test]
fn start_values_from_the_data_alone() {
    let t = log_times(1.0, 1e8, 200);
    let mut index = 0;
    for &alpha in &[0.3, 0.5, 0.7, 0.9, 1.0] {
        for &tau in &[3.0, 1e2, 1e4, 1e6] {
            for law in [Law::MittagLeffler, Law::Kww] {
                index += 1;
                let q = [0.75, 0.25, tau, alpha];
                let data = Synthetic::new(law, q, t.clone(), 1e-3, 31, index);
                let r = fit_law(law, &data.curve(), &FitOptions::default()).expect("fit");
                assert!(r.converged && r.determined, "truth {q:?}: {}", describe(&r));
                let pull = pulls(&r, &q);
                assert!(
                    pull.iter().all(|p| p.abs() < 4.5),
                    "truth {q:?}: pulls {pull:?}; {}",
                    describe(&r)
                );
            }
        }
    }
}

/// Fits `law` with truth `q` to a synthetic curve (200 log-spaced times over 1…10⁷) spoiled by
/// `spoil(t)` outside the window of `options`: the fit of all points shows the spoiling
/// (χ²/dof > 3), the windowed fit keeps only the window's points and recovers `q` (|pulls| < 4).
/// Returns the windowed fit.
fn fit_in_window(
    law: Law,
    q: [f64; 4],
    seed: u64,
    spoil: impl Fn(f64) -> f64,
    options: &FitOptions,
) -> FitResult {
    let mut data = Synthetic::new(law, q, log_times(1.0, 1e7, 200), 1e-3, seed, 0);
    for (t, y) in data.t.iter().zip(data.y.iter_mut()) {
        *y += spoil(*t);
    }
    let all = fit_law(law, &data.curve(), &FitOptions::default()).expect("fit");
    let cut = fit_law(law, &data.curve(), options).expect("fit");
    let kept = data
        .t
        .iter()
        .filter(|&&t| t >= options.from && t <= options.to)
        .count();
    assert_eq!(cut.n_points, kept);
    assert_eq!(cut.dof, kept - 4);
    assert!(cut.t_range.0 >= options.from && cut.t_range.1 <= options.to);
    assert!(
        all.chi2_per_dof > 3.0,
        "spoiling not visible: {}",
        describe(&all)
    );
    assert!(cut.converged && cut.determined, "{}", describe(&cut));
    let pull = pulls(&cut, &q);
    assert!(
        pull.iter().all(|p| p.abs() < 4.0),
        "pulls {pull:?}; {}",
        describe(&cut)
    );
    cut
}

/// The fit window drops early points: a transient before `from` does not bias the fit.
#[test]
fn fit_window_drops_points_before_from() {
    let options = FitOptions {
        from: 10.0,
        ..FitOptions::default()
    };
    // a start-up transient that no law describes
    let transient = |t: f64| if t < 10.0 { 0.05 } else { 0.0 };
    fit_in_window(Law::Kww, [0.8, 0.3, 1e3, 0.6], 3, transient, &options);
}

/// The window's end: a late drift that no law describes (a slow second process after
/// t = 10⁵) spoils the full fit but not the one ending there; an end before the start is
/// refused.
#[test]
fn fit_window_drops_points_after_to() {
    let options = FitOptions {
        to: 1e5,
        ..FitOptions::default()
    };
    let creep = |t: f64| if t > 1e5 { 0.01 * (t / 1e5).ln() } else { 0.0 };
    fit_in_window(Law::MittagLeffler, [0.8, 0.3, 1e3, 0.6], 5, creep, &options);
    let data = Synthetic::new(
        Law::Kww,
        [0.8, 0.3, 1e3, 0.6],
        log_times(1.0, 1e7, 50),
        1e-3,
        5,
        0,
    );
    let empty = FitOptions {
        from: 10.0,
        to: 5.0,
        ..FitOptions::default()
    };
    assert!(matches!(
        fit_law(Law::Kww, &data.curve(), &empty),
        Err(FitError::InvalidOptions(_))
    ));
}

/// Goodness of fit: χ², dof, AIC are consistent, and AIC prefers the true law.
#[test]
fn chi2_dof_aic_and_law_comparison() {
    let q = [0.8, 0.3, 1e3, 0.5];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e7, 200), 1e-3, 4, 0);
    let ml = fit_law(Law::MittagLeffler, &data.curve(), &FitOptions::default()).expect("fit");
    let kww = fit_law(Law::Kww, &data.curve(), &FitOptions::default()).expect("fit");
    for r in [&ml, &kww] {
        assert_eq!(r.n_points, 200);
        assert_eq!(r.dof, 196);
        assert!((r.aic - r.chi2 - 8.0).abs() < 1e-9);
        assert!((r.chi2_per_dof - r.chi2 / 196.0).abs() < 1e-12);
        // χ² recomputed from the reported parameters
        let chi2: f64 = (0..200)
            .map(|i| ((data.y[i] - r.evaluate(data.t[i])) / data.sigma[i]).powi(2))
            .sum();
        assert!(
            (chi2 - r.chi2).abs() < 1e-6 * r.chi2.max(1.0),
            "{chi2} vs {}",
            r.chi2
        );
    }
    assert!((ml.chi2_per_dof - 1.0).abs() < 0.3, "{}", describe(&ml));
    assert!(
        kww.aic > ml.aic + 100.0,
        "ML {} vs KWW {}",
        describe(&ml),
        describe(&kww)
    );
}

/// The fit through `ml_neg` agrees with the same fit through the reference evaluator.
#[test]
fn ml_neg_fit_agrees_with_reference_evaluator() {
    let q = [0.8, 0.3, 1e3, 0.55];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e7, 200), 1e-3, 8, 0);
    let options = FitOptions::default();
    let ours = fit(Law::MittagLeffler, &data.curve(), &options).expect("fit");
    let reference =
        fit_with_ml(Law::MittagLeffler, &data.curve(), &options, &reference_ml).expect("fit");
    for j in 0..4 {
        let (a, b) = (&ours.params[j], &reference.params[j]);
        assert!(
            (a.value - b.value).abs() < 1e-3 * b.stderr,
            "{}: {} vs reference {}",
            a.name,
            a.value,
            b.value
        );
        assert!(
            (a.stderr / b.stderr - 1.0).abs() < 1e-3,
            "{}: stderr {} vs {}",
            a.name,
            a.stderr,
            b.stderr
        );
    }
}

/// Explicit start values are honoured, and bad input is a typed error.
#[test]
fn options_and_errors() {
    let q = [0.8, 0.3, 1e3, 0.8];
    let data = Synthetic::new(Law::Kww, q, log_times(1.0, 1e7, 50), 1e-3, 6, 0);
    let options = FitOptions {
        start: Some([0.7, 0.2, 10.0, 0.5]),
        ..FitOptions::default()
    };
    let r = fit_law(Law::Kww, &data.curve(), &options).expect("fit");
    assert!(r.converged && r.determined, "{}", describe(&r));

    let short = Curve {
        t: &data.t[..3],
        y: &data.y[..3],
        sigma: &data.sigma[..3],
    };
    assert!(matches!(
        fit_law(Law::Kww, &short, &FitOptions::default()),
        Err(FitError::TooFewPoints { n: 3, .. })
    ));
    let mismatched = Curve {
        t: &data.t,
        y: &data.y[..10],
        sigma: &data.sigma,
    };
    assert!(matches!(
        fit_law(Law::Kww, &mismatched, &FitOptions::default()),
        Err(FitError::LengthMismatch { .. })
    ));
    let mut sigma = data.sigma.clone();
    sigma[7] = 0.0;
    let zero_sigma = Curve {
        t: &data.t,
        y: &data.y,
        sigma: &sigma,
    };
    assert!(matches!(
        fit_law(Law::Kww, &zero_sigma, &FitOptions::default()),
        Err(FitError::InvalidPoint { index: 7, .. })
    ));
    let late = FitOptions {
        from: 1e8,
        ..FitOptions::default()
    };
    assert!(matches!(
        fit_law(Law::Kww, &data.curve(), &late),
        Err(FitError::TooFewPoints { n: 0, .. })
    ));
}

/// The result is serialisable (the CLI prints it with `--json`).
#[test]
fn result_is_serialize() {
    fn is_serialize<T: serde::Serialize>(_: &T) {}
    let q = [0.8, 0.3, 1e3, 0.8];
    let data = Synthetic::new(Law::Kww, q, log_times(1.0, 1e7, 50), 1e-3, 6, 1);
    let r = fit_law(Law::Kww, &data.curve(), &FitOptions::default()).expect("fit");
    is_serialize(&r);
}

/// Cost guard: one Mittag-Leffler fit of 200 points takes fewer than 80 000 evaluations of
/// E_α(−x) (≈ 10 ms at the ~150 ns of an accurate `ml_neg`).
#[test]
fn mittag_leffler_fit_cost() {
    let q = [0.8, 0.3, 1e3, 0.6];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e7, 200), 1e-3, 10, 0);
    let calls = std::cell::Cell::new(0usize);
    let counting = |alpha: f64, x: f64| {
        calls.set(calls.get() + 1);
        reference_ml(alpha, x)
    };
    let r = fit_with_ml(
        Law::MittagLeffler,
        &data.curve(),
        &FitOptions::default(),
        &counting,
    )
    .expect("fit");
    println!(
        "Mittag-Leffler fit: {} evaluations of E_alpha, {} iterations",
        calls.get(),
        r.iterations
    );
    assert!(r.converged && r.determined, "{}", describe(&r));
    assert!(calls.get() < 80_000, "{} evaluations", calls.get());
}

/// A tapping-like curve: one point per tap up to 1000 taps (linear grid), the first 10 taps
/// left out by the window, τ of tens of taps and α near 0.85 (the range of
/// docs/tapping.md#numbers-the-thesis-reports).
#[test]
fn tap_like_curve_on_a_linear_grid() {
    let t: Vec<f64> = (1..=1000).map(f64::from).collect();
    let options = FitOptions {
        from: 10.0,
        ..FitOptions::default()
    };
    for (k, q) in [
        [0.87, 0.5, 40.0, 0.85],
        [0.83, 0.45, 8.0, 0.95],
        [0.86, 0.5, 150.0, 0.75],
    ]
    .into_iter()
    .enumerate()
    {
        let data = Synthetic::new(Law::MittagLeffler, q, t.clone(), 2e-3, 12, k as u64);
        let r = fit_law(Law::MittagLeffler, &data.curve(), &options).expect("fit");
        assert_eq!(r.n_points, 991);
        assert!(r.converged && r.determined, "truth {q:?}: {}", describe(&r));
        let pull = pulls(&r, &q);
        assert!(
            pull.iter().all(|p| p.abs() < 4.0),
            "truth {q:?}: pulls {pull:?}; {}",
            describe(&r)
        );
    }
}

/// A parameter that ends on its bound is marked with the bound, has no covariance standard
/// error, and is held fixed in the covariance of the others (its row and column are zero).
#[test]
fn a_parameter_on_its_bound_is_marked_and_has_no_covariance_stderr() {
    // an exponential (α = 1, the upper bound of the Mittag-Leffler law) ...
    let q = [0.75, 0.25, 1e2, 1.0];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e5, 200), 1e-3, 41, 0);
    let r = fit_law(Law::MittagLeffler, &data.curve(), &FitOptions::default()).expect("fit");
    let alpha = r.param("alpha").unwrap();
    assert_eq!(alpha.at_bound, Some(1.0), "{}", describe(&r));
    assert!(alpha.stderr.is_nan());
    assert!(r.notes.iter().any(|n| n.contains("alpha at its bound 1")));
    let c = r.covariance.expect("covariance of the others");
    for k in 0..4 {
        assert_eq!(c[3][k], 0.0);
        assert_eq!(c[k][3], 0.0);
    }
    for p in r.params.iter().take(3) {
        assert!(p.at_bound.is_none() && p.stderr.is_finite() && p.stderr > 0.0);
    }
    // ... and a KWW curve steeper than the box allows (α = 2 > kww_alpha_max = 1.5)
    let q = [0.75, 0.25, 1e2, 2.0];
    let data = Synthetic::new(Law::Kww, q, log_times(1.0, 1e4, 200), 1e-3, 43, 0);
    let r = fit_law(Law::Kww, &data.curve(), &FitOptions::default()).expect("fit");
    let alpha = r.param("alpha").unwrap();
    assert_eq!(alpha.at_bound, Some(1.5), "{}", describe(&r));
    assert!(alpha.stderr.is_nan());
    // an interior fit marks nothing
    let q = [0.75, 0.25, 1e2, 0.6];
    let data = Synthetic::new(Law::MittagLeffler, q, log_times(1.0, 1e7, 200), 1e-3, 47, 0);
    let r = fit_law(Law::MittagLeffler, &data.curve(), &FitOptions::default()).expect("fit");
    assert!(
        r.params.iter().all(|p| p.at_bound.is_none()),
        "{}",
        describe(&r)
    );
}

/// A fixed parameter is held at its value: marked, without a standard error, out of the
/// degrees of freedom and the AIC. Fixed at its true value, the others are recovered within
/// their errors; fixed away from it, χ² rises and τ moves with α (the trade-off a χ² profile
/// shows); values outside a law's domain are refused.
#[test]
fn a_fixed_parameter_is_held_and_the_others_refit() {
    let q = [0.86, 0.06, 20.0, 0.9];
    let t: Vec<f64> = (1..=500).map(f64::from).collect();
    let data = Synthetic::new(Law::MittagLeffler, q, t, 2e-3, 53, 0);
    let free = fit_law(Law::MittagLeffler, &data.curve(), &FitOptions::default()).expect("fit");
    assert!(free.converged && free.determined, "{}", describe(&free));
    let fixed_at = |alpha: f64| {
        let options = FitOptions {
            fixed: [None, None, None, Some(alpha)],
            ..FitOptions::default()
        };
        fit_law(Law::MittagLeffler, &data.curve(), &options).expect("fit")
    };
    let r = fixed_at(0.9);
    assert!(r.converged, "{}", describe(&r));
    let alpha = r.param("alpha").unwrap();
    assert!(alpha.fixed && alpha.at_bound.is_none() && alpha.stderr.is_nan());
    assert_eq!(alpha.value, 0.9);
    assert!(r.notes.iter().any(|n| n.contains("alpha fixed at 0.9")));
    assert_eq!(r.dof, 500 - 3);
    assert!((r.aic - (r.chi2 + 6.0)).abs() < 1e-9);
    let c = r.covariance.expect("covariance of the others");
    assert!((0..4).all(|k| c[3][k] == 0.0 && c[k][3] == 0.0));
    let pull = pulls(&r, &q);
    assert!(
        pull[..3].iter().all(|p| p.abs() < 4.0),
        "pulls {pull:?}; {}",
        describe(&r)
    );
    // fixing cannot beat the free minimum (up to the solver's tolerance)
    assert!(r.chi2 >= free.chi2 - 1e-6, "{} vs {}", r.chi2, free.chi2);
    // α held low: the fit pays in χ² and τ moves by many of its standard errors
    let low = fixed_at(0.7);
    assert!(
        low.chi2 > free.chi2 + 25.0,
        "χ² {} vs free {}",
        low.chi2,
        free.chi2
    );
    fn tau(r: &FitResult) -> &Param {
        r.param("tau").unwrap()
    }
    let shift = (tau(&low).value - tau(&r).value).abs();
    assert!(
        shift > 5.0 * tau(&r).stderr,
        "τ {} at α 0.7, {} ± {} at 0.9",
        tau(&low).value,
        tau(&r).value,
        tau(&r).stderr
    );
    // fixing τ and α together leaves the linear pair
    let options = FitOptions {
        fixed: [None, None, Some(20.0), Some(0.9)],
        ..FitOptions::default()
    };
    let both = fit_law(Law::MittagLeffler, &data.curve(), &options).expect("fit");
    assert_eq!(both.dof, 500 - 2);
    assert!(both.params[2].fixed && both.params[3].fixed && both.params[2].value == 20.0);
    assert!((both.params[0].value - q[0]).abs() < 4.0 * both.params[0].stderr);
    // out of the domain
    for bad in [
        [None, None, None, Some(1.2)],
        [None, None, None, Some(0.0)],
        [None, None, Some(-1.0), None],
        [Some(f64::NAN), None, None, None],
    ] {
        let options = FitOptions {
            fixed: bad,
            ..FitOptions::default()
        };
        assert!(
            matches!(
                fit_law(Law::MittagLeffler, &data.curve(), &options),
                Err(FitError::InvalidOptions(_))
            ),
            "{bad:?} accepted"
        );
    }
}
