//! Chapter 9 of the thesis (reversible dimer RSA, docs/rsa.md#analyses) reproduced: the sweeps
//! behind its figures and tables, run through `granular run rsa` and pooled into one
//! `granular report`.
//!
//! `cargo run --release -p granular --example rsa_figures -- [OPTIONS]` (see
//! `scripts/science/rsa_figures.sh` and the `rsa` stage of `scripts/science/reproduce-thesis.sh`) runs, in the
//! `thesis` convention (the default) at L sites and K lattices per protocol:
//! - `const_zero`: P_des = 0 to t = 100 (the jamming coverage);
//! - `const_small`: P_des = 0.0010, 0.0015, …, 0.0095 to t = 10^5 (table 9.2.1's first column,
//!   the small P_des of t_θ ∝ P_des^(−γ) and of P_min(θ));
//! - `const_mid`: P_des = 0.010, 0.015, 0.020 to t = 5·10^4; `const_large`: 0.025, …, 0.050 to
//!   t = 10^4 (the rest of table 9.2.1; these settle sooner);
//! - `const_pb`: P_des = 0.06, …, 0.14 to t = 10^3 (where θ_eq crosses θ_jam: P_des^B);
//! - `protocols_step`: 0.050 → 0.010 in steps of 0.005 every Δt_c = 10, 25, 50, 75, 100 from
//!   θ_start = 0.88 (9.2.1), to t = 10^4; `protocols_linear`: 0.050 → 0.010 linearly from
//!   t_1 = 12 over Δt = 0, 100, 10^3, 10^4 (9.2.2), to t = 3·10^4;
//! - `protocols_density`: the density-controlled protocol with the thesis's P_1, P_2, λ
//!   (9.2.3), and `protocols_refit`: the same with the constants refitted to this run's
//!   P_min(θ) (written to `refit.txt` in the work directory once the constant sweeps are
//!   whole, and reused), both to t = 10^5;
//! - `const_long`: P_des = 0.0010, …, 0.0035 to t = 10^7 at `--long-lattice` sites (default
//!   2·10^4) and `--long-lattices` lattices (default 10): where the small P_des settle, which
//!   t = 10^5 does not show;
//! - `const_b`: P_des = 0.13, 0.135, 0.14 to t = 10^4, where θ_eq crosses θ_jam (P_des^B), which
//!   `const_pb` reaches only unsettled;
//! - and in the `text` convention, at `--text-lattices` lattices: `text_small` (P_des = 0,
//!   0.001, 0.003, 0.01 to t = 10^5) and `text_large` (0.03, 0.05 to 10^4), for the curves
//!   shown beside the thesis convention's.
//!
//! The report (`coordinator::ops::report::build_pooled`, what `granular report A.mcap B.mcap …`
//! writes) goes into the output directory as SVG, PNG and `index.html`; its tables also go to
//! stdout (`scripts/science/rsa_figures.sh` keeps them as `summary.txt`). Time bins: 10 per decade from
//! t = 0.1. Runs of different length are compared on interpolated times (crossings) or on the
//! coverage levels (t_θ).
//!
//! Options: `--granular PATH` (default `target/release/granular`), `--out DIR` (default
//! `figures/rsa`), `--work DIR` for the run files (default `target/rsa_figures`), `--lattice L`
//! (default 10^5), `--lattices K` (default 100), `--text-lattices K` (default 25),
//! `--long-lattice L` and `--long-lattices K` (defaults 2·10^4 and 10), `--scale F`
//! (every run's t_max times F, for quick checks; default 1), `--workers W`, `--seed S`,
//! `--shards N` (run each sweep as N shards, `granular run --shard i/N`, merged with `granular
//! merge`: a sweep's lattices arrive in N instalments), and `--reuse` to run nothing and read
//! the run files there (merging whatever shard files are complete, `--allow-partial`). Without
//! `--reuse`, a sweep whose run file is already complete (every lattice of every point) is not
//! run again, so a stopped chapter continues where it stopped.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use coordinator::ops::report::rsa::points_of;
use coordinator::ops::report::{RunData, build_pooled, open_run};
use worker::analysis::rsa::{self, RsaPoint};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Left edge of the first time bin.
const T_MIN: f64 = 0.1;
/// Time bins per decade (the same edges in every run that ends on a decade).
const BINS_PER_DECADE: f64 = 10.0;

