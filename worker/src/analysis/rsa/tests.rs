//! Unit tests of the chapter-9 analyses (docs/rsa.md#analyses).
use super::*;

fn constant(p: f64, convention: Convention, coverage: Vec<(f64, f64, f64)>) -> RsaPoint {
    RsaPoint {
        label: String::new(),
        protocol: format!("const:{p}"),
        constant: Some(p),
        convention,
        sites: 1000,
        lattices: 4,
        coverage,
        t_theta: vec![],
    }
}

#[test]
fn p_at_equilibrium_inverts_the_text_oracle_and_interpolates_thesis_points() {
    for p in [1e-4, 1e-3, 0.01, 0.05, 0.5] {
        let th = equilibrium_coverage(Convention::Text, p).unwrap();
        let (q, e) = p_at_equilibrium(Convention::Text, &[], th).unwrap();
        assert!((q / p - 1.0).abs() < 1e-9 && e == 0.0, "P_des = {p}");
    }
    // Thesis-table check of the text convention: P_des = 0.05 gives 0.8438 there.
    assert!((equilibrium_coverage(Convention::Text, 0.05).unwrap() - 0.8438).abs() < 5e-5);
    // thesis: settled plateaus 0.90 at P = 0.06 and 0.86 at P = 0.10; the crossing of 0.88
    // is half way; a still-rising point is not an equilibrium
    let flat = |th: f64| {
        (1..=30)
            .map(|k| (10f64.powf(k as f64 / 10.0), th, 1e-4))
            .collect()
    };
    let a = constant(0.06, Convention::Thesis, flat(0.90));
    let b = constant(0.10, Convention::Thesis, flat(0.86));
    let (q, e) = p_at_equilibrium(Convention::Thesis, &[(0.06, &a), (0.10, &b)], 0.88).unwrap();
    assert!((q - 0.08).abs() < 1e-12 && e > 0.0, "{q} ± {e}");
    let rising: Vec<(f64, f64, f64)> = (1..=30)
        .map(|k| (10f64.powf(k as f64 / 10.0), 0.8 + 0.003 * k as f64, 1e-4))
        .collect();
    let r = constant(0.02, Convention::Thesis, rising);
    assert!(r.late().is_some_and(|l| !l.settled()));
    assert!(r.equilibrium().is_none());
    assert!(a.equilibrium().is_some_and(|e| !e.exact && e.theta == 0.90));
}

#[test]
fn the_p_min_profile_bounds_a_well_curved_fit_and_not_a_flat_one() {
    // a clearly curved exponential with noise: λ is bounded, the truth inside 95 %
    let truth = [0.002, 40.0, 6.0];
    let noise = [
        1.0, -0.7, 0.3, -1.2, 0.8, 0.1, -0.4, 0.9, -0.6, 0.2, -1.0, 0.5,
    ];
    let curved: Vec<(f64, f64)> = (0..12)
        .map(|k| {
            let th = 0.60 + 0.05 * k as f64;
            (
                th,
                truth[0] + truth[1] * (-truth[2] * th).exp() + 2e-4 * noise[k],
            )
        })
        .collect();
    let f = fit_p_min(&curved).expect("a fit");
    let prof = p_min_profile(&curved, &f).expect("a profile");
    assert!(prof.determined, "{prof:?}");
    assert!(
        prof.lambda[1][0] <= 6.0 && 6.0 <= prof.lambda[1][1],
        "{prof:?}"
    );
    assert!(prof.lambda[0][0] <= f.params[2] && f.params[2] <= prof.lambda[0][1]);
    assert!(p_min_delta_chi2(&curved, &f, f.params).abs() < 1e-6);
    assert!(p_min_delta_chi2(&curved, &f, truth) < 8.02);
    // the same law over a window 0.05 wide with noise of 2 % of its values: the
    // curvature is below the noise, λ is not bounded
    let flat: Vec<(f64, f64)> = (0..12)
        .map(|k| {
            let th = 0.90 + 0.005 * k as f64;
            (
                th,
                truth[0] + truth[1] * (-truth[2] * th).exp() + 3e-3 * noise[k],
            )
        })
        .collect();
    if let Some(f) = fit_p_min(&flat) {
        let prof = p_min_profile(&flat, &f).expect("a profile");
        assert!(!prof.determined, "{prof:?}");
    }
}

