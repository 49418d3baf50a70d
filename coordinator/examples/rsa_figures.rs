//! Analyses of reversible dimer RSA (SPEC §2) in the manner of the thesis's figures of ch. 9, at
//! reduced size (small L, few lattices, short t; printed in the summary), pooled over several
//! runs: the sweeps a single `granular report` of one run cannot hold.
//!
//! `cargo run --release -p granular --example rsa_figures -- [OPTIONS]` (see
//! `scripts/rsa_figures.sh`) runs `granular run rsa` for four sweeps (constant P_des below and
//! above 0.01; thesis-form and adapted time-dependent protocols, the latter with a
//! density-controlled protocol whose P_1, P_2, λ are refitted to the constant sweeps), reads
//! them back with the run-file reader, and writes the report of all their points (the analyses
//! of `coordinator::ops::report::rsa`: θ(t), crossings, t_θ(P_des) with γ, P_min(θ) with its
//! exponential fit, protocols against the best constant P_des) into the output directory, as
//! SVG, PNG and `index.html`, and the tables as `summary.txt`.
//!
//! Options: `--granular PATH` (default `target/release/granular`), `--out DIR` (default
//! `figures/rsa`), `--work DIR` for the run files (default `target/rsa_figures`), `--lattice L`,
//! `--lattices K`, `--t-long T`, `--t-short T`, `--workers W`, `--seed S`, and `--reuse` to read
//! existing run files instead of running again (same options assumed).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;

use coordinator::ops::report::rsa::{self, RsaPoint};
use coordinator::ops::report::{Report, open_run};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Left edge of the first time bin.
const T_MIN: f64 = 0.1;
/// Time bins per decade (the same edges in every run, so curves share their t).
const BINS_PER_DECADE: f64 = 10.0;
/// Constant P_des below 0.01 (long runs).
const SMALL_P: [f64; 10] = [
    0.0005, 0.0007, 0.001, 0.0015, 0.002, 0.003, 0.004, 0.005, 0.006, 0.008,
];
/// Constant P_des from 0.01 up (these equilibrate early: short runs).
const LARGE_P: [f64; 9] = [0.01, 0.0125, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.06];

struct Options {
    granular: PathBuf,
    out: PathBuf,
    work: PathBuf,
    lattice: u64,
    lattices: u64,
    t_long: f64,
    t_short: f64,
    workers: u32,
    seed: u64,
    reuse: bool,
}

impl Options {
    fn parse() -> Res<Options> {
        let mut o = Options {
            granular: PathBuf::from("target/release/granular"),
            out: PathBuf::from("figures/rsa"),
            work: PathBuf::from("target/rsa_figures"),
            lattice: 20_000,
            lattices: 16,
            t_long: 1e5,
            t_short: 1e4,
            workers: 2,
            seed: 1,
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
                "--t-long" => o.t_long = v.parse()?,
                "--t-short" => o.t_short = v.parse()?,
                "--workers" => o.workers = v.parse()?,
                "--seed" => o.seed = v.parse()?,
                other => return Err(format!("unknown option {other}").into()),
            }
        }
        Ok(o)
    }

    fn sizes(&self) -> String {
        format!(
            "reduced size: L = {}, {} lattices per protocol, t ≤ {:e} (P_des < 0.01 and slow \
             protocols) or ≤ {:e} (P_des ≥ 0.01, thesis-form step/linear); thesis: L = 1e5, \
             100 lattices, t = 1e5; seed {}, algorithm fast",
            self.lattice, self.lattices, self.t_long, self.t_short, self.seed
        )
    }
}

