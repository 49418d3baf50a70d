//! Reversible RSA of dimers (SPEC §2): both algorithms against the exact oracles (jamming
//! 1 − e^(−2), equilibrium 1 − (1 + 2/P_des)^(−1/2)), against each other in distribution, and
//! the determinism and parsing contracts. Fixed seeds throughout.

use proto::LogBins;
use proto::wire::ABSENT;
use worker::models::rsa::{self, Protocol, Series, parse_protocol};
use worker::models::rsa::{Algorithm, ProtocolSpec, RsaParams};
use worker::models::{SeriesVec, run_realization};

const SEED: u64 = 20_261_213;

fn params(l: u64, protocol: &str, algorithm: &str, theta_start: f64) -> RsaParams {
    RsaParams {
        lattice: l,
        protocol: protocol.parse().expect("a valid protocol"),
        algorithm: algorithm.parse().expect("a valid algorithm"),
        theta_start,
    }
}

/// `lattices` independent lattices; `key` separates the ensembles of one test.
fn ensemble(p: &RsaParams, bins: &LogBins, key: u64, lattices: u64) -> Vec<Series> {
    (0..lattices)
        .map(|r| {
            let mut rng = proto::seed::realization_rng(SEED, key, r);
            rsa::simulate(p, bins, &mut rng).expect("valid parameters")
        })
        .collect()
}

/// Coverages θ = 2D/L of every lattice at bin `m`.
fn coverages(s: &[Series], m: usize, l: u64) -> Vec<f64> {
    s.iter()
        .map(|x| 2.0 * x.coverage[m] as f64 / l as f64)
        .collect()
}

