//! Benchmark of the two RSA algorithms (run through `scripts/bench/bench_rsa.sh`).
//!
//! `bench_rsa ratio CONVENTION P L T0 N REPS`: brings a lattice of L sites to time T0 under
//! `const:P` in CONVENTION (`thesis`, `text`) with the fast algorithm, then from that same
//! state times N attempts of `literal` once and of `fast` (stream version 2) REPS times, and
//! prints attempts per second (on-CPU time of the thread, and wall) of both and their ratio,
//! `fast`'s events and the ns per event and per attempt of each.
//!
//! `bench_rsa ensemble PROTOCOL L T_MAX LATTICES THREADS [THETA_START [ALGORITHM
//! [CONVENTION [STREAM]]]]`: runs LATTICES lattices (default `fast`, θ_start 0.87, `thesis`,
//! stream version 2) on THREADS
//! threads and prints the wall time, the on-CPU time per lattice, the 100-lattice estimate on 2
//! cores, and the mean final coverage.
//!
//! `bench_rsa versions CONVENTION P L T0 N REPS [ONLY]`: brings a lattice to T0 as `ratio`
//! does, then runs N attempts of `fast` from that state REPS times in each stream version
//! (alternating; ONLY = 1 or 2 runs one), and prints events, CPU and ns per event of each.
//!
//! `bench_rsa curve PROTOCOL ALGORITHM L T_MAX LATTICES [CONVENTION]`: mean coverage at 12
//! log-spaced times (exploration; default `thesis`).
//!
//! `bench_rsa accuracy ALGORITHM CONVENTION P L T LATTICES [STREAM]`: LATTICES lattices from
//! empty to T under `const:P` (`fast` in stream version STREAM, default 2); per lattice the
//! mean coverage of 100 samples evenly spaced in (T/2, T]. Prints one CSV row (no header;
//! `accuracy-header` prints it): the algorithm, convention, P, L, T, lattices, attempts, events
//! (`fast`: candidate steps; `literal`: every attempt is one), on-CPU seconds, ns per attempt,
//! ns per event, the mean over lattices of the late-time coverage and its standard error, the
//! exact equilibrium coverage (`text`; empty for `thesis`, which has none) and the deviation
//! from it in standard errors.

use proto::LogBins;
use std::time::Instant;
use worker::models::rsa::RsaParams;
use worker::models::rsa::{
    self, Convention, Fast, Literal, Protocol, Recorder, Schedule, Stream2, StreamVersion,
};

fn arg<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> T {
    args.get(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("argument {i} ({what}) missing or malformed"))
}

/// On-CPU time of the calling thread (Linux `/proc/thread-self/schedstat`), so that the rates
/// do not depend on how many other processes share the cores; `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Wall and on-CPU seconds of `f`.
fn timed(f: impl FnOnce()) -> (f64, f64) {
    let cpu0 = thread_cpu_seconds();
    let clock = Instant::now();
    f();
    let wall = clock.elapsed().as_secs_f64();
    let cpu = match (cpu0, thread_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall,
    };
    (wall, cpu)
}

/// The state `ratio` and `versions` time from: arguments 2–7 (CONVENTION P L T0 N REPS), and a
/// lattice brought to T0 by `fast` (stream 1) from a fixed seed, with that stream's generator.
struct Prepared {
    convention: Convention,
    p: f64,
    l: u64,
    t0: f64,
    span: u64,
    reps: u64,
    schedule: Schedule,
    start: u64,
    sites: Vec<rsa::lattice::Site>,
    theta: f64,
    wall: f64,
    rng: rand_chacha::ChaCha20Rng,
}

fn prepare(args: &[String]) -> Prepared {
    let convention: Convention = arg(args, 2, "CONVENTION");
    let p: f64 = arg(args, 3, "P");
    let l: u64 = arg(args, 4, "L");
    let t0: f64 = arg(args, 5, "T0");
    let span: u64 = arg(args, 6, "N");
    let reps: u64 = arg(args, 7, "REPS");
    let schedule = Schedule::new(Protocol::Constant { p }, l, 0.0);
    let mut rng = proto::seed::realization_rng(2026, 1, 0);
    let mut prep = Fast::new(l as usize, convention, schedule.clone());
    let start = (t0 * l as f64) as u64;
    let (wall, _) = timed(|| prep.advance(&mut rng, start, &mut Recorder::none()));
    Prepared {
        convention,
        p,
        l,
        t0,
        span,
        reps,
        schedule,
        start,
        sites: prep.lattice().sites().to_vec(),
        theta: 2.0 * prep.dimer_count() as f64 / l as f64,
        wall,
        rng,
    }
}

