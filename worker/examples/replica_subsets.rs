//! Fits of the Mittag-Leffler law to the mean curves of subsets of a tapping run's replicas:
//! the thesis's own procedure (a fit of the mean of 8 replicas) emulated on our larger
//! ensembles, to see where the thesis's (τ_r, α) falls among such fits
//! (`scripts/science/table_4_2_subsets.py`, figures/tapping/table-4.2/README.md).
//!
//! Reads from stdin the per-replica CSV that `scripts/science/table_4_2_rerun.sh` commits
//! (`point,replica,tap,global_density,…`; one point) and writes one CSV line per fit:
//! `subset,replicas,tau,alpha,rho_inf,delta_rho,converged,alpha_at_bound`.
//!
//! ```text
//! zcat figures/tapping/table-4.2/a-0.5.csv.gz | cargo run --release -p granular-worker \
//!     --example replica_subsets -- --size 8 --count 400 --seed 1 [--from 10] \
//!     [--weights sem|equal] [--observable global_density]
//! ```
//!
//! `--size 0` fits the whole ensemble once (with `--weights sem` it must reproduce
//! `granular fit RUN --from 10` on the run the CSV came from).
//!
//! `--prefixes K1,K2,… [--taps T1,T2,…]` instead fits, for each K and T, the first K replicas
//! (the prefix a `--target-fit` run accepts, in realization order) over taps `--from`…T, with
//! the jackknife intervals `granular fit` and `--target-fit` compute (groups: replica r in
//! batch r mod 16), and writes `replicas,taps,replica_taps,name,value,lo68,hi68,status` per
//! parameter: what a precision costs (`scripts/science/precision_cost.py`). Subsets are drawn without
//! replacement, each independently, from a ChaCha8 stream of `--seed`. The curve's time of
//! row `tap` k is k (row 0 is the packing before the first tap), as in the run files; `--weights sem`
//! weights each tap by the subset's standard error of the mean (taps where it is 0 are left
//! out, as `granular fit` does), `equal` fits unweighted (every tap σ = 1).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use std::io::{BufRead, Write};
use worker::numerics::fit::{Curve, FitOptions, Law, fit};
use worker::numerics::intervals::{Group, jackknife};

/// The run file's batches: replica r is in batch r mod 16.
const BATCHES: usize = 16;

/// `--prefixes`: the jackknife intervals of the first K replicas over taps `from`…T.
fn prefixes(args: &Args, series: &[Vec<f64>], out: &mut impl Write) -> Result<(), String> {
    let taps_run = series.iter().map(Vec::len).min().unwrap_or(0);
    let ends = if args.taps.is_empty() {
        vec![taps_run - 1]
    } else {
        args.taps.clone()
    };
    let _ = writeln!(
        out,
        "replicas,taps,replica_taps,name,value,lo68,hi68,status"
    );
    for &k in &args.prefixes {
        if k < 2 || k > series.len() {
            return Err(format!(
                "--prefixes {k}: between 2 and {} replicas",
                series.len()
            ));
        }
        for &end in &ends {
            if end >= taps_run {
                return Err(format!("--taps {end}: the run has taps 0…{}", taps_run - 1));
            }
            let rows: Vec<usize> = (0..=end).collect();
            let stats = |members: &[usize], tap: usize| {
                let n = members.len() as f64;
                let mean = members.iter().map(|&r| series[r][tap]).sum::<f64>() / n;
                let var = members
                    .iter()
                    .map(|&r| (series[r][tap] - mean).powi(2))
                    .sum::<f64>()
                    / (n - 1.0);
                (mean, (var / n).sqrt())
            };
            let all: Vec<usize> = (0..k).collect();
            let kept: Vec<usize> = rows
                .iter()
                .copied()
                .filter(|&tap| stats(&all, tap).1 > 0.0)
                .collect();
            let t: Vec<f64> = kept.iter().map(|&tap| tap as f64).collect();
            let (y, sigma): (Vec<f64>, Vec<f64>) = kept.iter().map(|&tap| stats(&all, tap)).unzip();
            let curve = Curve {
                t: &t,
                y: &y,
                sigma: &sigma,
            };
            let options = FitOptions {
                from: args.from,
                to: end as f64,
                ..FitOptions::default()
            };
            let groups: Vec<(Vec<f64>, Vec<f64>)> = (0..BATCHES.min(k))
                .map(|g| {
                    let members: Vec<usize> = (g..k).step_by(BATCHES).collect();
                    let n = members.len() as f64;
                    kept.iter()
                        .map(|&tap| {
                            let m = members.iter().map(|&r| series[r][tap]).sum::<f64>() / n;
                            (m, n)
                        })
                        .unzip()
                })
                .collect();
            let groups: Vec<Group> = groups
                .iter()
                .map(|(m, c)| Group { mean: m, count: c })
                .collect();
            let cost = k * end;
            match fit(Law::MittagLeffler, &curve, &options) {
                Ok(full) => {
                    let iv = jackknife(Law::MittagLeffler, &curve, &groups, &options, &full);
                    for p in &iv.params {
                        let _ = writeln!(
                            out,
                            "{k},{end},{cost},{},{},{},{},{}",
                            p.name,
                            p.value,
                            p.interval_68[0],
                            p.interval_68[1],
                            p.status.word()
                        );
                    }
                }
                Err(e) => {
                    for name in Law::MittagLeffler.param_names() {
                        let _ = writeln!(out, "{k},{end},{cost},{name},nan,nan,nan,undetermined");
                    }
                    eprintln!("prefix {k}, taps {end}: {e}");
                }
            }
        }
    }
    Ok(())
}

