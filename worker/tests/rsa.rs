//! Reversible RSA of dimers (docs/rsa.md#exact-results-and-the-tests-that-hold-them): both
//! algorithms of both conventions against the exact oracles (jamming 1 − e^(−2) for `text` and
//! 2 − √(2πe)·[erf(√2) − erf(1/√2)] for `thesis`, `text`'s equilibrium 1 − (1 + 2/P_des)^(−1/2),
//! the exact chain of a tiny ring), against each other in distribution, and the determinism
//! contracts. Fixed seeds throughout. The parsing and validation of parameters are in
//! `rsa_parameters.rs`.

use proto::LogBins;
use proto::wire::ABSENT;
use worker::models::rsa::{self, Protocol, Series, parse_protocol};
use worker::models::rsa::{Algorithm, Convention, RsaParams, StreamVersion};
use worker::models::{SeriesVec, run_realization};

const SEED: u64 = 20_261_213;

fn params(l: u64, protocol: &str, algorithm: &str, theta_start: f64) -> RsaParams {
    params_in(Convention::Text, l, protocol, algorithm, theta_start)
}

fn params_in(
    convention: Convention,
    l: u64,
    protocol: &str,
    algorithm: &str,
    theta_start: f64,
) -> RsaParams {
    RsaParams {
        lattice: l,
        protocol: protocol.parse().expect("a valid protocol"),
        algorithm: algorithm.parse().expect("a valid algorithm"),
        theta_start,
        convention,
        stream: StreamVersion::default(),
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

/// Mean jamming coverage of a ring of `l` sites, from the gap recursion of `convention`
/// written out here (not the library's): E_k, the expected empty sites a gap of k jams with,
/// from `text` (k − 1)·E_k = 2·Σ_{j ≤ k−2} E_j or `thesis` k·E_k = 2·Σ_{j ≤ k−2} E_j + E_{k−2};
/// the first dimer leaves a gap of l − 2.
fn ring_jamming(convention: Convention, l: usize) -> f64 {
    let mut e = vec![0.0, 1.0];
    let mut sum = 0.0;
    for k in 2..=l - 2 {
        sum += e[k - 2];
        e.push(match convention {
            Convention::Text => 2.0 * sum / (k - 1) as f64,
            Convention::Thesis => (2.0 * sum + e[k - 2]) / k as f64,
        });
    }
    1.0 - e[l - 2] / l as f64
}

#[test]
fn irreversible_limit_jams_at_the_exact_coverage_of_each_convention() {
    // P_des = 0: the ring jams for good; θ(t) − θ_jam ~ e^(−t), nil at the last centre (t ≈ 25)
    let l = 10_000;
    let bins = LogBins {
        t_min: 1.0,
        t_max: 40.0,
        count: 4,
    };
    for (convention, keys) in [(Convention::Text, (1, 2)), (Convention::Thesis, (3, 4))] {
        let want = ring_jamming(convention, l as usize);
        // the ring's value is the infinite lattice's closed form (1 − e^(−2), resp.
        // 2 − √(2πe)·[erf(√2) − erf(1/√2)]) to rounding
        let closed = rsa::jamming_coverage(convention);
        assert!(
            (want - closed).abs() < 1e-12,
            "{convention}: ring recursion {want}, closed form {closed}"
        );
        for (key, alg) in [(keys.0, "literal"), (keys.1, "fast")] {
            let s = ensemble(
                &params_in(convention, l, "const:0", alg, 0.0),
                &bins,
                key,
                300,
            );
            check_oracle(
                &format!("jamming, {convention}, {alg}, L = {l}"),
                &coverages(&s, 3, l),
                want,
            );
        }
    }
    // the two conventions' jamming coverages: 0.864665 (Flory) and 0.876681
    assert!((rsa::jamming_coverage(Convention::Text) - 0.864_665).abs() < 1e-6);
    assert!((rsa::jamming_coverage(Convention::Thesis) - 0.876_681).abs() < 1e-6);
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
        let want = rsa::equilibrium_coverage(Convention::Text, p_des).expect("exact for text");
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
    algorithms_agree_in(Convention::Text, protocol, theta_start, key)
}

fn algorithms_agree_in(convention: Convention, protocol: &str, theta_start: f64, key: u64) {
    let l = 2000;
    let lattices = 200;
    let bins = LogBins {
        t_min: 0.5,
        t_max: 300.0,
        count: 6,
    };
    let lit = ensemble(
        &params_in(convention, l, protocol, "literal", theta_start),
        &bins,
        key,
        lattices,
    );
    let fast = ensemble(
        &params_in(convention, l, protocol, "fast", theta_start),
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
            "{convention} {protocol}: t = {:.2}: KS D = {d:.3} (critical {crit:.3}), θ literal {ma:.5} fast {mb:.5}",
            bins.centre(m as u32)
        );
        assert!(
            d < crit,
            "{convention} {protocol}: at t = {:.2} the coverage distributions differ: KS D = {d:.3} ≥ {crit:.3} \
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
fn algorithms_agree_at_three_constant_desorptions_thesis_convention() {
    // small, middling and large P_des (θ_eq ≈ 0.979, 0.956, 0.92: every lattice reaches the
    // levels 0.880 and 0.885)
    for (k, p) in [0.005, 0.02, 0.06].into_iter().enumerate() {
        algorithms_agree_in(
            Convention::Thesis,
            &format!("const:{p}"),
            0.0,
            400 + 10 * k as u64,
        );
    }
}

#[test]
fn algorithms_agree_under_time_dependent_protocols_thesis_convention() {
    // the thesis's stepwise and linear forms (stepping once θ ≥ 0.87, reached at P_des = 0.05
    // by t ≈ 3), and the density-controlled protocol with the thesis's constants
    algorithms_agree_in(Convention::Thesis, "step:0.05..0.01/0.005@10", 0.87, 500);
    algorithms_agree_in(Convention::Thesis, "linear:0.05..0.01@12+100", 0.0, 510);
    algorithms_agree_in(Convention::Thesis, "density", 0.87, 520);
}

#[test]
fn same_seed_same_series() {
    let bins = LogBins {
        t_min: 0.1,
        t_max: 200.0,
        count: 10,
    };
    for (alg, convention) in ["literal", "fast"]
        .into_iter()
        .flat_map(|a| Convention::ALL.map(|c| (a, c)))
    {
        for protocol in [
            "const:0.01",
            "linear:0.05..0.01@12+50",
            "step:0.05..0.01/0.005@10",
            "density",
        ] {
            let p = params_in(convention, 500, protocol, alg, 0.8);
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
            assert_eq!(
                a, b,
                "{convention} {alg} {protocol}: same seed, different series"
            );
            assert_ne!(
                a, c,
                "{convention} {alg} {protocol}: realizations 1 and 2 coincide"
            );
            assert_eq!(a.0.len(), 2);
            assert_eq!(a.0[0].1.len(), 10);
            assert_eq!(a.0[1].1.len(), rsa::LEVELS);
        }
    }
}

#[test]
fn the_stream_version_is_a_parameter_of_fast_only_and_old_plans_read_as_version_1() {
    let key = |p: &RsaParams| worker::models::ModelSpec::Rsa(p.clone()).key();
    for convention in Convention::ALL {
        let v2 = params_in(convention, 1000, "const:0.01", "fast", 0.87);
        assert_eq!(v2.stream, StreamVersion::V2, "version 2 is the default");
        let v1 = RsaParams {
            stream: StreamVersion::V1,
            ..v2.clone()
        };
        assert_ne!(
            key(&v1),
            key(&v2),
            "{convention}: the version must change fast's seeds"
        );
        // `literal` has one stream: the field changes neither its seeds nor its samples
        let lit = |stream| RsaParams {
            algorithm: Algorithm::Literal,
            stream,
            ..v2.clone()
        };
        assert_eq!(key(&lit(StreamVersion::V1)), key(&lit(StreamVersion::V2)));
        let bins = LogBins {
            t_min: 0.1,
            t_max: 5.0,
            count: 6,
        };
        let run = |p: &RsaParams| {
            let mut rng = proto::seed::realization_rng(SEED, 77, 0);
            rsa::simulate(p, &bins, &mut rng).expect("valid parameters")
        };
        assert_eq!(run(&lit(StreamVersion::V1)), run(&lit(StreamVersion::V2)));
        assert_ne!(
            run(&v1),
            run(&v2),
            "{convention}: the versions draw different words"
        );
        // a point written before versions existed has no `stream` field: it is version 1
        let mut old = serde_json::to_value(&v1).unwrap();
        old.as_object_mut().unwrap().remove("stream");
        let read: RsaParams = serde_json::from_value(old).unwrap();
        assert_eq!(read, v1);
        assert_eq!(key(&read), key(&v1));
    }
    assert!(serde_json::from_value::<StreamVersion>(serde_json::json!(3)).is_err());
}

#[test]
fn the_convention_is_a_parameter_and_old_plans_read_as_text() {
    let text = params(1000, "const:0.01", "fast", 0.87);
    let thesis = RsaParams {
        convention: Convention::Thesis,
        ..text.clone()
    };
    let key = |p: &RsaParams| worker::models::ModelSpec::Rsa(p.clone()).key();
    assert_ne!(
        key(&text),
        key(&thesis),
        "the convention must change the seeds"
    );
    // a point written before conventions existed has no `convention` field: it is `text`
    let mut old = serde_json::to_value(&text).unwrap();
    old.as_object_mut().unwrap().remove("convention");
    let read: RsaParams = serde_json::from_value(old).unwrap();
    assert_eq!(read, text);
    assert_eq!(key(&read), key(&text));
    // the name round-trips; an unknown one is refused with the choices named
    assert_eq!(
        serde_json::to_value(&thesis).unwrap()["convention"],
        "thesis"
    );
    assert_eq!("text".parse::<Convention>(), Ok(Convention::Text));
    let e = "paper"
        .parse::<Convention>()
        .expect_err("no such convention");
    assert!(e.contains("thesis") && e.contains("text"), "{e}");
    // the default reproduces the thesis's numbers
    assert_eq!(RsaParams::default().convention, Convention::Thesis);
}

/// Exact distribution of the dimer count after each of `checkpoints` attempts on a ring of
/// `l` sites, by evolving the probability of every (dimer set, origins, latch attempt) state
/// through the literal step of `convention`: 2L equally likely (site, direction) choices, then
/// L equally likely sites. For `thesis` the state records each dimer's origin (the site its
/// adsorption picked), which is what its desorption attempt must hit.
fn exact_dimer_distribution(
    convention: Convention,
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
    // state: (dimers by left site, dimers whose origin is their right site, latch)
    type State = (u32, u32, Option<u64>);
    // the adsorption attempt (site i, direction +1 if `up`): the new (set, right origins)
    let adsorb = |set: u32, right: u32, i: usize, up: bool| -> (u32, u32) {
        let free = |site: usize| covered(set, site).is_none();
        let (next, prev) = ((i + 1) % l, (i + l - 1) % l);
        match convention {
            Convention::Text => {
                let pair = if up { i } else { prev };
                if free(pair) && free((pair + 1) % l) {
                    (set | (1 << pair), right)
                } else {
                    (set, right)
                }
            }
            Convention::Thesis => {
                if !free(i) {
                    return (set, right);
                }
                let (ahead, behind) = if up { (next, prev) } else { (prev, next) };
                let partner = [ahead, behind].into_iter().find(|&s| free(s));
                match partner {
                    // {i, i + 1}: pair i, origin on its left
                    Some(s) if s == next => (set | (1 << i), right),
                    // {i − 1, i}: pair i − 1, origin on its right
                    Some(_) => (set | (1 << prev), right | (1 << prev)),
                    None => (set, right),
                }
            }
        }
    };
    // the dimer a desorption attempt at site j may remove, if any
    let target = |set: u32, right: u32, j: usize| -> Option<usize> {
        let d = covered(set, j)?;
        match convention {
            Convention::Text => Some(d),
            Convention::Thesis => {
                let origin = if right & (1 << d) != 0 {
                    (d + 1) % l
                } else {
                    d
                };
                (origin == j).then_some(d)
            }
        }
    };
    let mut dist: HashMap<State, f64> = HashMap::new();
    dist.insert((0, 0, latch(None, 0, 0)), 1.0);
    let mut out = Vec::new();
    let last = *checkpoints.last().unwrap();
    for m in 0..last {
        let mut next: HashMap<State, f64> = HashMap::new();
        for (&(set, right, started), &prob) in &dist {
            let p = schedule(started).p_des(m, count(set));
            let mut add = |set: u32, right: u32, w: f64| {
                *next
                    .entry((set, right, latch(started, set, m + 1)))
                    .or_default() += w;
            };
            for choice in 0..2 * l {
                let (set_a, right_a) = adsorb(set, right, choice / 2, choice % 2 == 0);
                for j in 0..l {
                    let w = prob / (2 * l * l) as f64;
                    match target(set_a, right_a, j) {
                        Some(d) => {
                            add(set_a & !(1 << d), right_a & !(1 << d), w * p);
                            add(set_a, right_a, w * (1.0 - p));
                        }
                        None => add(set_a, right_a, w),
                    }
                }
            }
        }
        dist = next;
        if checkpoints.contains(&(m + 1)) {
            let mut by_count = vec![0.0; l / 2 + 1];
            for (&(set, _, _), &prob) in &dist {
                by_count[count(set) as usize] += prob;
            }
            out.push(by_count);
        }
    }
    out
}

/// Both algorithms of `convention` (`fast` in both stream versions) against the exact chain on a 5-site ring, with large,
/// time- and state-dependent P_des, so that adsorb-then-desorb steps, thinning, the θ_start
/// latch and the steps timed from it all matter; the dimer count (0, 1 or 2) is the whole
/// state up to rotation (and, for `thesis`, the origins, which do not change the law). χ² with
/// 2 degrees of freedom, critical 13.8 at α = 0.001.
fn follows_the_exact_chain(convention: Convention, key: u64) {
    let l = 5;
    let checkpoints = [1u64, 2, 4, 8, 16, 40];
    let runs = 20_000u64;
    let cases = [
        ("const:0.7", 0.0),
        ("linear:0.9..0.05@0.5+4", 0.0),
        ("density:0.05,0.9,1.5,0.6", 0.7),
        ("step:0.9..0.1/0.2@0.6", 0.7),
    ];
    for (case, (protocol_s, theta_start)) in cases.into_iter().enumerate() {
        let protocol = parse_protocol(protocol_s).unwrap();
        let exact = exact_dimer_distribution(convention, l, protocol, theta_start, &checkpoints);
        for alg in ["literal", "fast (stream 1)", "fast (stream 2)"] {
            let mut counts = vec![vec![0u64; l / 2 + 1]; checkpoints.len()];
            for r in 0..runs {
                let mut rng = proto::seed::realization_rng(SEED, key + case as u64, r);
                let mut stream2 = rsa::Stream2::new(&rng);
                let schedule = rsa::Schedule::new(protocol, l as u64, theta_start);
                let mut rec = rsa::Recorder::none();
                let mut lit = rsa::Literal::new(l, convention, schedule.clone());
                let mut fast = rsa::Fast::new(l, convention, schedule);
                for (c, &n) in checkpoints.iter().enumerate() {
                    let d = match alg {
                        "literal" => {
                            lit.advance(&mut rng, n, &mut rec);
                            lit.dimer_count()
                        }
                        "fast (stream 1)" => {
                            fast.advance(&mut rng, n, &mut rec);
                            fast.dimer_count()
                        }
                        _ => {
                            fast.advance(&mut stream2, n, &mut rec);
                            fast.dimer_count()
                        }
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
                eprintln!("{convention} {protocol_s}, {alg}, after {n} attempts: χ² = {chi2:.2}");
                assert!(
                    chi2 < 13.8,
                    "{convention} {protocol_s}, {alg}, after {n} attempts: frequencies of D = 0, \
                     1, 2 {freq:.4?}, exact {:.4?}, χ² = {chi2:.1}",
                    exact[c]
                );
                for d in 0..=l / 2 {
                    if exact[c][d] == 0.0 {
                        assert_eq!(
                            counts[c][d], 0,
                            "{convention} {protocol_s}, {alg}: impossible D = {d} after {n}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn both_algorithms_follow_the_exact_chain_on_a_tiny_ring() {
    follows_the_exact_chain(Convention::Text, 1000);
}

#[test]
fn both_algorithms_follow_the_exact_chain_on_a_tiny_ring_thesis_convention() {
    follows_the_exact_chain(Convention::Thesis, 2000);
}

#[test]
fn the_conventions_differ_on_the_tiny_ring() {
    // after one attempt from the empty 5-ring both place a dimer surely; after two, with one
    // dimer down, `text` adsorbs with probability 2/5 (the pairs {2,3}, {3,4} of 5) and
    // `thesis` with 3/5 (the open sites 2, 3, 4); P_des = 0
    let c = parse_protocol("const:0").unwrap();
    let text = exact_dimer_distribution(Convention::Text, 5, c, 0.0, &[1, 2]);
    let thesis = exact_dimer_distribution(Convention::Thesis, 5, c, 0.0, &[1, 2]);
    assert!((text[0][1] - 1.0).abs() < 1e-12 && (thesis[0][1] - 1.0).abs() < 1e-12);
    assert!((text[1][2] - 0.4).abs() < 1e-12, "text {:?}", text[1]);
    assert!((thesis[1][2] - 0.6).abs() < 1e-12, "thesis {:?}", thesis[1]);
}
