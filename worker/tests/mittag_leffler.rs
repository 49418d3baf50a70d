//! Accuracy and shape of `ml_neg` = E_α(−x) and `ml_neg_aa` = E_{α,α}(−x) against 45-digit
//! mpmath reference values (`tests/data/ml_reference.csv`, written by
//! `scripts/reference/ml_reference.py`; α from 0.001 to 1 with the ladder 1 − 10^−k next to 1), the
//! exact cases α = 1 and α = 1/2, and the waiting-time functions built on them.
// reference constants are quoted with all the digits of their source
#![allow(clippy::excessive_precision)]

use worker::numerics::mittag_leffler::{
    ALPHA_MIN, gamma, ml_cdf, ml_density, ml_neg, ml_neg_aa, ml_neg_complement, ml_survival,
};

const REFERENCE: &str = include_str!("data/ml_reference.csv");

/// Rows (α, x, E_α(−x), E_{α,α}(−x)).
fn reference() -> Vec<(f64, f64, f64, f64)> {
    REFERENCE
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.parse::<f64>().expect("number"))
                .collect();
            assert_eq!(v.len(), 4, "row {l}");
            (v[0], v[1], v[2], v[3])
        })
        .collect()
}

fn rel(v: f64, r: f64) -> f64 {
    ((v - r) / r).abs()
}

