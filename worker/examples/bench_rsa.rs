//! Benchmark of the two RSA algorithms (run through `scripts/bench_rsa.sh`).
//!
//! `bench_rsa ratio P L T0 N_LITERAL N_FAST`: brings a lattice of L sites to time T0 under
//! `const:P` with the fast algorithm, then from that same state times N_LITERAL attempts of
//! `literal` and N_FAST attempts of `fast`, and prints attempts per second of both and their
//! ratio.
//!
//! `bench_rsa ensemble PROTOCOL L T_MAX LATTICES THREADS`: runs LATTICES lattices with `fast`
//! on THREADS threads and prints the wall time and the mean final coverage.
//!
//! `bench_rsa curve PROTOCOL ALGORITHM L T_MAX LATTICES`: mean coverage at 12 log-spaced times
//! (exploration).

use proto::{LogBins, RsaParams};
use std::time::Instant;
use worker::models::rsa::{self, Fast, Literal, Protocol, Recorder, Schedule};

fn arg<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> T {
    args.get(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("argument {i} ({what}) missing or malformed"))
}

fn ratio(args: &[String]) {
    let p: f64 = arg(args, 2, "P");
    let l: u64 = arg(args, 3, "L");
    let t0: f64 = arg(args, 4, "T0");
    let n_literal: u64 = arg(args, 5, "N_LITERAL");
    let n_fast: u64 = arg(args, 6, "N_FAST");
    let schedule = Schedule::new(Protocol::Constant { p }, l, 0.0);
    let mut rng = proto::seed::realization_rng(2026, 1, 0);
    let mut prep = Fast::new(l as usize, schedule.clone());
    let start = (t0 * l as f64) as u64;
    let clock = Instant::now();
    prep.advance(&mut rng, start, &mut Recorder::none());
    let theta = 2.0 * prep.dimer_count() as f64 / l as f64;
    println!(
        "prepared L = {l}, P_des = {p}, t = {t0}: θ = {theta:.5} ({:.1} s)",
        clock.elapsed().as_secs_f64()
    );
    let sites = prep.lattice().sites().to_vec();

    let mut lit = Literal::from_sites(sites.clone(), start, schedule.clone());
    let clock = Instant::now();
    lit.advance(&mut rng, start + n_literal, &mut Recorder::none());
    let s_lit = clock.elapsed().as_secs_f64();
    let theta_lit = 2.0 * lit.dimer_count() as f64 / l as f64;

    let mut fast = Fast::from_sites(&sites, start, schedule);
    let clock = Instant::now();
    fast.advance(&mut rng, start + n_fast, &mut Recorder::none());
    let s_fast = clock.elapsed().as_secs_f64();
    let theta_fast = 2.0 * fast.dimer_count() as f64 / l as f64;

    let r_lit = n_literal as f64 / s_lit;
    let r_fast = n_fast as f64 / s_fast;
    println!(
        "literal: {n_literal:e} attempts in {s_lit:.2} s = {r_lit:.3e} attempts/s (θ end {theta_lit:.5})"
    );
    println!(
        "fast:    {n_fast:e} attempts in {s_fast:.2} s = {r_fast:.3e} attempts/s (θ end {theta_fast:.5}, {} events, {:.0} attempts/event)",
        fast.events(),
        n_fast as f64 / fast.events().max(1) as f64
    );
    println!("ratio fast/literal = {:.1}", r_fast / r_lit);
}

fn params(protocol: &str, algorithm: &str, l: u64) -> RsaParams {
    RsaParams {
        lattice: l,
        protocol: protocol.into(),
        algorithm: algorithm.into(),
        theta_start: 0.80,
    }
}

fn ensemble(args: &[String]) {
    let protocol: String = arg(args, 2, "PROTOCOL");
    let l: u64 = arg(args, 3, "L");
    let t_max: f64 = arg(args, 4, "T_MAX");
    let lattices: u64 = arg(args, 5, "LATTICES");
    let threads: u64 = arg(args, 6, "THREADS");
    let p = params(&protocol, "fast", l);
    rsa::validate(&p).expect("valid parameters");
    let bins = LogBins { t_min: 1e-2, t_max, count: 70 };
    let clock = Instant::now();
    let finals: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let p = &p;
                s.spawn(move || {
                    let mut out = Vec::new();
                    for r in (w..lattices).step_by(threads as usize) {
                        let mut rng = proto::seed::realization_rng(2026, 7, r);
                        let one = Instant::now();
                        let series = rsa::simulate(p, &bins, &mut rng).expect("runs");
                        let theta = 2.0 * *series.coverage.last().unwrap() as f64 / l as f64;
                        eprintln!(
                            "  lattice {r}: θ({:.3e}) = {theta:.5} in {:.1} s",
                            bins.centre(bins.count - 1),
                            one.elapsed().as_secs_f64()
                        );
                        out.push(theta);
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let wall = clock.elapsed().as_secs_f64();
    let mean = finals.iter().sum::<f64>() / finals.len() as f64;
    println!(
        "ensemble {protocol}: {lattices} lattices, L = {l}, t_max = {t_max:e}, {threads} threads: wall {wall:.1} s; mean θ(last centre) = {mean:.5}"
    );
}

fn curve(args: &[String]) {
    let protocol: String = arg(args, 2, "PROTOCOL");
    let algorithm: String = arg(args, 3, "ALGORITHM");
    let l: u64 = arg(args, 4, "L");
    let t_max: f64 = arg(args, 5, "T_MAX");
    let lattices: u64 = arg(args, 6, "LATTICES");
    let p = params(&protocol, &algorithm, l);
    let bins = LogBins { t_min: 1e-1, t_max, count: 12 };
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
        println!("t = {c:10.3e}  θ = {mean:.5} ± {:.5} (sd {sd:.5})", sd / (n - 1.0).max(1.0).sqrt());
    }
    println!("{:.1} s", clock.elapsed().as_secs_f64());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("ratio") => ratio(&args),
        Some("ensemble") => ensemble(&args),
        Some("curve") => curve(&args),
        _ => {
            eprintln!("usage: bench_rsa ratio|ensemble|curve ... (see the source's header)");
            std::process::exit(2);
        }
    }
}
