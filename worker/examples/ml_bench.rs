//! Side-by-side benchmark and accuracy survey of `worker::numerics::mittag_leffler::ml_neg`
//! against the `mittagleffler` crate (Garrappa's algorithm), plus the data for a
//! speed–accuracy chart.
//!
//! Run: `cargo run --release -p granular-worker --example ml_bench -- [--out-dir DIR]
//!       [--reference CSV] [--n N]`  (or `scripts/bench/bench_ml.sh`).
//!
//! Writes, when `--out-dir` is given:
//! * `ml_methods.csv`: method,evaluations,coverage,max_rel_error,median_ns,mean_ns
//! * `ml_error_vs_x.csv`: alpha,x,method,reference,value,rel_error
//! * `ml_error_per_alpha.csv`: alpha,points,max_rel_error_ours,max_rel_error_crate,
//!   worst_x_ours,worst_x_crate

use mittagleffler::MittagLeffler;

use std::hint::black_box;
use std::io::Write;
use std::time::Instant;
use worker::numerics::mittag_leffler::{self as ml, methods};
use worker::numerics::waiting_time::MittagLefflerWaitingTime;

type Method = fn(f64, f64) -> Option<f64>;

fn crate_ml(alpha: f64, x: f64) -> Option<f64> {
    (-x).mittag_leffler(alpha, 1.0).map(|c| c.re)
}

fn ours(alpha: f64, x: f64) -> Option<f64> {
    Some(ml::ml_neg(alpha, x))
}

const METHODS: [(&str, Method); 7] = [
    ("composite", ours),
    ("series", methods::series),
    ("series_unchecked", methods::series_unchecked),
    ("asymptotic", methods::asymptotic),
    ("asymptotic_unchecked", methods::asymptotic_unchecked),
    ("quadrature", methods::quadrature),
    ("mittagleffler_crate", crate_ml),
];

fn rel_err(v: f64, r: f64) -> f64 {
    if r == 0.0 {
        v.abs()
    } else {
        ((v - r) / r).abs()
    }
}