fn mean_sem(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Two-sample Kolmogorov–Smirnov statistic sup |F_a − F_b| (ties handled by stepping over
/// equal values together).
fn ks_statistic(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// Critical KS statistic at level α = 0.001 (c(α) = sqrt(−ln(α/2)/2) = 1.949); conservative
/// for the discrete coverage values.
fn ks_critical(n: usize, m: usize) -> f64 {
    let c = (-(0.001f64 / 2.0).ln() / 2.0).sqrt();
    c * ((n + m) as f64 / (n as f64 * m as f64)).sqrt()
}

fn check_oracle(what: &str, x: &[f64], want: f64) {
    let (mean, sem) = mean_sem(x);
    assert!(
        (mean - want).abs() < 3.0 * sem,
        "{what}: mean θ = {mean:.6} ± {sem:.6} ({} lattices), exact {want:.6}, off by {:.2} SE",
        x.len(),
        (mean - want) / sem
    );
    eprintln!(
        "{what}: mean θ = {mean:.6} ± {sem:.6}, exact {want:.6} ({:+.2} SE)",
        (mean - want) / sem
    );
}

#[test]
fn irreversible_limit_jams_at_flory_coverage() {
    // P_des = 0: the ring jams for good; θ(t) − θ_jam ~ e^(−t), nil at the last centre (t ≈ 25)
    let l = 10_000;
    let bins = LogBins {
        t_min: 1.0,
        t_max: 40.0,
        count: 4,
    };
    let want = rsa::jamming_coverage();
    assert!((want - 0.864_665).abs() < 1e-6);
    for (key, alg) in [(1, "literal"), (2, "fast")] {
        let s = ensemble(&params(l, "const:0", alg, 0.0), &bins, key, 300);
        check_oracle(
            &format!("jamming, {alg}, L = {l}"),
            &coverages(&s, 3, l),
            want,
        );
    }
}

#[test]
fn constant_desorption_reaches_exact_equilibrium() {
    // ensembles of independent lattices at one late time, after equilibration
    let l = 1000;
    // (relaxation: P_des = 0.05 from above by t ≈ 50, 0.02 from below by t ≈ 500)
    for (p_des, t_max, key) in [(0.05, 200.0, 10), (0.02, 900.0, 20)] {
        // one bin whose centre is ≈ 0.95·t_max
        let bins = LogBins {
            t_min: 0.9 * t_max,
            t_max,
            count: 1,
        };
        let want = rsa::equilibrium_coverage(p_des);
        for (k, alg) in [(0, "literal"), (1, "fast")] {
            let s = ensemble(
                &params(l, &format!("const:{p_des}"), alg, 0.0),
                &bins,
                key + k,
                200,
            );
            let t = bins.centre(0);
            check_oracle(
                &format!("equilibrium P_des = {p_des}, {alg}, L = {l}, t = {t:.0}"),
                &coverages(&s, 0, l),
                want,
            );
        }
    }
}

/// Literal and fast: coverage distributions at every bin centre (KS), and mean t_θ at the
/// levels every lattice of both ensembles reached (3 combined SE).
fn algorithms_agree(protocol: &str, theta_start: f64, key: u64) {
    let l = 2000;
    let lattices = 200;
    let bins = LogBins {
        t_min: 0.5,
        t_max: 300.0,
        count: 6,
    };
    let lit = ensemble(
        &params(l, protocol, "literal", theta_start),
        &bins,
        key,
        lattices,
    );
    let fast = ensemble(
        &params(l, protocol, "fast", theta_start),
        &bins,
        key + 1,
        lattices,
    );
    let crit = ks_critical(lit.len(), fast.len());
    for m in 0..bins.count as usize {
        let (a, b) = (coverages(&lit, m, l), coverages(&fast, m, l));
        let d = ks_statistic(&a, &b);
        let ((ma, _), (mb, _)) = (mean_sem(&a), mean_sem(&b));
        eprintln!(
            "{protocol}: t = {:.2}: KS D = {d:.3} (critical {crit:.3}), θ literal {ma:.5} fast {mb:.5}",
            bins.centre(m as u32)
        );
        assert!(
            d < crit,
            "{protocol}: at t = {:.2} the coverage distributions differ: KS D = {d:.3} ≥ {crit:.3} \
             (mean θ literal {ma:.5}, fast {mb:.5})",
            bins.centre(m as u32)
        );
    }
    let mut compared = 0;
    for k in 0..rsa::LEVELS {
        let reached = |s: &[Series]| s.iter().all(|x| x.t_theta[k] != ABSENT);
        if !(reached(&lit) && reached(&fast)) {
            continue;
        }
        let times = |s: &[Series]| -> Vec<f64> {
            s.iter().map(|x| x.t_theta[k] as f64 / l as f64).collect()
        };
        let ((ma, sa), (mb, sb)) = (mean_sem(&times(&lit)), mean_sem(&times(&fast)));
        let se = (sa * sa + sb * sb).sqrt();
        eprintln!(
            "{protocol}: θ = {:.3}: t_θ literal {ma:.3} ± {sa:.3}, fast {mb:.3} ± {sb:.3} ({:+.2} SE)",
            rsa::level(k),
            (ma - mb) / se
        );
        assert!(
            (ma - mb).abs() < 3.0 * se,
            "{protocol}: mean t_θ at θ = {:.3}: literal {ma:.3} ± {sa:.3}, fast {mb:.3} ± {sb:.3}",
            rsa::level(k)
        );
        compared += 1;
    }
    assert!(
        compared >= 2,
        "{protocol}: only {compared} levels reached by every lattice"
    );
}

#[test]
fn algorithms_agree_at_constant_desorption() {
    algorithms_agree("const:0.02", 0.0, 100);
}

#[test]
fn algorithms_agree_under_a_linear_ramp() {
    algorithms_agree("linear:0.05..0.01@12+100", 0.0, 200);
}

#[test]
fn algorithms_agree_under_stepwise_desorption() {
    // starts stepping once θ ≥ 0.82 (reached at P_des = 0.05 near t ≈ 5)
    algorithms_agree("step:0.05..0.01/0.01@20", 0.82, 300);
}

#[test]
fn same_seed_same_series() {
    let bins = LogBins {
        t_min: 0.1,
        t_max: 200.0,
        count: 10,
    };
    for alg in ["literal", "fast"] {
        for protocol in [
            "const:0.01",
            "linear:0.05..0.01@12+50",
            "step:0.05..0.01/0.005@10",
            "density",
        ] {
            let p = params(500, protocol, alg, 0.8);
            let plan = worker::models::Plan {
                master_seed: 77,
                points: vec![worker::models::PointSpec {
                    label: "x".into(),
                    model: worker::models::ModelSpec::Rsa(p.clone()),
                    bins: Some(bins),
                    realizations: 3,
                    checkpoint_every: 0,
                }],
                traces: false,
            };
            let run = |r| {
                let mut sink = SeriesVec::default();
                run_realization(&plan, 0, r, &mut sink).expect("runs");
                sink
            };
            let (a, b, c) = (run(1), run(1), run(2));
            assert_eq!(a, b, "{alg} {protocol}: same seed, different series");
            assert_ne!(a, c, "{alg} {protocol}: realizations 1 and 2 coincide");
            assert_eq!(a.0.len(), 2);
            assert_eq!(a.0[0].1.len(), 10);
            assert_eq!(a.0[1].1.len(), rsa::LEVELS);
        }
    }
}

#[test]
fn parser_accepts_documented_forms() {
    let ok = [
        ("const:0.01", Protocol::Constant { p: 0.01 }),
        ("const:0", Protocol::Constant { p: 0.0 }),
        ("  const: 1 ", Protocol::Constant { p: 1.0 }),
        (
            "step:0.05..0.01/0.005@25",
            Protocol::Step {
                from: 0.05,
                to: 0.01,
                steps: 8,
                every: 25.0,
            },
        ),
        (
            "step:0.01..0.05/0.01@1e2",
            Protocol::Step {
                from: 0.01,
                to: 0.05,
                steps: 4,
                every: 100.0,
            },
        ),
        (
            "linear:0.05..0.01@12+0",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 0.0,
            },
        ),
        (
            "linear:0.05..0.01@12+2e4",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 2e4,
            },
        ),
        (
            "linear:0.05..0.01@1.2e+1+10",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 10.0,
            },
        ),
        ("density", Protocol::THESIS_DENSITY),
        (
            "density:-5.915e-2,32.30,6.393",
            Protocol::Density {
                p1: -5.915e-2,
                p2: 32.30,
                lambda: 6.393,
                initial: 0.060,
            },
        ),
        (
            "density:0,1,2,0.1",
            Protocol::Density {
                p1: 0.0,
                p2: 1.0,
                lambda: 2.0,
                initial: 0.1,
            },
        ),
    ];
    for (s, want) in ok {
        assert_eq!(parse_protocol(s), Ok(want), "`{s}`");
        // the canonical form parses back to the same protocol
        let again = parse_protocol(&want.to_string()).unwrap_or_else(|e| panic!("{want}: {e}"));
        assert_eq!(again, want, "round trip of `{s}`");
    }
}