fn ratio(args: &[String]) {
    let Prepared {
        convention,
        p,
        l,
        t0,
        span,
        reps,
        schedule,
        start,
        sites,
        theta,
        wall,
        mut rng,
    } = prepare(args);
    println!(
        "prepared {convention}, L = {l}, P_des = {p}, t = {t0}: θ = {theta:.5} (fast, {wall:.1} s)"
    );

    let mut lit = Literal::from_sites(sites.clone(), convention, start, schedule.clone());
    let (w_lit, c_lit) = timed(|| lit.advance(&mut rng, start + span, &mut Recorder::none()));
    let theta_lit = 2.0 * lit.dimer_count() as f64 / l as f64;

    let mut events = 0;
    let mut theta_fast = 0.0;
    let (w_fast, c_fast) = timed(|| {
        for rep in 0..reps {
            // the default stream version (2)
            let mut s2 = Stream2::new(&proto::seed::realization_rng(2026, 3, rep));
            let mut fast = Fast::from_sites(&sites, convention, start, schedule.clone());
            fast.advance(&mut s2, start + span, &mut Recorder::none());
            events += fast.events();
            theta_fast += 2.0 * fast.dimer_count() as f64 / l as f64 / reps as f64;
        }
    });
    let n_fast = (span * reps) as f64;
    let span_t = span as f64 / l as f64;
    println!(
        "span: {span:e} attempts (t = {t0} .. {}) from the same state",
        t0 + span_t
    );
    println!(
        "literal: 1 × span, {w_lit:.2} s wall, {c_lit:.2} s CPU: {:.3e} attempts/CPU-s, {:.1} ns per attempt (every attempt is an event; θ end {theta_lit:.5})",
        span as f64 / c_lit,
        c_lit / span as f64 * 1e9
    );
    println!(
        "fast:    {reps} × span, {w_fast:.2} s wall, {c_fast:.2} s CPU: {:.3e} attempts/CPU-s, {events} events, {:.1} ns per event, {:.2} ns per attempt (mean θ end {theta_fast:.5}, {:.0} attempts per event)",
        n_fast / c_fast,
        c_fast / events.max(1) as f64 * 1e9,
        c_fast / n_fast * 1e9,
        n_fast / events.max(1) as f64
    );
    println!(
        "ratio fast/literal: {:.1} (CPU time), {:.1} (wall time)",
        (n_fast / c_fast) / (span as f64 / c_lit),
        (n_fast / w_fast) / (span as f64 / w_lit)
    );
}

/// `versions`: the fast loop's two stream versions from the same state, alternated rep by rep.
fn versions(args: &[String]) {
    let Prepared {
        convention,
        p,
        l,
        t0,
        span,
        reps,
        schedule,
        start,
        sites,
        theta: theta0,
        ..
    } = prepare(args);
    // an optional 8th argument runs one version only (profiling)
    let only: Option<usize> = args.get(8).map(|s| s.parse::<usize>().expect("1 or 2") - 1);
    println!(
        "{convention}, L = {l}, P_des = {p}, from t = {t0} (θ = {theta0:.5}), {span:e} attempts per rep, {reps} reps each"
    );
    // (events, CPU s, Σθ_end) per version
    let mut totals = [(0u64, 0.0f64, 0.0f64, 0u64); 2];
    for rep in 0..reps {
        for (v, total) in totals.iter_mut().enumerate() {
            if only.is_some_and(|o| o != v) {
                continue;
            }
            let mut fast = Fast::from_sites(&sites, convention, start, schedule.clone());
            let mut base = proto::seed::realization_rng(2026, 2, rep);
            let (_, cpu) = if v == 0 {
                let t = timed(|| fast.advance(&mut base, start + span, &mut Recorder::none()));
                total.3 += base.get_word_pos() as u64;
                t
            } else {
                let mut s2 = Stream2::new(&base);
                let t = timed(|| fast.advance(&mut s2, start + span, &mut Recorder::none()));
                total.3 += s2.words() as u64;
                t
            };
            total.0 += fast.events();
            total.1 += cpu;
            total.2 += 2.0 * fast.dimer_count() as f64 / l as f64;
        }
    }
    for (v, (events, cpu, theta, words)) in totals.iter().enumerate() {
        if *events == 0 {
            continue;
        }
        println!(
            "stream {}: {events} events, {cpu:.3} s CPU, {:.1} ns per event, mean θ end {:.5}{}",
            v + 1,
            cpu / *events as f64 * 1e9,
            theta / reps as f64,
            if *words > 0 {
                format!(
                    ", {:.2} 32-bit words per event",
                    *words as f64 / *events as f64
                )
            } else {
                String::new()
            }
        );
    }
    let per = |v: usize| totals[v].1 / totals[v].0 as f64;
    if only.is_some() {
        return;
    }
    println!("ns per event, stream 1 / stream 2: {:.2}", per(0) / per(1));
}