/// Median over the points of the per-point cost (ns), each point timed over `reps` calls.
fn time_points(f: Method, pts: &[(f64, f64)], reps: usize) -> (f64, f64) {
    let mut per = Vec::with_capacity(pts.len());
    let t_all = Instant::now();
    for &(a, x) in pts {
        let t0 = Instant::now();
        for _ in 0..reps {
            black_box(f(black_box(a), black_box(x)));
        }
        per.push(t0.elapsed().as_nanos() as f64 / reps as f64);
    }
    let mean = t_all.elapsed().as_nanos() as f64 / (reps * pts.len()) as f64;
    per.sort_by(f64::total_cmp);
    (per[per.len() / 2], mean)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut out_dir: Option<String> = None;
    let mut reference =
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ml_reference.csv").to_string();
    let mut n = 20_000usize;
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--out-dir" => {
                out_dir = Some(args[i + 1].clone());
                i += 1;
            }
            "--reference" => {
                reference = args[i + 1].clone();
                i += 1;
            }
            "--n" => {
                n = args[i + 1].parse().expect("--n N");
                i += 1;
            }
            other => panic!("unknown argument {other}"),
        }
        i += 1;
    }

    // reference values
    let text = std::fs::read_to_string(&reference).expect("reference CSV");
    let mut refs: Vec<(f64, f64, f64)> = Vec::new();
    for line in text.lines().skip(1) {
        let mut it = line.split(',');
        let a: f64 = it.next().unwrap().parse().unwrap();
        let x: f64 = it.next().unwrap().parse().unwrap();
        let v: f64 = it.next().unwrap().parse().unwrap();
        if v.is_normal() {
            refs.push((a, x, v));
        }
    }
    println!(
        "reference: {} points with a normal value ({reference})",
        refs.len()
    );

    // random (alpha, x): alpha uniform on [0.05, 1], log10 x uniform on [-8, 12]
    let mut rng = proto::seed::realization_rng(2026, 0x4d4c, 0);
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|_| {
            let a = 0.05 + 0.95 * worker::uniform::open01(&mut rng);
            let x = 10f64.powf(-8.0 + 20.0 * worker::uniform::open01(&mut rng));
            (a, x)
        })
        .collect();

    // timing, side by side
    println!("\ntiming over {n} random points (alpha ~ U[0.05,1], log10 x ~ U[-8,12]):");
    // ours and the crate alternate in 4 rounds, so that load on the machine hits both alike;
    // each reported figure is the smallest of its rounds. (An older version of ours is
    // measured by building this example at its commit, not from a copy of its code.)
    let (mut med_ours, mut mean_ours) = (f64::INFINITY, f64::INFINITY);
    let (mut med_crate, mut mean_crate) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..4 {
        let (m, a) = time_points(ours, &pts, 16);
        med_ours = med_ours.min(m);
        mean_ours = mean_ours.min(a);
        let (m, a) = time_points(crate_ml, &pts, 4);
        med_crate = med_crate.min(m);
        mean_crate = mean_crate.min(a);
    }
    println!("  ours  : median {med_ours:8.1} ns/eval, mean {mean_ours:8.1} ns/eval");
    println!("  crate : median {med_crate:8.1} ns/eval, mean {mean_crate:8.1} ns/eval");
    println!(
        "  speedup: median {:.1}x, mean {:.1}x",
        med_crate / med_ours,
        mean_crate / mean_ours
    );

    // per-region cost of ours
    println!("\ncost of ours by region (random points):");
    for reg in [
        ml::Region::Exact,
        ml::Region::Series,
        ml::Region::Asymptotic,
        ml::Region::Quadrature,
    ] {
        let sub: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|&(a, x)| ml::ml_region(a, x) == reg)
            .collect();
        if sub.is_empty() {
            continue;
        }
        let (m, mean) = time_points(ours, &sub, 16);
        println!(
            "  {reg:?}: {:5.1}% of points, median {m:7.1} ns, mean {mean:7.1} ns",
            100.0 * sub.len() as f64 / n as f64
        );
    }

    // errors per alpha, ours and crate
    let mut alphas: Vec<f64> = refs.iter().map(|r| r.0).collect();
    alphas.dedup();
    println!("\nmax relative error per alpha against the reference (value normal):");
    println!(
        "  {:>18} {:>6} {:>11} {:>11} {:>11} {:>11}",
        "alpha", "points", "ours", "at x", "crate", "at x"
    );
    let mut per_alpha_rows = Vec::new();
    let (mut worst_ours, mut worst_crate) = (0.0f64, 0.0f64);
    for &a in &alphas {
        let mut eo = (0.0f64, 0.0);
        let mut ec = (0.0f64, 0.0);
        let mut cnt = 0;
        for &(_, x, r) in refs.iter().filter(|r| r.0 == a) {
            cnt += 1;
            let e = rel_err(ml::ml_neg(a, x), r);
            if e > eo.0 {
                eo = (e, x);
            }
            let c = crate_ml(a, x).map_or(f64::INFINITY, |v| rel_err(v, r));
            let c = if c.is_nan() { f64::INFINITY } else { c };
            if c > ec.0 {
                ec = (c, x);
            }
        }
        worst_ours = worst_ours.max(eo.0);
        worst_crate = worst_crate.max(ec.0);
        println!(
            "  {a:>18} {cnt:>6} {:>11.2e} {:>11.3e} {:>11.2e} {:>11.3e}",
            eo.0, eo.1, ec.0, ec.1
        );
        per_alpha_rows.push(format!(
            "{a},{cnt},{:e},{:e},{:e},{:e}",
            eo.0, ec.0, eo.1, ec.1
        ));
    }
    println!("  overall: ours {worst_ours:.2e}, crate {worst_crate:.2e}");

    // each method alone
    println!("\neach method alone (over the reference points where it answers):");
    println!(
        "  {:<22} {:>8} {:>11} {:>10} {:>10}",
        "method", "coverage", "max rel err", "median ns", "mean ns"
    );
    let ref_pts: Vec<(f64, f64)> = refs.iter().map(|r| (r.0, r.1)).collect();
    let mut method_rows = Vec::new();
    for (name, f) in METHODS {
        let mut answered = 0usize;
        let mut worst = 0.0f64;
        for &(a, x, r) in &refs {
            if let Some(v) = f(a, x) {
                answered += 1;
                let e = rel_err(v, r);
                worst = worst.max(if e.is_nan() { f64::INFINITY } else { e });
            }
        }
        let cov = answered as f64 / refs.len() as f64;
        let reps = if name == "mittagleffler_crate" || name.ends_with("unchecked") {
            2
        } else {
            8
        };
        let (m, mean) = time_points(f, &ref_pts, reps);
        println!(
            "  {name:<22} {:>7.1}% {worst:>11.2e} {m:>10.1} {mean:>10.1}",
            100.0 * cov
        );
        method_rows.push(format!("{name},{answered},{cov},{worst:e},{m},{mean}"));
    }

    // waiting times: cost per variate
    println!("\nMittag-Leffler waiting times (Kozubowski-Rachev), cost per variate:");
    for a in [0.3, 0.6, 0.9, 1.0] {
        let d = MittagLefflerWaitingTime::new(a, 1.0);
        let mut rng = proto::seed::realization_rng(7, 8, 9);
        let m = 2_000_000;
        let t0 = Instant::now();
        let mut s = 0.0;
        for _ in 0..m {
            s += d.sample(&mut rng).min(1e300);
        }
        black_box(s);
        let ns = t0.elapsed().as_nanos() as f64 / m as f64;
        println!("  alpha = {a}: {ns:.1} ns/variate (incl. two ChaCha20 uniforms)");
    }

    if let Some(dir) = out_dir {
        std::fs::create_dir_all(&dir).expect("create out dir");
        let mut f = std::fs::File::create(format!("{dir}/ml_methods.csv")).unwrap();
        writeln!(
            f,
            "method,evaluations,coverage,max_rel_error,median_ns,mean_ns"
        )
        .unwrap();
        for r in &method_rows {
            writeln!(f, "{r}").unwrap();
        }
        let mut f = std::fs::File::create(format!("{dir}/ml_error_per_alpha.csv")).unwrap();
        writeln!(
            f,
            "alpha,points,max_rel_error_ours,max_rel_error_crate,worst_x_ours,worst_x_crate"
        )
        .unwrap();
        for r in &per_alpha_rows {
            writeln!(f, "{r}").unwrap();
        }
        let mut f = std::fs::File::create(format!("{dir}/ml_error_vs_x.csv")).unwrap();
        writeln!(f, "alpha,x,method,reference,value,rel_error").unwrap();
        for &(a, x, r) in refs.iter().filter(|r| [0.3, 0.6, 0.9].contains(&r.0)) {
            for (name, m) in METHODS {
                if let Some(v) = m(a, x) {
                    writeln!(f, "{a},{x:e},{name},{r:e},{v:e},{:e}", rel_err(v, r)).unwrap();
                }
            }
        }
        println!("\nwrote {dir}/ml_methods.csv, ml_error_vs_x.csv, ml_error_per_alpha.csv");
    }
}
