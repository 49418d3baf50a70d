//! Physics of the fractional model through the real runtime: the ensemble mean follows the
//! exact Mittag-Leffler law at every bin, and the memory effect of an intensity switch.

mod util;

use proto::{Estimator, FractionalParams};
use util::*;
use worker::models::fractional::exact_mean_density;
use worker::numerics::mittag_leffler::ml_neg;

fn params(gamma: f64) -> FractionalParams {
    FractionalParams {
        objects: 100,
        ratio: 1.0 / 3.0,
        omega: 1e-2,
        gamma,
        switch: None,
        estimator: Estimator::Point,
    }
}

#[test]
fn point_estimator_mean_follows_the_exact_law_at_every_bin() {
    let dir = test_dir("exact-law");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "2/3,3/2",
            "--realizations",
            "4000",
            "--seed",
            "11",
            "--out",
            "exact.mcap",
            "--quiet",
        ],
    );
    let v = inspect(&dir, "exact.mcap");
    for ((t, mean, sem, n), gamma) in curves(&v["points"]).into_iter().zip([2.0 / 3.0, 1.5]) {
        assert_eq!(t.len(), 500, "default bins");
        let p = params(gamma);
        let mut chi2 = 0.0;
        let mut worst = (0.0f64, 0.0);
        for i in 0..t.len() {
            assert_eq!(n[i], 4000);
            let exact = exact_mean_density(&p, t[i], ml_neg);
            let z = (mean[i] - exact) / sem[i];
            chi2 += z * z;
            if z.abs() > worst.0.abs() {
                worst = (z, t[i]);
            }
        }
        let reduced = chi2 / t.len() as f64;
        println!(
            "gamma {gamma}: reduced chi2 {reduced:.3}, worst z {:.2} at t = {:.3e}",
            worst.0, worst.1
        );
        assert!(
            (0.7..=1.3).contains(&reduced),
            "gamma {gamma}: reduced chi2 {reduced} outside [0.7, 1.3]"
        );
        assert!(
            worst.0.abs() <= 5.0,
            "gamma {gamma}: z = {} at t = {}",
            worst.0,
            worst.1
        );
        // the default t_max is where 99 % of the relaxation is done
        let last = *t.last().unwrap();
        let rho_inf = worker::models::fractional::stationary_density(p.ratio, gamma);
        let left = (rho_inf - exact_mean_density(&p, last, ml_neg)) / (rho_inf - p.ratio);
        assert!(
            left > 0.0099 && left < 0.0115,
            "gamma {gamma}: relaxation left at the last bin centre {left}"
        );
    }
}

/// Time at which the exact means of γ_a and γ_b cross (bisection in log t on [lo, hi]).
fn crossing_time(ga: f64, gb: f64, lo: f64, hi: f64) -> f64 {
    let d = |t: f64| {
        exact_mean_density(&params(ga), t, ml_neg) - exact_mean_density(&params(gb), t, ml_neg)
    };
    let (mut a, mut b) = (lo.ln(), hi.ln());
    assert!(d(lo) * d(hi) < 0.0, "no crossing in [{lo}, {hi}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if d(a.exp()) * d(m.exp()) <= 0.0 {
            b = m
        } else {
            a = m
        }
    }
    (0.5 * (a + b)).exp()
}

#[test]
fn memory_effect_after_an_intensity_switch() {
    let dir = test_dir("memory");
    // (1) γ 3/2 → 3/7 at t_w = 1e4 (thesis case a), and 2/3 → 3/2 at 2e5 (case b)
    // (2) γ = 3/2 and 11/9 reach the same mean density at the same t_w; then both are driven at
    //     the same γ: their later evolution differs (the state is not the density alone).
    let t_w = crossing_time(1.5, 11.0 / 9.0, 10.0, 1e6);
    let rho_w = exact_mean_density(&params(1.5), t_w, ml_neg);
    println!("histories cross at t_w = {t_w:.4e}, rho_w = {rho_w:.4}");
    let tw = format!("{t_w:.17e}");
    let s1 = "3/2:3/7@1e4".to_string();
    let s2 = "2/3:3/2@2e5".to_string();
    let s3 = format!("3/2:11/9@{tw}");
    let s4 = format!("11/9:3/2@{tw}");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "11/9,3/2",
            "--switch",
            &s1,
            "--switch",
            &s2,
            "--switch",
            &s3,
            "--switch",
            &s4,
            "--realizations",
            "4000",
            "--bins",
            "400",
            "--t-min",
            "1",
            "--t-max",
            "1e8",
            "--seed",
            "5",
            "--out",
            "memory.mcap",
            "--quiet",
        ],
    );
    let v = inspect(&dir, "memory.mcap");
    let labels: Vec<String> = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["label"].as_str().unwrap().to_string())
        .collect();
    let c = curves(&v["points"]);
    let get = |label: &str| {
        &c[labels
            .iter()
            .position(|l| l == label)
            .unwrap_or_else(|| panic!("{label} in {labels:?}"))]
    };

    // (1) direction of the immediate response: the bin just before t_w against one 1.5 t_w later
    for (label, t_switch, dgamma) in [
        ("gamma=3/2->3/7@1e4", 1e4, -1.0),
        ("gamma=2/3->3/2@2e5", 2e5, 1.0),
    ] {
        let (t, m, s, _) = get(label);
        let before = t.iter().rposition(|&x| x < t_switch).unwrap();
        let after = t.iter().position(|&x| x > 1.5 * t_switch).unwrap();
        let step = m[after] - m[before];
        let z = step / (s[after].powi(2) + s[before].powi(2)).sqrt();
        println!(
            "{label}: density {:.4} -> {:.4} (z = {z:.1})",
            m[before], m[after]
        );
        assert!(
            step * dgamma < 0.0 && z.abs() > 5.0,
            "{label}: density moved from {} to {} (z = {z}), not opposite to the change of gamma",
            m[before],
            m[after]
        );
    }

    // (2) same density at t_w, same γ afterwards, different futures
    for (switched, constant) in [
        (format!("gamma=3/2->11/9@{tw}"), "gamma=11/9"),
        (format!("gamma=11/9->3/2@{tw}"), "gamma=3/2"),
    ] {
        let (t, ma, sa, _) = get(&switched);
        let (_, mb, sb, _) = get(constant);
        let i_w = t.iter().rposition(|&x| x < t_w).unwrap();
        let at_w = (ma[i_w] - mb[i_w]) / (sa[i_w].powi(2) + sb[i_w].powi(2)).sqrt();
        let later = (i_w + 1..t.len())
            .map(|i| (ma[i] - mb[i]) / (sa[i].powi(2) + sb[i].powi(2)).sqrt())
            .fold(0.0f64, |a, z| if z.abs() > a.abs() { z } else { a });
        println!("{switched} vs {constant}: z at t_w {at_w:.1}, largest later z {later:.1}");
        assert!(
            at_w.abs() < 5.0,
            "{switched} and {constant} differ already at t_w (z = {at_w})"
        );
        assert!(
            later.abs() > 5.0,
            "{switched} and {constant} never differ by 5 sigma (largest z {later})"
        );
    }
}