/// Runs (or, with `--reuse`, reads) one sweep; its points in protocol order.
fn sweep(
    o: &Options,
    name: &str,
    protocols: &[String],
    t_max: f64,
    theta_start: f64,
) -> Res<Vec<RsaPoint>> {
    std::fs::create_dir_all(&o.work)?;
    let file = o.work.join(format!("{name}.mcap"));
    let bins = ((t_max / T_MIN).log10() * BINS_PER_DECADE).round() as u64;
    if !(o.reuse && file.exists()) {
        let started = std::time::Instant::now();
        let mut cmd = Command::new(&o.granular);
        cmd.args(["run", "rsa", "--algorithm", "fast", "--quiet", "--force"])
            .args(["--lattice", &o.lattice.to_string()])
            .args(["--lattices", &o.lattices.to_string()])
            .args(["--t-max", &t_max.to_string(), "--t-min", &T_MIN.to_string()])
            .args(["--bins", &bins.to_string()])
            .args(["--theta-start", &theta_start.to_string()])
            .args(["--seed", &o.seed.to_string()])
            .args(["--workers", &o.workers.to_string()])
            .arg("--out")
            .arg(&file);
        for p in protocols {
            cmd.args(["--protocol", p]);
        }
        let status = cmd.stdout(std::process::Stdio::null()).status()?;
        if !status.success() {
            return Err(format!("granular run for `{name}` failed: {status}").into());
        }
        eprintln!(
            "run {name}: {} protocols, t_max {t_max:e}, θ_start {theta_start}: {:.1} s",
            protocols.len(),
            started.elapsed().as_secs_f64()
        );
    }
    let run = open_run(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let points = rsa::points_of(&run);
    if points.len() != protocols.len() {
        return Err(format!(
            "{name}: {} points for {} protocols",
            points.len(),
            protocols.len()
        )
        .into());
    }
    Ok(points)
}

fn main() -> Res<()> {
    let o = Options::parse()?;
    std::fs::create_dir_all(&o.out)?;
    let started = std::time::Instant::now();
    let sizes = o.sizes();
    let consts = |ps: &[f64]| -> Vec<String> { ps.iter().map(|p| format!("const:{p}")).collect() };
    let mut points = sweep(&o, "const_small", &consts(&SMALL_P), o.t_long, 0.87)?;
    points.extend(sweep(
        &o,
        "const_large",
        &consts(&LARGE_P),
        o.t_short,
        0.87,
    )?);

    // The density-controlled protocol with P_1, P_2, λ refitted to this model's P_min(θ).
    let constant: Vec<(f64, &RsaPoint)> = points
        .iter()
        .filter_map(|p| p.constant.map(|c| (c, p)))
        .collect();
    let refined: Vec<(f64, f64)> = rsa::p_min_levels(&constant, &rsa::levels())
        .iter()
        .filter_map(|l| l.p_refined.map(|p| (l.theta, p)))
        .collect();
    // The exponential may be undetermined (best λ on the edge of its range: the levels are
    // as well described by a straight line); then the density protocol is left out.
    let density = rsa::fit_p_min(&refined).map(|fit| {
        let [p1, p2, lambda] = fit.params;
        format!(
            "density:{p1:.6e},{p2:.6e},{lambda:.6e},{:.6e}",
            fit.at(0.88).clamp(0.0, 1.0)
        )
    });
    let density_note = match &density {
        Some(d) => format!("density (refit to the constant sweeps) = {d}"),
        None => format!(
            "density protocol left out: P_min(θ) = P1 + P2·exp(−λθ) is not determined by the {} refined levels (best λ on the edge of [1e-2, 1e4])",
            refined.len()
        ),
    };
    eprintln!("{density_note}");
    // Thesis form (0.05 → 0.01): θ_eq(0.05) = 0.844 is below jamming here, so the stepwise
    // start θ^(I) is set below it (0.80) or it would never fire.
    let thesis_form: Vec<String> = [
        "step:0.05..0.01/0.005@25",
        "step:0.05..0.01/0.005@100",
        "linear:0.05..0.01@12+0",
        "linear:0.05..0.01@12+1000",
    ]
    .map(String::from)
    .to_vec();
    // Adapted to this convention (towards P_des = 0.001, θ_eq = 0.978), start θ^(I) = 0.87.
    let mut adapted: Vec<String> = vec![
        "step:0.02..0.002/0.002@200".into(),
        "step:0.02..0.002/0.002@1000".into(),
        "linear:0.02..0.001@12+2000".into(),
        "linear:0.02..0.001@12+20000".into(),
    ];
    adapted.extend(density);
    points.extend(sweep(
        &o,
        "protocols_thesis_form",
        &thesis_form,
        o.t_short,
        0.80,
    )?);
    points.extend(sweep(&o, "protocols_adapted", &adapted, o.t_long, 0.87)?);

    let report = Report {
        title: "Reversible dimer RSA: thesis ch. 9 analogues, pooled sweeps".into(),
        provenance: vec![
            sizes.clone(),
            "thesis-form protocols: θ_start = 0.80 (θ_eq(0.05) = 0.844 < 0.87 here); others 0.87"
                .into(),
            density_note,
        ],
        sections: rsa::sections_of(&points),
    };
    report.write(&o.out)?;
    let mut summary = format!("# reversible dimer RSA, thesis ch. 9 analogues\n# {sizes}\n");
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
        "\n# total {:.1} s; figures and index.html in {}",
        started.elapsed().as_secs_f64(),
        o.out.display()
    );
    print!("{summary}");
    Ok(())
}