#[test]
fn scattered_points_and_disagreeing_levels_widen_their_errors() {
    // points off a power law: χ²/dof > 1 widens the exponent's error by √(χ²/dof)
    let pts: Vec<(f64, f64, f64)> = [(1e-3, 1000.0), (2e-3, 560.0), (4e-3, 230.0), (8e-3, 140.0)]
        .iter()
        .map(|&(p, t)| (p, t, 0.01 * t))
        .collect();
    let f = power_law(&pts).unwrap();
    assert!(f.chi2_per_dof > 1.0);
    let want = f.exponent_se * f.chi2_per_dof.sqrt();
    assert!((f.exponent_se_scaled() - want).abs() < 1e-15 * want);
    // consistent values keep their error; inconsistent ones widen it
    let (m, e, c) = weighted_mean(&[(1.0, 0.1), (1.05, 0.1)]).unwrap();
    assert!((m - 1.025).abs() < 1e-12 && c < 1.0);
    assert!((e - 0.1 / 2f64.sqrt()).abs() < 1e-12);
    let (_, e, c) = weighted_mean(&[(0.55, 0.01), (0.90, 0.01)]).unwrap();
    assert!(c > 100.0);
    assert!((e - 0.01 / 2f64.sqrt() * c.sqrt()).abs() < 1e-12);
}

#[test]
fn power_law_recovers_the_exponent_of_exact_data() {
    let pts: Vec<(f64, f64, f64)> = [5e-4, 1e-3, 2e-3, 5e-3]
        .iter()
        .map(|&p: &f64| (p, 3.0 * p.powf(-0.892), 0.01 * 3.0 * p.powf(-0.892)))
        .collect();
    let f = power_law(&pts).unwrap();
    assert!((f.exponent - 0.892).abs() < 1e-12, "{}", f.exponent);
    assert!((f.amplitude / 3.0 - 1.0).abs() < 1e-10);
    assert!(f.chi2_per_dof < 1e-20 && f.exponent_se > 0.0);
    // Two points determine it with no dof; one does not.
    assert!(power_law(&pts[..2]).unwrap().chi2_per_dof.is_nan());
    assert!(power_law(&pts[..1]).is_none());
}

#[test]
fn exponential_fit_recovers_the_thesis_constants_from_exact_data() {
    let (p1, p2, l) = (-5.915e-2, 32.30, 6.393);
    let pts: Vec<(f64, f64)> = (0..12)
        .map(|k| {
            let th = 0.88 + 0.01 * k as f64;
            (th, p1 + p2 * (-l * th).exp())
        })
        .collect();
    let f = fit_p_min(&pts).unwrap();
    assert!((f.params[2] / l - 1.0).abs() < 1e-6, "λ = {}", f.params[2]);
    assert!(
        (f.params[1] / p2 - 1.0).abs() < 1e-5,
        "P2 = {}",
        f.params[1]
    );
    assert!((f.params[0] - p1).abs() < 1e-7, "P1 = {}", f.params[0]);
    assert!(f.rms < 1e-10);
    // A straight line has no curvature to fix λ: refused, not guessed.
    let line: Vec<(f64, f64)> = (0..8)
        .map(|k| (0.9 + 0.01 * k as f64, 0.1 - 0.05 * k as f64))
        .collect();
    assert!(fit_p_min(&line).is_none());
    assert!(fit_p_min(&pts[..3]).is_none());
    // A decay so steep (λ = 4000 at θ ≈ 0.9) that P_2 = b·e^(λθ̄) overflows: refused, not
    // returned as `inf` (a protocol `density:P1,inf,λ` would then be run and refused).
    let steep: Vec<(f64, f64)> = (0..10)
        .map(|k| {
            let th = 0.9 + 3e-4 * k as f64;
            (th, 0.03 + (-4000.0 * (th - 0.9)).exp())
        })
        .collect();
    assert!(fit_p_min(&steep).is_none());
}

#[test]
fn parabola_vertex_is_exact_for_a_quadratic_in_log_p() {
    // ln t = 2 + 0.5 (ln P − ln 0.003)²: minimum at P = 0.003.
    let pts: Vec<(f64, f64, f64)> = [0.001, 0.002, 0.004, 0.006, 0.01]
        .iter()
        .map(|&p: &f64| {
            let t = (2.0 + 0.5 * (p.ln() - 0.003f64.ln()).powi(2)).exp();
            (p, t, 0.01 * t)
        })
        .collect();
    let v = parabola_vertex(&pts).unwrap();
    assert!((v / 0.003 - 1.0).abs() < 1e-9, "{v}");
    // Opening downwards: no minimum.
    let flipped: Vec<(f64, f64, f64)> = pts.iter().map(|q| (q.0, 1.0 / q.1, 0.01 / q.1)).collect();
    assert!(parabola_vertex(&flipped).is_none());
}