struct Options {
    granular: PathBuf,
    out: PathBuf,
    work: PathBuf,
    lattice: u64,
    lattices: u64,
    text_lattices: u64,
    long_lattice: u64,
    long_lattices: u64,
    scale: f64,
    workers: u32,
    seed: u64,
    shards: u32,
    reuse: bool,
}

impl Options {
    fn parse() -> Res<Options> {
        let mut o = Options {
            granular: PathBuf::from("target/release/granular"),
            out: PathBuf::from("figures/rsa"),
            work: PathBuf::from("target/rsa_figures"),
            lattice: 100_000,
            lattices: 100,
            text_lattices: 25,
            long_lattice: 20_000,
            long_lattices: 10,
            scale: 1.0,
            workers: 2,
            seed: 1,
            shards: 1,
            reuse: false,
        };
        let mut args = std::env::args().skip(1);
        while let Some(a) = args.next() {
            if a == "--reuse" {
                o.reuse = true;
                continue;
            }
            let v = args.next().ok_or_else(|| format!("{a} needs a value"))?;
            match a.as_str() {
                "--granular" => o.granular = v.into(),
                "--out" => o.out = v.into(),
                "--work" => o.work = v.into(),
                "--lattice" => o.lattice = v.parse()?,
                "--lattices" => o.lattices = v.parse()?,
                "--text-lattices" => o.text_lattices = v.parse()?,
                "--long-lattice" => o.long_lattice = v.parse()?,
                "--long-lattices" => o.long_lattices = v.parse()?,
                "--scale" => o.scale = v.parse()?,
                "--workers" => o.workers = v.parse()?,
                "--seed" => o.seed = v.parse()?,
                "--shards" => o.shards = v.parse()?,
                other => return Err(format!("unknown option {other}").into()),
            }
        }
        if o.shards == 0 {
            return Err("--shards must be ≥ 1".into());
        }
        Ok(o)
    }
}

/// One `granular run rsa` of the chapter: protocols sharing a convention, an end and θ_start.
struct Sweep {
    name: &'static str,
    convention: &'static str,
    protocols: Vec<String>,
    t_max: f64,
    theta_start: f64,
    /// Lattice sites, when not `--lattice`.
    sites: Option<u64>,
}

impl Sweep {
    fn new(name: &'static str, t_max: f64, theta_start: f64, protocols: Vec<String>) -> Sweep {
        Sweep {
            name,
            convention: "thesis",
            protocols,
            t_max,
            theta_start,
            sites: None,
        }
    }

    fn sites(mut self, sites: u64) -> Sweep {
        self.sites = Some(sites);
        self
    }

    fn text(mut self) -> Sweep {
        self.convention = "text";
        self
    }
}

fn consts(ps: &[f64]) -> Vec<String> {
    ps.iter().map(|p| format!("const:{p}")).collect()
}