struct Args {
    prefixes: Vec<usize>,
    taps: Vec<usize>,
    size: usize,
    count: usize,
    seed: u64,
    from: f64,
    equal_weights: bool,
    observable: String,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        prefixes: Vec::new(),
        taps: Vec::new(),
        size: 8,
        count: 400,
        seed: 1,
        from: 10.0,
        equal_weights: false,
        observable: "global_density".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || it.next().ok_or(format!("{k} needs a value"));
        match k.as_str() {
            "--size" => a.size = v()?.parse().map_err(|e| format!("--size: {e}"))?,
            "--count" => a.count = v()?.parse().map_err(|e| format!("--count: {e}"))?,
            "--seed" => a.seed = v()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--from" => a.from = v()?.parse().map_err(|e| format!("--from: {e}"))?,
            "--observable" => a.observable = v()?,
            "--prefixes" | "--taps" => {
                let list = v()?
                    .split(',')
                    .map(|x| x.trim().parse::<usize>().map_err(|e| format!("{k}: {e}")))
                    .collect::<Result<Vec<_>, _>>()?;
                if k == "--prefixes" {
                    a.prefixes = list;
                } else {
                    a.taps = list;
                }
            }
            "--weights" => {
                a.equal_weights = match v()?.as_str() {
                    "sem" => false,
                    "equal" => true,
                    w => return Err(format!("--weights {w}: sem or equal")),
                }
            }
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    Ok(a)
}

/// Per replica, its series by tap.
fn read(observable: &str) -> Result<Vec<Vec<f64>>, String> {
    let stdin = std::io::stdin();
    let mut lines = stdin.lock().lines();
    let header = lines
        .next()
        .ok_or("empty input")?
        .map_err(|e| e.to_string())?;
    let cols: Vec<&str> = header.split(',').collect();
    let col = |n: &str| {
        cols.iter()
            .position(|c| *c == n)
            .ok_or(format!("no column {n}"))
    };
    let (ci, ct, cv) = (col("replica")?, col("tap")?, col(observable)?);
    let mut series: Vec<Vec<f64>> = Vec::new();
    for line in lines {
        let line = line.map_err(|e| e.to_string())?;
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|s| s.parse::<f64>().ok());
        let (Some(r), Some(t), Some(v)) = (num(ci), num(ct), num(cv)) else {
            return Err(format!("bad line: {line}"));
        };
        let (r, t) = (r as usize, t as usize);
        if series.len() <= r {
            series.resize(r + 1, Vec::new());
        }
        if series[r].len() != t {
            return Err(format!("replica {r}: tap {t} out of order"));
        }
        series[r].push(v);
    }
    Ok(series)
}

/// A uniformly random `k`-subset of 0..n (partial Fisher–Yates).
fn subset(rng: &mut ChaCha8Rng, n: usize, k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in 0..k {
        let j = i + (rng.next_u64() % (n - i) as u64) as usize;
        idx.swap(i, j);
    }
    idx.truncate(k);
    idx.sort_unstable();
    idx
}

fn main() -> std::process::ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("replica_subsets: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let series = match read(&args.observable) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("replica_subsets: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    if !args.prefixes.is_empty() {
        return match prefixes(&args, &series, &mut std::io::stdout().lock()) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("replica_subsets: {e}");
                std::process::ExitCode::from(2)
            }
        };
    }
    let n = series.len();
    let taps = series.iter().map(Vec::len).min().unwrap_or(0);
    if args.size > n || n == 0 {
        eprintln!("replica_subsets: --size {} of {n} replicas", args.size);
        return std::process::ExitCode::from(2);
    }
    let mut rng = {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&args.seed.to_le_bytes());
        ChaCha8Rng::from_seed(key)
    };
    let options = FitOptions {
        from: args.from,
        ..FitOptions::default()
    };
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "subset,replicas,tau,alpha,rho_inf,delta_rho,converged,alpha_at_bound"
    );
    let draws = if args.size == 0 { 1 } else { args.count };
    for s in 0..draws {
        let members: Vec<usize> = if args.size == 0 {
            (0..n).collect()
        } else {
            subset(&mut rng, n, args.size)
        };
        let k = members.len() as f64;
        let (mut t, mut y, mut sigma) = (Vec::new(), Vec::new(), Vec::new());
        for tap in 0..taps {
            let v: Vec<f64> = members.iter().map(|&r| series[r][tap]).collect();
            let mean = v.iter().sum::<f64>() / k;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1.0);
            let sem = (var / k).sqrt();
            let sd = if args.equal_weights { 1.0 } else { sem };
            if !(sd > 0.0) {
                continue;
            }
            t.push(tap as f64);
            y.push(mean);
            sigma.push(sd);
        }
        let curve = Curve {
            t: &t,
            y: &y,
            sigma: &sigma,
        };
        let names: Vec<String> = members.iter().map(usize::to_string).collect();
        match fit(Law::MittagLeffler, &curve, &options) {
            Ok(f) => {
                let p = |name: &str| f.params.iter().find(|p| p.name == name);
                let v = |name: &str| p(name).map_or(f64::NAN, |p| p.value);
                let _ = writeln!(
                    out,
                    "{s},{},{},{},{},{},{},{}",
                    names.join(" "),
                    v("tau"),
                    v("alpha"),
                    v("rho_inf"),
                    v("delta_rho"),
                    f.converged,
                    p("alpha").is_some_and(|p| p.at_bound.is_some())
                );
            }
            Err(e) => {
                let _ = writeln!(out, "{s},{},nan,nan,nan,nan,false,false", names.join(" "));
                eprintln!("subset {s}: {e}");
            }
        }
    }
    std::process::ExitCode::SUCCESS
}