#[test]
fn parser_rejects_malformed_forms() {
    let bad = [
        "",
        "const",
        "const:",
        "const:1.5",
        "const:-0.1",
        "const:nan",
        "const:inf",
        "constant:0.1",
        "step:0.05..0.01/0@10",
        "step:0.05..0.01/-0.005@10",
        "step:0.05..0.05/0.005@10",
        "step:0.05..0.01/0.003@10",
        "step:0.05..0.01/0.005@0",
        "step:0.05..0.01/0.005",
        "step:0.05-0.01/0.005@10",
        "step:0.05..1.5/0.005@10",
        "linear:0.05..0.01@-1+10",
        "linear:0.05..0.01@12+-5",
        "linear:0.05..2@12+5",
        "linear:0.05..0.01@12",
        "density:1,2",
        "density:1,2,3,4,5",
        "density:1,2,x",
        "density:1,2,3,1.5",
    ];
    for s in bad {
        let e = parse_protocol(s).expect_err(&format!("`{s}` should be rejected"));
        assert!(
            e.contains("protocol"),
            "`{s}`: message `{e}` does not name the protocol"
        );
    }
}

#[test]
fn validation_explains_bad_points() {
    let good = params(1000, "const:0.01", "fast", 0.86);
    assert_eq!(rsa::validate(&good), Ok(()));
    let cases = [
        (
            RsaParams {
                lattice: 2,
                ..good.clone()
            },
            "≥ 3",
        ),
        (
            RsaParams {
                theta_start: -0.1,
                ..good.clone()
            },
            "theta_start",
        ),
        (
            RsaParams {
                theta_start: f64::NAN,
                ..good.clone()
            },
            "theta_start",
        ),
    ];
    for (p, needle) in cases {
        let e = rsa::validate(&p).expect_err(&format!("{p:?} should be rejected"));
        assert!(e.contains(needle), "{p:?}: message `{e}` lacks `{needle}`");
    }
    // protocol and algorithm are parsed once, at the edge
    let e = "quick".parse::<Algorithm>().expect_err("no such algorithm");
    assert!(e.contains("algorithm"), "message `{e}` lacks `algorithm`");
    let e = "const:2"
        .parse::<ProtocolSpec>()
        .expect_err("not a probability");
    assert!(
        e.contains("probability"),
        "message `{e}` lacks `probability`"
    );
}