#[test]
fn the_falling_branch_starts_at_the_largest_p_min() {
    let l = [(0.88, 0.02), (0.89, 0.04), (0.90, 0.03), (0.91, 0.01)];
    assert_eq!(falling_branch(&l), &l[1..]);
    assert_eq!(falling_branch(&l[2..]), &l[2..]);
    assert!(falling_branch(&[]).is_empty());
}

#[test]
fn a_repeated_p_des_is_analysed_once_and_its_longest_run_quoted() {
    let curve = |t_max: f64| -> Vec<(f64, f64, f64)> {
        (1..=10)
            .map(|k| (t_max * k as f64 / 10.0, 0.9, 1e-4))
            .collect()
    };
    let big = RsaPoint {
        sites: 100_000,
        ..constant(0.001, Convention::Thesis, curve(1e5))
    };
    let long = RsaPoint {
        sites: 20_000,
        ..constant(0.001, Convention::Thesis, curve(1e7))
    };
    let other = constant(0.002, Convention::Thesis, curve(1e5));
    let pts = [&long, &big, &other];
    let c = constants(&pts);
    assert_eq!(c.len(), 2);
    assert!(
        std::ptr::eq(c[0].1, &big),
        "the larger ensemble stands for P_des = 0.001"
    );
    assert!(longest_at(&pts, 0.001, &big).is_some_and(|q| std::ptr::eq(q, &long)));
    assert!(longest_at(&pts, 0.002, &other).is_none());
}

#[test]
fn crossings_are_found_between_curves_on_different_bins() {
    // b on a coarser grid than a: interpolated at a's bins
    let ta: Vec<f64> = (0..41).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
    let a: Vec<(f64, f64, f64)> = ta
        .iter()
        .map(|&t| (t, 0.9 + 0.01 * (t / 100.0).ln(), 1e-4))
        .collect();
    let b: Vec<(f64, f64, f64)> = (0..9)
        .map(|k| (10f64.powf(k as f64 / 2.0), 0.9, 1e-4))
        .collect();
    let c = crossings(&a, &b);
    assert_eq!(c.len(), 1);
    assert!((c[0].t / 100.0 - 1.0).abs() < 1e-9, "{}", c[0].t);
}

#[test]
fn crossings_are_found_where_the_difference_changes_sign() {
    // θ_a − θ_b = 0.01·ln(t/100): crosses at t = 100, a ahead afterwards.
    let ts: Vec<f64> = (0..41).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
    let a: Vec<(f64, f64, f64)> = ts
        .iter()
        .map(|&t| (t, 0.9 + 0.01 * (t / 100.0).ln(), 1e-4))
        .collect();
    let b: Vec<(f64, f64, f64)> = ts.iter().map(|&t| (t, 0.9, 1e-4)).collect();
    let c = crossings(&a, &b);
    assert_eq!(c.len(), 1);
    assert!((c[0].t / 100.0 - 1.0).abs() < 1e-9, "{}", c[0].t);
    assert!(c[0].a_ahead_after);
    // Large errors hide it.
    let noisy: Vec<(f64, f64, f64)> = a.iter().map(|q| (q.0, q.1, 1.0)).collect();
    assert!(crossings(&noisy, &b).is_empty());
}

#[test]
fn p_min_takes_the_fastest_candidate_above_its_equilibrium() {
    let mk = |p: f64, t: f64| RsaPoint {
        t_theta: vec![(0.9, t, 0.01 * t, 4)],
        ..constant(p, Convention::Text, vec![])
    };
    // θ_eq(0.02) = 0.9005 > 0.9, θ_eq(0.03) < 0.9: 0.03 is not a candidate although fastest.
    let pts = [
        mk(0.005, 50.0),
        mk(0.01, 20.0),
        mk(0.02, 30.0),
        mk(0.03, 1.0),
    ];
    let consts: Vec<(f64, &RsaPoint)> = pts.iter().map(|p| (p.constant.unwrap(), p)).collect();
    let l = p_min_levels(&consts, &[0.9]);
    assert_eq!(l.len(), 1);
    assert_eq!(l[0].p_grid, 0.01);
    assert!(l[0].p_refined.is_some_and(|p| p > 0.005 && p < 0.02));
}
