//! The tapping model's science runs outside the runtime: per-tap records of replicas with every
//! density estimator side by side (the bulk estimator of `packing`, the first version's centre
//! count in the same window, the global N·πd²/4/(W·h), and
//! the disk area over the area of the closed Voronoi cells), the stopping counts, and the
//! thread CPU time per tap; and the same estimators applied to the thesis's program's packings
//! (its `finals.txt`), so both engines are measured with one ruler.
//!
//! Usage:
//!   `tapping_study run a|b XI_PERCENT REPLICAS TAPS [key=value ...]` — CSV on stdout, one row
//!     per (replica, tap); keys: `seed` (default 1), `stop_speed2`, `stop_rate_factor`,
//!     `floor_kick`, `disks`. Replicas run in parallel on the rayon pool
//!     (`RAYON_NUM_THREADS`), replica r on stream `realization_rng(seed, 0x57d, r)`.
//!   `tapping_study peer FINALS_TXT [DISKS]` — CSV on stdout, one row per tap of the program's
//!     output (its tap 0 is the initial pouring), with the fraction of disks it stopped by each
//!     criterion (its codes: 0 small kinetic energy, 1 failed separation, 2 collision rate).
//!
//! Timing is the CPU time of the thread that ran the tap (/proc/thread-self/stat, 10 ms ticks):
//! other load on the machine disturbs it far less than the wall clock.

use rayon::prelude::*;
use worker::models::tapping::{Replica, TapParameters, TapRecord, WIDTH, packing};
use worker::structure::{self, Container, Disk, StructureParameters};

/// CPU time (user + system) of the calling thread in seconds (Linux).
fn thread_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// Disk area of the closed Voronoi cells over their area (NaN if the analysis refuses).
fn voronoi_density(centres: &[[f64; 2]], d: f64) -> f64 {
    let disks: Vec<Disk> = centres.iter().map(|&[x, y]| Disk { x, y, d }).collect();
    let params = StructureParameters {
        overlap_tolerance: 1e-3,
        ..StructureParameters::default()
    };
    structure::analyze(&disks, Some(&Container::tapping_box(WIDTH)), &params)
        .map_or(f64::NAN, |s| s.summary.packing_fraction)
}

/// The density estimators and the height of a packing.
fn estimators(centres: &[[f64; 2]], d: f64) -> [f64; 5] {
    let h = packing::height(centres, d, WIDTH);
    [
        packing::bulk_density(centres, d, WIDTH, h),
        packing::window_count_density(centres, d, WIDTH, h),
        packing::global_density(centres.len(), d, WIDTH, h),
        voronoi_density(centres, d),
        h,
    ]
}

const HEADER: &str = "replica,tap,bulk,count,global,voronoi,height,collisions,by_speed,by_rate,by_lift,by_cap,lifted,cpu_s";

fn row(rep: u64, tap: u64, disks: &[[f64; 2]], d: f64, r: &TapRecord, cpu: f64) -> String {
    let [bulk, count, global, vor, h] = estimators(disks, d);
    format!(
        "{rep},{tap},{bulk:.6},{count:.6},{global:.6},{vor:.6},{h:.6},{},{},{},{},{},{},{cpu:.3}",
        r.counters.collisions,
        r.counters.stopped_by_speed,
        r.counters.stopped_by_rate,
        r.counters.stopped_by_lift,
        r.counters.stopped_by_cap,
        r.counters.lifts
    )
}

fn run(args: &[String]) {
    let mut p = match args.first().map(String::as_str) {
        Some("a") => TapParameters::type_a(),
        Some("b") => TapParameters::type_b(),
        other => panic!("type {other:?}: a or b"),
    };
    let xi: f64 = args.get(1).expect("XI_PERCENT").parse::<f64>().expect("xi") / 100.0;
    let replicas: u64 = args.get(2).expect("REPLICAS").parse().expect("replicas");
    let taps: u64 = args.get(3).expect("TAPS").parse().expect("taps");
    let mut seed = 1u64;
    for kv in &args[4..] {
        let (k, v) = kv.split_once('=').expect("key=value");
        match k {
            "seed" => seed = v.parse().expect("seed"),
            "stop_speed2" => p.stop_speed2 = v.parse().expect("stop_speed2"),
            "stop_rate_factor" => p.stop_rate_factor = v.parse().expect("stop_rate_factor"),
            "floor_kick" => p.floor_kick = v.parse().expect("floor_kick"),
            "disks" => p.disks = v.parse().expect("disks"),
            other => panic!("unknown key {other}"),
        }
    }
    let rows: Vec<Vec<String>> = (0..replicas)
        .into_par_iter()
        .map(|rep| {
            let mut rng = proto::seed::realization_rng(seed, 0x57d, rep);
            let c0 = thread_cpu_seconds();
            let (mut replica, first) = Replica::new(&p, xi, &mut rng).expect("initial packing");
            let d = replica.diameter();
            let mut out = vec![row(
                rep,
                0,
                replica.disks(),
                d,
                &first,
                thread_cpu_seconds() - c0,
            )];
            for t in 1..=taps {
                let c0 = thread_cpu_seconds();
                let r = replica.tap(&p, xi, &mut rng).expect("tap");
                let cpu = thread_cpu_seconds() - c0;
                out.push(row(rep, t, replica.disks(), d, &r, cpu));
            }
            out
        })
        .collect();
    println!("{HEADER}");
    for r in rows.iter().flatten() {
        println!("{r}");
    }
}

fn peer(args: &[String]) {
    let path = args.first().expect("FINALS_TXT");
    let n: usize = args.get(1).map_or(1000, |s| s.parse().expect("disks"));
    let d = TapParameters {
        disks: n,
        ..TapParameters::type_a()
    }
    .diameter();
    let text = std::fs::read_to_string(path).expect("read finals.txt");
    println!("tap,bulk,count,global,voronoi,height,frac_speed,frac_lift,frac_rate");
    let mut tap: Option<u64> = None;
    let mut centres = Vec::new();
    let mut codes = [0u64; 3];
    let flush = |tap: Option<u64>, centres: &mut Vec<[f64; 2]>, codes: &mut [u64; 3]| {
        if let Some(t) = tap
            && centres.len() == n
        {
            let [bulk, count, global, vor, h] = estimators(centres, d);
            let f = |c: u64| c as f64 / n as f64;
            println!(
                "{t},{bulk:.6},{count:.6},{global:.6},{vor:.6},{h:.6},{:.4},{:.4},{:.4}",
                f(codes[0]),
                f(codes[1]),
                f(codes[2])
            );
        }
        centres.clear();
        *codes = [0; 3];
    };
    for line in text.lines() {
        let line = line.trim();
        if let Some(t) = line.strip_suffix(':') {
            flush(tap, &mut centres, &mut codes);
            tap = t.parse().ok();
        } else if let Some((xy, code)) = line.split_once(')') {
            let (x, y) = xy.split_once(',').expect("x,y");
            centres.push([x.parse().expect("x"), y.parse().expect("y")]);
            if let Ok(c) = code.trim().parse::<usize>()
                && c < 3
            {
                codes[c] += 1;
            }
        }
    }
    flush(tap, &mut centres, &mut codes);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("run") => run(&args[1..]),
        Some("peer") => peer(&args[1..]),
        _ => eprintln!("usage: tapping_study run a|b XI% REPLICAS TAPS [k=v..] | peer FINALS [N]"),
    }
}