/// The error measure of the contract: relative where the reference is a normal number,
/// absolute (and at most 1e-300) where it underflows.
fn contract_error(v: f64, r: f64) -> f64 {
    if r.is_normal() {
        rel(v, r)
    } else if (v - r).abs() <= 1e-300 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Checks one function against one column of the reference over the whole table (every α of
/// it, x ∈ [1e-8, 1e12]); returns the number of points and asserts ≤ 1e-14.
fn check_column(name: &str, f: fn(f64, f64) -> f64, col: fn(&(f64, f64, f64, f64)) -> f64) {
    let refs = reference();
    let mut worst = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    let mut checked = 0;
    let mut alphas = Vec::new();
    for row in &refs {
        let (a, x) = (row.0, row.1);
        let r = col(row);
        assert!((ALPHA_MIN..=1.0).contains(&a) && (1e-8..=1e12).contains(&x));
        checked += 1;
        if alphas.last() != Some(&a) {
            alphas.push(a);
        }
        let v = f(a, x);
        let e = contract_error(v, r);
        if !(e <= worst.0) {
            worst = (e, a, x, v, r);
        }
    }
    // the table reaches both ends of the domain: α = 0.001 … 0.04, the 0.05 grid, and the
    // ladder 1 − 10^−k (k = 3 … 15) with 1 − 2^−52
    assert!(checked > 7000, "{checked} rows");
    assert_eq!(alphas[0], ALPHA_MIN);
    assert!(alphas.iter().filter(|&&a| a < 0.05).count() >= 9);
    for k in 3..=15 {
        let a = 1.0 - 10f64.powi(-k);
        assert!(alphas.contains(&a), "alpha = 1 - 1e-{k} missing");
    }
    assert!(alphas.contains(&(1.0 - f64::EPSILON)));
    let (e, a, x, v, r) = worst;
    println!(
        "{name}: {checked} points, worst error {e:.3e} at alpha = {a:?}, x = {x:e} (got {v:e}, want {r:e})"
    );
    assert!(
        e <= 1e-14,
        "{name}: worst error {e:.3e} at alpha = {a:?}, x = {x:e}: got {v:e}, want {r:e}"
    );
}

#[test]
fn ml_neg_matches_reference_to_1e14() {
    check_column("E_a(-x)", ml_neg, |r| r.2);
}

#[test]
fn ml_neg_aa_matches_reference_to_1e14() {
    check_column("E_aa(-x)", ml_neg_aa, |r| r.3);
}

/// The crate `mittagleffler` (Garrappa's algorithm, ≈ 2–6e-15) as a second, independent
/// reference at random α between the reference grid's α values.
#[test]
fn ml_neg_agrees_with_mittagleffler_crate_at_random_alpha() {
    use mittagleffler::MittagLeffler;
    let mut rng = proto::seed::realization_rng(11, 12, 13);
    let mut worst = (0.0f64, 0.0, 0.0);
    for _ in 0..3000 {
        // the crate's own error grows beyond 1e-13 for α ≳ 0.999 (measured by ml_bench)
        let a = 0.05 + 0.94 * worker::uniform::open01(&mut rng);
        let x = 10f64.powf(-8.0 + 20.0 * worker::uniform::open01(&mut rng));
        let Some(c) = (-x).mittag_leffler(a, 1.0) else {
            continue;
        };
        let c = c.re;
        if !c.is_normal() {
            continue;
        }
        let e = rel(ml_neg(a, x), c);
        if !(e <= worst.0) {
            worst = (e, a, x);
        }
    }
    println!(
        "worst relative difference to the crate {:.3e} at alpha = {}, x = {:e}",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 < 3e-14,
        "worst relative difference to the crate {:.3e} at alpha = {}, x = {:e}",
        worst.0,
        worst.1,
        worst.2
    );
}

#[test]
fn ml_neg_is_monotone_and_within_unit_interval() {
    // the 0.05 … 1 grid and both ends of the domain
    let ends = [
        ALPHA_MIN,
        0.002,
        0.007,
        0.02,
        0.035,
        1.0 - 1e-4,
        1.0 - 1e-7,
        1.0 - 1e-10,
        1.0 - 1e-13,
        1.0 - f64::EPSILON,
    ];
    let grid = (0..=40).map(|i| 0.05 + 0.95 * i as f64 / 40.0);
    for a in grid.chain(ends) {
        let mut prev = 1.0f64;
        let mut prev_x = 0.0;
        // x log-spaced over [1e-10, 1e14], 200 per decade
        for j in 0..=4800 {
            let x = 10f64.powf(-10.0 + j as f64 / 200.0);
            let v = ml_neg(a, x);
            assert!((0.0..=1.0).contains(&v), "alpha = {a}, x = {x:e}: {v}");
            assert!(
                v <= prev,
                "not monotone at alpha = {a}: E({prev_x:e}) = {prev:e} < E({x:e}) = {v:e}"
            );
            prev = v;
            prev_x = x;
        }
    }
}

#[test]
fn ml_neg_end_points() {
    for a in [0.05, 0.1, 0.3, 0.5, 0.77, 0.9, 0.999, 1.0 - 1e-12, 1.0] {
        assert_eq!(ml_neg(a, 0.0), 1.0, "alpha = {a}");
        let v = ml_neg(a, 1e300);
        assert!(v.is_finite() && v >= 0.0, "alpha = {a}: E(-1e300) = {v}");
        let v = ml_neg(a, f64::MAX);
        assert!(v.is_finite() && v >= 0.0, "alpha = {a}: E(-MAX) = {v}");
        let v = ml_neg(a, 1e-300);
        assert!(v <= 1.0 && v > 0.999_999, "alpha = {a}: E(-1e-300) = {v}");
    }
}

#[test]
fn ml_neg_alpha_one_is_exponential() {
    for j in 0..=2000 {
        let x = 10f64.powf(-8.0 + j as f64 / 200.0);
        let want = (-x).exp();
        let v = ml_neg(1.0, x);
        if want.is_normal() {
            assert!(rel(v, want) <= 1e-15, "x = {x:e}: {v:e} vs {want:e}");
        } else {
            assert!(v <= f64::MIN_POSITIVE);
        }
    }
}

/// exp(x²) erfc(x) for x ≥ 0: Taylor series of erf for x < 1/2, a continued fraction
/// erfc(x) = exp(−x²)/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …)))) otherwise (converges for
/// every x > 0; slowly near 1/2, so it is taken 20000 levels deep: this costs only time).
fn erfcx(x: f64) -> f64 {
    if x < 0.5 {
        // erf(x) = 2/√π Σ (−1)^n x^(2n+1)/(n!(2n+1))
        let mut term = x;
        let mut sum = x;
        let x2 = x * x;
        let mut n = 0.0;
        loop {
            n += 1.0;
            term *= -x2 / n;
            let t = term / (2.0 * n + 1.0);
            sum += t;
            if t.abs() <= 1e-18 * sum.abs() {
                break;
            }
        }
        let erf = 2.0 / std::f64::consts::PI.sqrt() * sum;
        (x2).exp() * (1.0 - erf)
    } else {
        // the continued fraction K = x + (1/2)/(x + 1/(x + (3/2)/(x + …))), evaluated from
        // a deep tail backwards (its error at depth N is ≈ exp(−2x√(2N)))
        let mut k = x;
        for n in (1..=20_000).rev() {
            k = x + (n as f64 / 2.0) / k;
        }
        1.0 / (std::f64::consts::PI.sqrt() * k)
    }
}

#[test]
fn erfcx_known_values() {
    // erfcx(1) = e·erfc(1), erfcx(0.25), erfcx(10) from mpmath
    assert!(rel(erfcx(1.0), 0.427_583_576_155_807) < 1e-15);
    let e = erfcx(0.25);
    assert!(rel(e, 0.770_346_547_730_996_7) < 1e-15, "{e:e}");
    assert!(rel(erfcx(10.0), 0.056_140_992_743_822_59) < 1e-15);
    assert_eq!(erfcx(0.0), 1.0);
}

#[test]
fn ml_neg_alpha_half_is_erfcx() {
    let mut worst = (0.0f64, 0.0);
    for j in 0..=4000 {
        let x = 10f64.powf(-8.0 + j as f64 / 200.0);
        let e = rel(ml_neg(0.5, x), erfcx(x));
        if e > worst.0 {
            worst = (e, x);
        }
    }
    println!(
        "alpha = 1/2: worst relative error {:.3e} at x = {:e}",
        worst.0, worst.1
    );
    assert!(
        worst.0 <= 1e-14,
        "alpha = 1/2: worst relative error {:.3e} at x = {:e}",
        worst.0,
        worst.1
    );
}

#[test]
fn gamma_against_factorials_and_half_integers() {
    let mut f = 1.0f64;
    for n in 1..=25 {
        // Γ(n) = (n−1)!
        let g = gamma(n as f64);
        assert!(rel(g, f) < 1e-15, "Gamma({n}) = {g:e} vs {f:e}");
        f *= n as f64;
    }
    // Γ(n + 1/2) = (2n)! √π / (4^n n!)
    let mut h = std::f64::consts::PI.sqrt();
    for n in 0..25 {
        let g = gamma(n as f64 + 0.5);
        assert!(rel(g, h) < 2e-15, "Gamma({n}.5) = {g:e} vs {h:e}");
        h *= n as f64 + 0.5;
    }
}

#[test]
fn survival_cdf_density_are_consistent() {
    for a in [0.1, 0.3, 0.5, 0.6, 0.9, 0.99, 1.0] {
        let nu = 2.5;
        for j in 0..=120 {
            let t = 10f64.powf(-6.0 + j as f64 / 10.0);
            let s = ml_survival(a, nu, t);
            let c = ml_cdf(a, nu, t);
            assert!(
                (s + c - 1.0).abs() < 5e-15,
                "alpha = {a}, t = {t:e}: {s:e} + {c:e}"
            );
            // density against a central difference of the survival function in ln t
            let h: f64 = 1e-5;
            let (t1, t2) = (t * (-h).exp(), t * h.exp());
            let d_num = if c < 0.5 {
                (ml_cdf(a, nu, t2) - ml_cdf(a, nu, t1)) / (t2 - t1)
            } else {
                (ml_survival(a, nu, t1) - ml_survival(a, nu, t2)) / (t2 - t1)
            };
            let d = ml_density(a, nu, t);
            let scale = d.abs().max(1e-300);
            // the central difference's own error is ≈ (h·d ln S/d ln t)²/6 ≲ (h t/ν)²/6
            let tol = 1e-6 + (h * (t / nu).max(1.0)).powi(2);
            if ml_survival(a, nu, t2) > 1e-200 && c > 1e-6 {
                assert!(
                    (d - d_num).abs() <= tol * scale,
                    "alpha = {a}, t = {t:e}: density {d:e} vs {d_num:e}"
                );
            }
        }
    }
}

#[test]
fn density_special_cases() {
    // α = 1/2: E_{1/2,1/2}(−x) = 1/√π − x·erfcx(x)
    for j in 0..=300 {
        let x = 10f64.powf(-6.0 + j as f64 / 30.0);
        let want = 1.0 / std::f64::consts::PI.sqrt() - x * erfcx(x);
        let got = ml_neg_aa(0.5, x);
        // the closed form itself cancels for large x; compare where it does not
        if x < 5.0 {
            assert!(rel(got, want) < 1e-12, "x = {x:e}: {got:e} vs {want:e}");
        }
    }
    // density integrates to the CDF: ∫_0^T f = F(T) (α = 0.6, ν = 1), trapezoid in ln t
    let (a, nu) = (0.6, 1.0);
    let n = 20_000;
    let (l0, l1) = (-20.0f64, 3.0f64);
    let mut s = 0.0;
    for i in 0..=n {
        let l = l0 + (l1 - l0) * i as f64 / n as f64;
        let t = l.exp();
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        s += w * ml_density(a, nu, t) * t;
    }
    s *= (l1 - l0) / n as f64;
    s += ml_cdf(a, nu, l0.exp());
    let want = ml_cdf(a, nu, l1.exp());
    assert!((s - want).abs() < 1e-8, "{s} vs {want}");
    // complement accurate for small x
    let x = 1e-12;
    let c = ml_neg_complement(0.3, x);
    assert!(rel(c, x / gamma(1.3)) < 1e-10, "{c:e}");
}
