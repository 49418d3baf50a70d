//! The Kozubowski–Rachev Mittag-Leffler sampler against the distribution function
//! `ml_cdf` (Kolmogorov–Smirnov at 10^6 samples), and its behaviour at the ends of the
//! uniforms' range.

use worker::numerics::mittag_leffler::ml_cdf;
use worker::numerics::waiting_time::MittagLefflerWaitingTime;

const N: usize = 1_000_000;

/// Kolmogorov–Smirnov statistic D·√n of `n` samples of ML(α, ν) against `ml_cdf`, with the
/// CDF evaluated at every order statistic.
fn ks_statistic(alpha: f64, nu: f64, seed: u64) -> f64 {
    let d = MittagLefflerWaitingTime::new(alpha, nu);
    let mut rng = proto::seed::realization_rng(seed, 0x5753, 0);
    let mut s: Vec<f64> = (0..N).map(|_| d.sample(&mut rng)).collect();
    s.sort_by(f64::total_cmp);
    let n = N as f64;
    let mut dmax = 0.0f64;
    for (i, &t) in s.iter().enumerate() {
        assert!(t.is_finite() && t >= 0.0, "sample {t}");
        let f = ml_cdf(alpha, nu, t);
        let lo = i as f64 / n;
        let hi = (i + 1) as f64 / n;
        dmax = dmax.max(hi - f).max(f - lo);
    }
    dmax * n.sqrt()
}

fn ks(alpha: f64) {
    let k = ks_statistic(alpha, 1.0, 1000 + (alpha * 1000.0) as u64);
    println!("alpha = {alpha}: D sqrt(n) = {k:.3}");
    // p = 0.001 critical value of the Kolmogorov distribution is 1.95
    assert!(
        k < 1.95,
        "alpha = {alpha}: KS statistic D sqrt(n) = {k:.3} >= 1.95"
    );
}

#[test]
fn ks_alpha_0_1() {
    ks(0.1);
}
#[test]
fn ks_alpha_0_3() {
    ks(0.3);
}
#[test]
fn ks_alpha_0_5() {
    ks(0.5);
}
#[test]
fn ks_alpha_0_6() {
    ks(0.6);
}
#[test]
fn ks_alpha_0_9() {
    ks(0.9);
}
#[test]
fn ks_alpha_0_99() {
    ks(0.99);
}
#[test]
fn ks_alpha_1() {
    ks(1.0);
}

/// The test has power: a sampler with the wrong α is rejected.
#[test]
fn ks_rejects_wrong_alpha() {
    let d = MittagLefflerWaitingTime::new(0.6, 1.0);
    let mut rng = proto::seed::realization_rng(5, 0x5753, 1);
    let n = 100_000;
    let mut s: Vec<f64> = (0..n).map(|_| d.sample(&mut rng)).collect();
    s.sort_by(f64::total_cmp);
    let mut dmax = 0.0f64;
    for (i, &t) in s.iter().enumerate() {
        let f = ml_cdf(0.62, 1.0, t);
        dmax = dmax
            .max((i + 1) as f64 / n as f64 - f)
            .max(f - i as f64 / n as f64);
    }
    let k = dmax * (n as f64).sqrt();
    assert!(k > 1.95, "wrong alpha not detected: {k}");
}

#[test]
fn from_uniforms_at_range_ends_and_alpha_near_one() {
    let lo = 2f64.powi(-53);
    let hi = 1.0 - 2f64.powi(-53);
    // α ≥ 0.1: every combination is finite and positive. (For α ≲ 0.06 the exact values at
    // the ends, ≈ 37·(9e15)^(1/α) and ≈ 1e-16·(1e-16)^(1/α), over-/underflow f64.)
    for alpha in [0.1, 0.3, 0.5, 0.6, 0.9, 0.99, 0.999_999, 1.0 - 1e-12, 1.0] {
        let d = MittagLefflerWaitingTime::new(alpha, 1.0);
        for u in [lo, 0.5, hi] {
            for v in [lo, 0.5, hi] {
                let t = d.from_uniforms(u, v);
                // u = 1 − 2^−53 gives −ln u ≈ 1.1e-16 > 0; the largest values are ≈ 37^(1/α)·…
                assert!(
                    t.is_finite() && t > 0.0,
                    "alpha = {alpha}, u = {u:e}, v = {v:e}: tau = {t:e}"
                );
            }
        }
    }
    let d = MittagLefflerWaitingTime::new(0.05, 1.0);
    for u in [lo, 0.5, hi] {
        for v in [lo, 0.5, hi] {
            let t = d.from_uniforms(u, v);
            assert!(t >= 0.0, "alpha = 0.05, u = {u:e}, v = {v:e}: tau = {t:e}");
        }
    }
    // α = 1 is the exponential, whatever v
    let d = MittagLefflerWaitingTime::new(1.0, 2.0);
    assert_eq!(d.from_uniforms(0.25, 0.7), -2.0 * 0.25f64.ln());
    // α → 1: the bracket → 1 except at the ends of v
    let d = MittagLefflerWaitingTime::new(1.0 - 1e-12, 1.0);
    let t = d.from_uniforms(0.25, 0.5);
    assert!((t / -(0.25f64.ln()) - 1.0).abs() < 1e-9, "{t}");
}

#[test]
fn sampler_draws_exactly_two_uniforms() {
    use worker::uniform::open01;
    let d = MittagLefflerWaitingTime::new(0.6, 1.5);
    let mut a = proto::seed::realization_rng(9, 9, 9);
    let mut b = a.clone();
    for _ in 0..1000 {
        let t = d.sample(&mut a);
        let u = open01(&mut b);
        let v = open01(&mut b);
        assert_eq!(t, d.from_uniforms(u, v));
    }
}