/// `granular run rsa` for one sweep (one shard of it, if `shard` is given) into `file`.
fn run(o: &Options, s: &Sweep, lattices: u64, shard: Option<(u32, u32)>, file: &Path) -> Res<()> {
    let t_max = s.t_max * o.scale;
    let bins = ((t_max / T_MIN).log10() * BINS_PER_DECADE).round().max(1.0) as u64;
    let started = std::time::Instant::now();
    let mut cmd = Command::new(&o.granular);
    cmd.args(["run", "rsa", "--convention", s.convention])
        .args(["--algorithm", "fast", "--quiet", "--force"])
        .args(["--lattice", &s.sites.unwrap_or(o.lattice).to_string()])
        .args(["--lattices", &lattices.to_string()])
        .args(["--t-max", &t_max.to_string(), "--t-min", &T_MIN.to_string()])
        .args(["--bins", &bins.to_string()])
        .args(["--theta-start", &s.theta_start.to_string()])
        .args(["--seed", &o.seed.to_string()])
        .args(["--workers", &o.workers.to_string()])
        .arg("--out")
        .arg(file);
    if let Some((i, n)) = shard {
        cmd.args(["--shard", &format!("{i}/{n}")]);
    }
    for p in &s.protocols {
        cmd.args(["--protocol", p]);
    }
    let status = cmd.stdout(std::process::Stdio::null()).status()?;
    if !status.success() {
        return Err(format!("granular run for `{}` failed: {status}", s.name).into());
    }
    eprintln!(
        "run {}{}: {} protocols ({}), t_max {t_max:e}: {:.1} s",
        s.name,
        shard.map_or(String::new(), |(i, n)| format!(" shard {i}/{n}")),
        s.protocols.len(),
        s.convention,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Whether `file` is a finished run holding all `lattices` of every point (a run stopped by a
/// signal also ends its file properly, with the units it had committed).
fn complete(file: &Path, lattices: u64) -> bool {
    open_run(file)
        .is_ok_and(|r| r.file.complete && points_of(&r).iter().all(|p| p.lattices == lattices))
}

/// The lattices of shard `i` of `n` of a sweep of `lattices` (`granular run --shard`'s block).
fn shard_lattices(lattices: u64, i: u32, n: u32) -> u64 {
    lattices * u64::from(i + 1) / u64::from(n) - lattices * u64::from(i) / u64::from(n)
}

/// Runs (or, with `--reuse`, reads) one sweep and returns its run file; with `--reuse`, a
/// sweep that has no file yet is left out (None) with a note on stderr.
fn sweep(o: &Options, s: &Sweep, lattices: u64) -> Res<Option<RunData>> {
    std::fs::create_dir_all(&o.work)?;
    let file = o.work.join(format!("{}.mcap", s.name));
    let shard_file = |i: u32| o.work.join(format!("{}.shard{i}.mcap", s.name));
    if o.shards > 1 {
        let whole = |i: u32| complete(&shard_file(i), shard_lattices(lattices, i, o.shards));
        if !o.reuse {
            for i in 0..o.shards {
                if !whole(i) {
                    run(o, s, lattices, Some((i, o.shards)), &shard_file(i))?;
                }
            }
        }
        let done: Vec<PathBuf> = (0..o.shards)
            .filter(|&i| whole(i))
            .map(shard_file)
            .collect();
        if !done.is_empty() {
            let status = Command::new(&o.granular)
                .arg("merge")
                .args(&done)
                .args(["--allow-partial", "--force", "--out"])
                .arg(&file)
                .stdout(std::process::Stdio::null())
                .status()?;
            if !status.success() {
                return Err(format!("granular merge for `{}` failed: {status}", s.name).into());
            }
        }
    } else if !o.reuse && !complete(&file, lattices) {
        run(o, s, lattices, None, &file)?;
    }
    match open_run(&file) {
        Ok(data) => Ok(Some(data)),
        Err(e) if o.reuse => {
            eprintln!("{}: left out ({e})", s.name);
            Ok(None)
        }
        Err(e) => Err(format!("{}: {e}", file.display()).into()),
    }
}

fn main() -> Res<()> {
    let o = Options::parse()?;
    std::fs::create_dir_all(&o.out)?;
    let started = std::time::Instant::now();
    let small: Vec<f64> = (0..18).map(|n| f64::from(10 + 5 * n) / 10_000.0).collect();
    let constant_sweeps = [
        Sweep::new("const_zero", 100.0, 0.87, consts(&[0.0])),
        Sweep::new("const_small", 1e5, 0.87, consts(&small)),
        Sweep::new("const_mid", 5e4, 0.87, consts(&[0.01, 0.015, 0.02])),
        Sweep::new(
            "const_large",
            1e4,
            0.87,
            consts(&[0.025, 0.03, 0.035, 0.04, 0.045, 0.05]),
        ),
        Sweep::new(
            "const_pb",
            1e3,
            0.87,
            consts(&[0.06, 0.07, 0.08, 0.09, 0.1, 0.11, 0.12, 0.13, 0.14]),
        ),
    ];
    let mut runs: Vec<(String, RunData)> = Vec::new();
    for s in &constant_sweeps {
        if let Some(r) = sweep(&o, s, o.lattices)? {
            runs.push((format!("{}.mcap", s.name), r));
        }
    }

    // The density-controlled protocol with P_1, P_2, λ refitted to this run's P_min(θ), fixed
    // in refit.txt once computed (it names the protocol, hence its seeds).
    let refit_file = o.work.join("refit.txt");
    let refit = match std::fs::read_to_string(&refit_file) {
        Ok(text) => Some(text.trim().to_string()),
        Err(_) => {
            let points: Vec<RsaPoint> = runs.iter().flat_map(|r| points_of(&r.1)).collect();
            let constant: Vec<(f64, &RsaPoint)> = points
                .iter()
                .filter_map(|p| p.constant.map(|c| (c, p)))
                .collect();
            let refined: Vec<(f64, f64)> = rsa::p_min_levels(&constant, &rsa::levels())
                .iter()
                .filter_map(|l| l.p_refined.map(|p| (l.theta, p)))
                .collect();
            let density = rsa::fit_p_min(rsa::falling_branch(&refined)).map(|fit| {
                let [p1, p2, lambda] = fit.params;
                format!("density:{p1:.6e},{p2:.6e},{lambda:.6e},0.06")
            });
            // fixed only from the whole constant sweeps (not from a partial merge of shards)
            let whole = runs.len() == constant_sweeps.len()
                && points.iter().all(|p| p.lattices == o.lattices);
            if let Some(d) = density.as_ref().filter(|_| whole) {
                std::fs::write(&refit_file, format!("{d}\n"))?;
            }
            density
        }
    };
    let refit_note = match &refit {
        Some(d) => format!("density protocol refitted to this run's P_min(θ): {d}"),
        None => "density protocol with refitted constants left out: P_min(θ) = P1 + \
                 P2·exp(−λθ) is not determined by the refined levels"
            .to_string(),
    };
    eprintln!("{refit_note}");
    let mut protocol_sweeps = vec![
        Sweep::new(
            "protocols_step",
            1e4,
            0.88,
            [10, 25, 50, 75, 100]
                .iter()
                .map(|dt| format!("step:0.05..0.01/0.005@{dt}"))
                .collect(),
        ),
        Sweep::new(
            "protocols_linear",
            3e4,
            0.88,
            [0, 100, 1000, 10000]
                .iter()
                .map(|dt| format!("linear:0.05..0.01@12+{dt}"))
                .collect(),
        ),
        Sweep::new("protocols_density", 1e5, 0.88, vec!["density".into()]),
    ];
    if let Some(d) = refit {
        protocol_sweeps.push(Sweep::new("protocols_refit", 1e5, 0.88, vec![d]));
    }
    for s in &protocol_sweeps {
        if let Some(r) = sweep(&o, s, o.lattices)? {
            runs.push((format!("{}.mcap", s.name), r));
        }
    }
    // Where do the small P_des settle? Runs a hundred times longer, on smaller lattices.
    let long = Sweep::new("const_long", 1e7, 0.87, consts(&small[..6])).sites(o.long_lattice);
    if let Some(r) = sweep(&o, &long, o.long_lattices)? {
        runs.push(("const_long.mcap".into(), r));
    }
    // Where θ_eq crosses θ_jam: the P_des around it ten times longer than in const_pb.
    let b = Sweep::new("const_b", 1e4, 0.87, consts(&[0.13, 0.135, 0.14]));
    if let Some(r) = sweep(&o, &b, o.lattices)? {
        runs.push(("const_b.mcap".into(), r));
    }
    let text_sweeps = [
        Sweep::new("text_small", 1e5, 0.87, consts(&[0.0, 0.001, 0.003, 0.01])).text(),
        Sweep::new("text_large", 1e4, 0.87, consts(&[0.03, 0.05])).text(),
    ];
    for s in &text_sweeps {
        if let Some(r) = sweep(&o, s, o.text_lattices)? {
            runs.push((format!("{}.mcap", s.name), r));
        }
    }

    let named: Vec<(String, &RunData)> = runs.iter().map(|(n, r)| (n.clone(), r)).collect();
    let mut report = build_pooled(&named, coordinator::cli::models::REPORTS)?;
    report.title = "Reversible dimer RSA: thesis ch. 9 reproduced".into();
    report.provenance.insert(
        0,
        format!(
            "L = {}, {} lattices per protocol (thesis: L = 1e5, 100 lattices), {} per protocol \
             in the text convention; t_max × {}; seed {}; algorithm fast",
            o.lattice, o.lattices, o.text_lattices, o.scale, o.seed
        ),
    );
    report.provenance.push(refit_note);
    report.write(&o.out)?;
    let mut summary = format!("# {}\n", report.title);
    for p in &report.provenance {
        let _ = writeln!(summary, "# {p}");
    }
    for s in &report.sections {
        let _ = writeln!(summary, "\n## {}", s.title);
        for n in &s.notes {
            let _ = writeln!(summary, "{n}");
        }
        for c in &s.comparisons {
            let _ = writeln!(
                summary,
                "{}: {}   [{}]",
                c.quantity, c.this_run, c.reference
            );
        }
    }
    let _ = writeln!(
        summary,
        "\n# report built in {:.1} s (runs included when not --reuse); figures and index.html in {}",
        started.elapsed().as_secs_f64(),
        o.out.display()
    );
    print!("{summary}");
    Ok(())
}