/// Exact distribution of the dimer count after each of `checkpoints` attempts on a ring of
/// `l` sites, by evolving the probability of every (dimer set, latch attempt) state through the
/// literal step: 2L equally likely (site, direction) choices, then L equally likely sites.
fn exact_dimer_distribution(
    l: usize,
    protocol: Protocol,
    theta_start: f64,
    checkpoints: &[u64],
) -> Vec<Vec<f64>> {
    use std::collections::HashMap;
    let start_dimers = (0..=l as u64).find(|&d| {
        let mut s = rsa::Schedule::new(protocol, l as u64, theta_start);
        s.observe(0, d);
        s.started_at().is_some()
    });
    // the schedule in each latch state: not yet started, or started after attempt m_s
    let schedule = |latch: Option<u64>| {
        let mut s = rsa::Schedule::new(protocol, l as u64, theta_start);
        if let Some(m_s) = latch {
            s.observe(m_s, l as u64);
        }
        s
    };
    let count = |set: u32| set.count_ones() as u64;
    let covered = |set: u32, site: usize| -> Option<usize> {
        // the pair (dimer) covering `site`, if any
        let left = (site + l - 1) % l;
        if set & (1 << site) != 0 {
            Some(site)
        } else if set & (1 << left) != 0 {
            Some(left)
        } else {
            None
        }
    };
    let latch = |old: Option<u64>, set: u32, m: u64| {
        old.or(start_dimers.filter(|&d| count(set) >= d).map(|_| m))
    };
    let mut dist: HashMap<(u32, Option<u64>), f64> = HashMap::new();
    dist.insert((0, latch(None, 0, 0)), 1.0);
    let mut out = Vec::new();
    let last = *checkpoints.last().unwrap();
    for m in 0..last {
        let mut next: HashMap<(u32, Option<u64>), f64> = HashMap::new();
        for (&(set, started), &prob) in &dist {
            let p = schedule(started).p_des(m, count(set));
            let mut add = |set: u32, w: f64| {
                *next.entry((set, latch(started, set, m + 1))).or_default() += w;
            };
            for choice in 0..2 * l {
                let i = choice / 2;
                let pair = if choice % 2 == 0 { i } else { (i + l - 1) % l };
                let (a, b) = (pair, (pair + 1) % l);
                let free = covered(set, a).is_none() && covered(set, b).is_none();
                let after_ads = if free { set | (1 << pair) } else { set };
                for j in 0..l {
                    let w = prob / (2 * l * l) as f64;
                    match covered(after_ads, j) {
                        Some(d) => {
                            add(after_ads & !(1 << d), w * p);
                            add(after_ads, w * (1.0 - p));
                        }
                        None => add(after_ads, w),
                    }
                }
            }
        }
        dist = next;
        if checkpoints.contains(&(m + 1)) {
            let mut by_count = vec![0.0; l / 2 + 1];
            for (&(set, _), &prob) in &dist {
                by_count[count(set) as usize] += prob;
            }
            out.push(by_count);
        }
    }
    out
}

#[test]
fn both_algorithms_follow_the_exact_chain_on_a_tiny_ring() {
    // A 5-site ring with large, time- and state-dependent P_des, so that adsorb-then-desorb
    // steps, thinning, the θ_start latch and the steps timed from it all matter; the dimer count (0, 1 or 2) is the whole
    // state up to rotation. χ² with 2 degrees of freedom, critical 13.8 at α = 0.001.
    let l = 5;
    let checkpoints = [1u64, 2, 4, 8, 16, 40];
    let runs = 20_000u64;
    let cases = [
        ("const:0.7", 0.0),
        ("linear:0.9..0.05@0.5+4", 0.0),
        ("density:0.05,0.9,1.5,0.6", 0.7),
        ("step:0.9..0.1/0.2@0.6", 0.7),
    ];
    for (key, (protocol_s, theta_start)) in cases.into_iter().enumerate() {
        let protocol = parse_protocol(protocol_s).unwrap();
        let exact = exact_dimer_distribution(l, protocol, theta_start, &checkpoints);
        for alg in ["literal", "fast"] {
            let mut counts = vec![vec![0u64; l / 2 + 1]; checkpoints.len()];
            for r in 0..runs {
                let mut rng = proto::seed::realization_rng(SEED, 1000 + key as u64, r);
                let schedule = rsa::Schedule::new(protocol, l as u64, theta_start);
                let mut rec = rsa::Recorder::none();
                let mut lit = rsa::Literal::new(l, schedule.clone());
                let mut fast = rsa::Fast::new(l, schedule);
                for (c, &n) in checkpoints.iter().enumerate() {
                    let d = if alg == "literal" {
                        lit.advance(&mut rng, n, &mut rec);
                        lit.dimer_count()
                    } else {
                        fast.advance(&mut rng, n, &mut rec);
                        fast.dimer_count()
                    };
                    counts[c][d as usize] += 1;
                }
            }
            for (c, &n) in checkpoints.iter().enumerate() {
                let chi2: f64 = (0..=l / 2)
                    .filter(|&d| exact[c][d] > 0.0)
                    .map(|d| {
                        let want = exact[c][d] * runs as f64;
                        (counts[c][d] as f64 - want).powi(2) / want
                    })
                    .sum();
                let freq: Vec<f64> = counts[c].iter().map(|&k| k as f64 / runs as f64).collect();
                eprintln!("{protocol_s}, {alg}, after {n} attempts: χ² = {chi2:.2}");
                assert!(
                    chi2 < 13.8,
                    "{protocol_s}, {alg}, after {n} attempts: frequencies of D = 0, 1, 2 {freq:.4?}, \
                     exact {:.4?}, χ² = {chi2:.1}",
                    exact[c]
                );
                for d in 0..=l / 2 {
                    if exact[c][d] == 0.0 {
                        assert_eq!(
                            counts[c][d], 0,
                            "{protocol_s}, {alg}: impossible D = {d} after {n}"
                        );
                    }
                }
            }
        }
    }
}
