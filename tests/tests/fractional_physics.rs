//! Physics of the fractional model through the real runtime: the ensemble mean follows the
//! exact Mittag-Leffler law at every bin, and the memory effect of an intensity switch.

mod util;

use util::*;
use worker::models::fractional::FractionalParams;
use worker::models::fractional::exact_mean_density;
use worker::numerics::mittag_leffler::ml_neg;

fn params(gamma: f64) -> FractionalParams {
    FractionalParams::thesis(gamma)
}

/// Solves S x = d for a symmetric positive definite S (Cholesky); None if not positive definite.
#[allow(clippy::needless_range_loop)] // index loops read like the factorisation's formulas
fn spd_solve(s: &[Vec<f64>], d: &[f64]) -> Option<Vec<f64>> {
    let n = d.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let mut sum = s[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum <= 0.0 {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (d[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

/// The ensemble mean of the point estimator agrees with the exact law at every bin.
///
/// Neighbouring bins of one realization are strongly correlated, so the plain Σz²/M over the
/// 500 bins scatters far more than χ²/dof (measured: 0.5 to 2.1 across seeds). The test
/// therefore (i) bounds every bin's |z| by 5 with the marginal standard errors the run reports,
/// and (ii) forms the decorrelated χ² = n·dᵀS⁻¹d with the bins' sample covariance S, computed
/// from the same realizations replayed in process (their mean must equal the run's exactly).
/// Hotelling: E[χ²]/M = (n−1)/(n−M−2); the reduced value divided by that must lie in
/// [0.7, 1.3] (its standard deviation is ≈ (2/M)^½ ≈ 0.07).
#[test]
fn point_estimator_mean_follows_the_exact_law_at_every_bin() {
    let dir = test_dir("exact-law");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "2/3,3/2,3/7",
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
    let plan: worker::models::Plan = serde_json::from_value(v["config"]["plan"].clone()).unwrap();
    for (pi, ((t, mean, sem, n), gamma)) in curves(&v["points"])
        .into_iter()
        .zip([2.0 / 3.0, 1.5, 3.0 / 7.0])
        .enumerate()
    {
        assert_eq!(t.len(), 500, "default bins");
        let p = params(gamma);
        let m = t.len();
        let mut worst = (0.0f64, 0.0);
        let mut used = Vec::new();
        for i in 0..m {
            assert_eq!(n[i], 4000);
            let exact = exact_mean_density(&p, t[i], ml_neg);
            if sem[i] > 0.0 {
                used.push(i);
                let z = (mean[i] - exact) / sem[i];
                if z.abs() > worst.0.abs() {
                    worst = (z, t[i]);
                }
            }
        }
        assert!(
            worst.0.abs() <= 5.0,
            "gamma {gamma}: z = {} at t = {}",
            worst.0,
            worst.1
        );
        // replay every realization in process: per-bin N_d values
        let reals = 4000usize;
        let mut x = vec![vec![0.0f64; used.len()]; reals];
        let mut sums = vec![0i64; m];
        for (r, row) in x.iter_mut().enumerate() {
            let mut s = worker::models::SeriesVec::default();
            worker::models::run_realization(&plan, pi, r as u64, &mut s).unwrap();
            let q = &s.0[0].1;
            for i in 0..m {
                sums[i] += q[i];
            }
            for (k, &i) in used.iter().enumerate() {
                row[k] = q[i] as f64;
            }
        }
        let per_down = (1.0 - p.ratio) / f64::from(p.objects);
        for i in 0..m {
            let replayed = p.ratio + per_down * (sums[i] as f64 / reals as f64);
            assert!(
                (replayed - mean[i]).abs() <= 1e-15,
                "bin {i}: replayed mean {replayed} != run mean {}",
                mean[i]
            );
        }
        let k = used.len();
        let mu: Vec<f64> = (0..k)
            .map(|j| x.iter().map(|row| row[j]).sum::<f64>() / reals as f64)
            .collect();
        let mut cov = vec![vec![0.0f64; k]; k];
        for row in &x {
            let dv: Vec<f64> = (0..k).map(|j| row[j] - mu[j]).collect();
            for a in 0..k {
                for b in 0..=a {
                    cov[a][b] += dv[a] * dv[b];
                }
            }
        }
        for a in 0..k {
            for b in 0..=a {
                cov[a][b] /= (reals - 1) as f64;
                cov[b][a] = cov[a][b];
            }
        }
        let d: Vec<f64> = used
            .iter()
            .zip(&mu)
            .map(|(&i, &mu)| mu - (exact_mean_density(&p, t[i], ml_neg) - p.ratio) / per_down)
            .collect();
        let sol = spd_solve(&cov, &d).expect("bin covariance is positive definite");
        let chi2 = reals as f64 * d.iter().zip(&sol).map(|(a, b)| a * b).sum::<f64>();
        let hotelling = (reals as f64 - 1.0) / (reals as f64 - k as f64 - 2.0);
        let reduced = chi2 / k as f64 / hotelling;
        let naive = used
            .iter()
            .map(|&i| ((mean[i] - exact_mean_density(&p, t[i], ml_neg)) / sem[i]).powi(2))
            .sum::<f64>()
            / k as f64;
        println!(
            "gamma {gamma}: {k} bins, decorrelated reduced chi2 {reduced:.3} (naive sum z^2/M {naive:.3}), worst z {:.2} at t = {:.3e}",
            worst.0, worst.1
        );
        assert!(
            (0.7..=1.3).contains(&reduced),
            "gamma {gamma}: reduced chi2 {reduced} outside [0.7, 1.3]"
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

/// Thesis §8.3: after a sudden change of the intensity γ the density first moves against the
/// change (a rise of γ, which lowers ρ_∞, first lowers the density even where it lies below
/// the new ρ_∞; a fall first raises it), and two histories that reach the same mean density
/// at the same t_w evolve differently under the same γ afterwards, the one whose γ rose
/// lagging below, the one whose γ fell running ahead.
///
/// Every assertion is a significance |z| ≥ 5 in the anomalous direction (the ensemble sizes
/// give expected |z| ≈ 7–10, measured in `figures/fractional/memory.txt`):
/// * case (a), γ 3/2 → 3/7 at t_w = 10^4: the density rises (4000 realizations suffice);
/// * case (b), γ 2/3 → 3/2 at t_w = 2·10^5, 10^5 realizations: at t_w the density is below
///   the new ρ_∞ = 0.6 and yet at 1.4 t_w (the deepest point of the dip at this t_w) it is
///   lower than just before t_w;
/// * the pairs γ 3/2 ⇄ 11/9 switched at their crossing t_w ≈ 1.65·10^4: the one switched
///   to 11/9 runs above the constant 11/9 curve (16000 realizations), the one switched to 3/2
///   below the constant 3/2 curve (30000 realizations).
#[test]
fn memory_effect_after_an_intensity_switch() {
    let dir = test_dir("memory");
    let t_w = worker::models::fractional::exact_crossing_time(1.5, 11.0 / 9.0, 10.0, 1e7)
        .expect("the means cross");
    let rho_w = exact_mean_density(&params(1.5), t_w, ml_neg);
    println!("histories cross at t_w = {t_w:.4e}, rho_w = {rho_w:.4}");
    let tw = format!("{t_w:.17e}");
    let s1 = "3/2:3/7@1e4".to_string();
    let s2 = "2/3:3/2@2e5".to_string();
    let s3 = format!("3/2:11/9@{tw}");
    let s4 = format!("11/9:3/2@{tw}");
    // (base γ, switches, realizations, seed, file)
    let runs: [(&str, Vec<&str>, &str, &str, &str); 3] = [
        ("3/2", vec![&s1, &s4], "30000", "5", "memory.mcap"),
        ("11/9", vec![&s3], "16000", "6", "pair.mcap"),
        ("2/3", vec![&s2], "100000", "7", "case_b.mcap"),
    ];
    let mut labels = Vec::new();
    let mut c = Vec::new();
    for (gamma, switches, reals, seed, file) in &runs {
        let mut args = vec!["run", "fractional", "--gamma", gamma];
        for s in switches {
            args.extend_from_slice(&["--switch", s]);
        }
        args.extend_from_slice(&[
            "--realizations",
            reals,
            "--bins",
            "200",
            "--t-min",
            "1",
            "--t-max",
            "1e6",
            "--seed",
            seed,
            "--out",
            file,
            "--quiet",
        ]);
        ok(&dir, &args);
        let v = inspect(&dir, file);
        labels.extend(
            v["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["label"].as_str().unwrap().to_string()),
        );
        c.extend(curves(&v["points"]));
    }
    let get = |label: &str| {
        &c[labels
            .iter()
            .position(|l| l == label)
            .unwrap_or_else(|| panic!("{label} in {labels:?}"))]
    };

    // (1) the immediate response: the bin just before t_w against the first bin past
    // `later`·t_w; its sign must be opposite to the change of γ
    for (label, t_switch, later, dgamma, gamma_after) in [
        ("gamma=3/2->3/7@1e4", 1e4, 1.5, -1.0, 3.0 / 7.0),
        ("gamma=2/3->3/2@2e5", 2e5, 1.4, 1.0, 1.5),
    ] {
        let (t, m, s, _) = get(label);
        let before = t.iter().rposition(|&x| x < t_switch).unwrap();
        let after = t.iter().position(|&x| x > later * t_switch).unwrap();
        let step = m[after] - m[before];
        let z = step / (s[after].powi(2) + s[before].powi(2)).sqrt();
        let rho_new = worker::models::fractional::stationary_density(1.0 / 3.0, gamma_after);
        let z_target = (m[before] - rho_new) / s[before];
        println!(
            "{label}: density {:.5} -> {:.5} at t = {:.3e} (z = {z:.1}); new rho_inf {rho_new:.4} (z of the gap {z_target:.1})",
            m[before], m[after], t[after]
        );
        assert!(
            step * dgamma < 0.0 && z.abs() >= 5.0,
            "{label}: density moved from {} to {} (z = {z}), not significantly opposite to the change of gamma",
            m[before],
            m[after]
        );
        if dgamma > 0.0 {
            // the anomaly proper: below the new ρ_∞, and yet falling
            assert!(
                z_target <= -5.0,
                "{label}: density {} at t_w is not below the new rho_inf {rho_new} (z = {z_target})",
                m[before]
            );
        }
    }

    // (2) same density at t_w, same γ afterwards, different futures
    let exact = |gamma: f64, t: f64| exact_mean_density(&params(gamma), t, ml_neg);
    for (switched, constant, g_before, g_after) in [
        (
            format!("gamma=3/2->11/9@{tw}"),
            "gamma=11/9",
            1.5,
            11.0 / 9.0,
        ),
        (
            format!("gamma=11/9->3/2@{tw}"),
            "gamma=3/2",
            11.0 / 9.0,
            1.5,
        ),
    ] {
        let (t, ma, sa, _) = get(&switched);
        let (_, mb, sb, _) = get(constant);
        let sigma = |i: usize| (sa[i].powi(2) + sb[i].powi(2)).sqrt();
        // before t_w both follow their own exact law (the bin is not exactly at the crossing)
        let i_w = t.iter().rposition(|&x| x < t_w).unwrap();
        let expected = exact(g_before, t[i_w]) - exact(g_after, t[i_w]);
        let at_w = (ma[i_w] - mb[i_w] - expected) / sigma(i_w);
        // afterwards: the largest difference in the anomalous direction, −sign(Δγ)
        let dir = -(g_after - g_before).signum();
        let (later, t_later) = (i_w + 1..t.len())
            .map(|i| ((ma[i] - mb[i]) / sigma(i), t[i]))
            .fold(
                (0.0f64, 0.0),
                |a, b| if b.0 * dir > a.0 * dir { b } else { a },
            );
        println!(
            "{switched} vs {constant}: z at t_w {at_w:.1} (against the exact laws), largest later z {later:.1} at t = {t_later:.3e}"
        );
        assert!(
            at_w.abs() < 5.0,
            "{switched} and {constant} differ at t_w beyond their exact laws (z = {at_w})"
        );
        assert!(
            later * dir >= 5.0,
            "{switched} never differs from {constant} by 5 sigma in the anomalous direction (largest z {later})"
        );
    }
}