fn params(protocol: &str, algorithm: &str, l: u64, convention: Convention) -> RsaParams {
    RsaParams {
        lattice: l,
        protocol: protocol.parse().expect("a valid protocol"),
        algorithm: algorithm.parse().expect("a valid algorithm"),
        theta_start: 0.80,
        convention,
        stream: StreamVersion::default(),
    }
}

/// The optional convention argument at `i` (default `thesis`).
fn convention_at(args: &[String], i: usize) -> Convention {
    args.get(i)
        .map(|s| s.parse().expect("a convention: thesis or text"))
        .unwrap_or(Convention::Thesis)
}

fn ensemble(args: &[String]) {
    let protocol: String = arg(args, 2, "PROTOCOL");
    let l: u64 = arg(args, 3, "L");
    let t_max: f64 = arg(args, 4, "T_MAX");
    let lattices: u64 = arg(args, 5, "LATTICES");
    let threads: u64 = arg(args, 6, "THREADS");
    let theta_start: f64 = args.get(7).and_then(|s| s.parse().ok()).unwrap_or(0.87);
    let algorithm: String = args.get(8).cloned().unwrap_or_else(|| "fast".into());
    let mut p = params(&protocol, &algorithm, l, convention_at(args, 9));
    p.theta_start = theta_start;
    if let Some(v) = args.get(10) {
        p.stream = StreamVersion::try_from(v.parse::<u8>().expect("a stream version"))
            .expect("stream version 1 or 2");
    }
    rsa::validate(&p).expect("valid parameters");
    let bins = LogBins {
        t_min: 1e-2,
        t_max,
        count: 70,
    };
    let clock = Instant::now();
    let results: Vec<(f64, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let p = &p;
                s.spawn(move || {
                    let mut out = Vec::new();
                    for r in (w..lattices).step_by(threads as usize) {
                        let mut rng = proto::seed::realization_rng(2026, 7, r);
                        let mut series = None;
                        let (wall, cpu) =
                            timed(|| series = Some(rsa::simulate(p, &bins, &mut rng).expect("runs")));
                        let series = series.unwrap();
                        let theta = 2.0 * *series.coverage.last().unwrap() as f64 / l as f64;
                        eprintln!(
                            "  lattice {r}: θ(t = {:.3e}) = {theta:.5}, {wall:.1} s wall, {cpu:.1} s CPU",
                            bins.centre(bins.count - 1)
                        );
                        out.push((theta, cpu));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let wall = clock.elapsed().as_secs_f64();
    let n = results.len() as f64;
    let mean = results.iter().map(|r| r.0).sum::<f64>() / n;
    let cpu = results.iter().map(|r| r.1).sum::<f64>();
    println!(
        "ensemble {protocol} ({}, theta_start {theta_start}, {algorithm}): {lattices} lattices, L = {l}, t_max = {t_max:e}, {threads} threads: \
         wall {wall:.1} s, CPU {cpu:.1} s ({:.1} s per lattice); mean θ(last centre) = {mean:.5}",
        p.convention,
        cpu / n
    );
    println!(
        "  → 100 lattices on 2 dedicated cores: ≈ {:.0} s = {:.2} h",
        cpu / n * 100.0 / 2.0,
        cpu / n * 100.0 / 2.0 / 3600.0
    );
}

fn curve(args: &[String]) {
    let protocol: String = arg(args, 2, "PROTOCOL");
    let algorithm: String = arg(args, 3, "ALGORITHM");
    let l: u64 = arg(args, 4, "L");
    let t_max: f64 = arg(args, 5, "T_MAX");
    let lattices: u64 = arg(args, 6, "LATTICES");
    let p = params(&protocol, &algorithm, l, convention_at(args, 7));
    let bins = LogBins {
        t_min: 1e-1,
        t_max,
        count: 12,
    };
    let mut sum = vec![0.0; bins.count as usize];
    let mut sum2 = vec![0.0; bins.count as usize];
    let clock = Instant::now();
    for r in 0..lattices {
        let mut rng = proto::seed::realization_rng(99, 3, r);
        let s = rsa::simulate(&p, &bins, &mut rng).expect("runs");
        for (m, &d) in s.coverage.iter().enumerate() {
            let th = 2.0 * d as f64 / l as f64;
            sum[m] += th;
            sum2[m] += th * th;
        }
    }
    let n = lattices as f64;
    for (m, c) in bins.centres().iter().enumerate() {
        let mean = sum[m] / n;
        let sd = (sum2[m] / n - mean * mean).max(0.0).sqrt();
        println!(
            "t = {c:10.3e}  θ = {mean:.5} ± {:.5} (sd {sd:.5})",
            sd / (n - 1.0).max(1.0).sqrt()
        );
    }
    println!("{:.1} s", clock.elapsed().as_secs_f64());
}

/// The columns of `accuracy`'s rows.
const ACCURACY_HEADER: &str = "algorithm,convention,p_des,lattice,t,lattices,attempts,events,cpu_s,ns_per_attempt,ns_per_event,theta,theta_se,theta_eq,z";

fn accuracy(args: &[String]) {
    let algorithm: String = arg(args, 2, "ALGORITHM");
    let convention: Convention = arg(args, 3, "CONVENTION");
    let p: f64 = arg(args, 4, "P");
    let l: u64 = arg(args, 5, "L");
    let t: f64 = arg(args, 6, "T");
    let lattices: u64 = arg(args, 7, "LATTICES");
    let version: u8 = args
        .get(8)
        .map_or(2, |s| s.parse().expect("a stream version"));
    let end = (t * l as f64) as u64;
    let samples = 100u64;
    let at = |k: u64| end / 2 + (end - end / 2) * k / samples;
    let schedule = || Schedule::new(Protocol::Constant { p }, l, 0.0);
    let mut late = Vec::new();
    let (mut events, mut cpu) = (0u64, 0.0);
    for r in 0..lattices {
        let mut rng = proto::seed::realization_rng(2027, 5, r);
        let mut theta = 0.0;
        let mut rec = Recorder::none();
        let (_, c) = match algorithm.as_str() {
            "literal" => {
                let mut lattice = Literal::new(l as usize, convention, schedule());
                let c = timed(|| {
                    for k in 1..=samples {
                        lattice.advance(&mut rng, at(k), &mut rec);
                        theta += lattice.dimer_count() as f64;
                    }
                });
                events += end;
                c
            }
            "fast" => {
                let mut lattice = Fast::new(l as usize, convention, schedule());
                let mut s2 = Stream2::new(&rng);
                let c = timed(|| {
                    for k in 1..=samples {
                        if version == 1 {
                            lattice.advance(&mut rng, at(k), &mut rec);
                        } else {
                            lattice.advance(&mut s2, at(k), &mut rec);
                        }
                        theta += lattice.dimer_count() as f64;
                    }
                });
                events += lattice.events();
                c
            }
            other => panic!("algorithm {other}: literal or fast"),
        };
        cpu += c;
        late.push(2.0 * theta / samples as f64 / l as f64);
    }
    let n = late.len() as f64;
    let mean = late.iter().sum::<f64>() / n;
    let se = (late.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    let attempts = end * lattices;
    let exact = rsa::equilibrium_coverage(convention, p);
    let name = if algorithm == "fast" {
        format!("fast (stream {version})")
    } else {
        algorithm.clone()
    };
    println!(
        "{name},{convention},{p},{l},{t},{lattices},{attempts},{events},{cpu:.3},{:.3},{:.2},{mean:.6},{se:.6},{},{}",
        cpu / attempts as f64 * 1e9,
        cpu / events as f64 * 1e9,
        exact.map_or(String::new(), |e| format!("{e:.6}")),
        exact.map_or(String::new(), |e| format!("{:.2}", (mean - e) / se)),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("accuracy") => accuracy(&args),
        Some("accuracy-header") => println!("{ACCURACY_HEADER}"),
        Some("ratio") => ratio(&args),
        Some("ensemble") => ensemble(&args),
        Some("curve") => curve(&args),
        Some("versions") => versions(&args),
        _ => {
            eprintln!(
                "usage: bench_rsa ratio|ensemble|curve|versions|accuracy ... (see the source's header)"
            );
            std::process::exit(2);
        }
    }
}
