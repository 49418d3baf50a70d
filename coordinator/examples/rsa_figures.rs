//! Analyses of reversible dimer RSA (SPEC §2) in the manner of the thesis's figures of ch. 9, as
//! tables and charts, at reduced size (small L, few lattices, short t; printed with every table).
//!
//! `cargo run --release -p granular --example rsa_figures -- [OPTIONS]` (see `scripts/rsa_figures.sh`)
//! runs the `granular` binary for a few sweeps, reads them back with `granular inspect --json`,
//! and writes into the output directory:
//! 1. `theta_t_const` — θ(t) at constant P_des, and `crossings.txt`, where curves of different
//!    P_des cross;
//! 2. `t_theta_vs_p` — t_θ(P_des) with weighted log–log fits t_θ ∝ P_des^(−γ) at small P_des,
//!    and `gamma.txt`;
//! 3. `p_min` — P_min(θ), the constant P_des reaching θ soonest, with the fit
//!    P_min = P1 + P2·exp(−λθ), and `p_min.txt`;
//! 4. `theta_t_protocols` and `time_saved` — stepwise, linear and density-controlled protocols
//!    (the latter with the refitted P1, P2, λ) against the best constant P_des, and
//!    `time_saved.txt`.
//!
//! Options: `--granular PATH` (default `target/release/granular`), `--out DIR` (default
//! `figures/rsa`), `--work DIR` for the run files (default `target/rsa_figures`), `--lattice L`,
//! `--lattices K`, `--t-long T`, `--t-short T`, `--workers W`, `--seed S`, and `--reuse` to read
//! existing run files instead of running again (same options assumed).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;

use plot::{Chart, Dash, LegendPos, Scale, Series};
use serde_json::Value;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Left edge of the first time bin.
const T_MIN: f64 = 0.1;
/// Time bins per decade (the same edges in every run, so curves share their t).
const BINS_PER_DECADE: f64 = 10.0;
/// The constant family drawn as θ(t) (thesis fig. 9.2.1 analogue).
const FAMILY: [f64; 6] = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05];
/// Constant P_des below 0.01 (long runs).
const SMALL_P: [f64; 10] = [
    0.0005, 0.0007, 0.001, 0.0015, 0.002, 0.003, 0.004, 0.005, 0.006, 0.008,
];
/// Constant P_des from 0.01 up (these equilibrate early: short runs).
const LARGE_P: [f64; 9] = [0.01, 0.0125, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.06];
/// P_des of the power-law fit of t_θ (the small-P_des end).
const GAMMA_MAX_P: f64 = 0.002;
/// Levels drawn in the t_θ(P_des) chart.
const GAMMA_PLOT_LEVELS: [f64; 4] = [0.88, 0.90, 0.92, 0.94];
/// The thesis's exponent (its own convention), printed for comparison only.
const THESIS_GAMMA: (f64, f64) = (0.892, 0.005);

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

/// Ensemble mean of one observable of one point.
#[derive(Clone, Debug, Default)]
struct Curve {
    axis: Vec<f64>,
    mean: Vec<f64>,
    sem: Vec<f64>,
    n: Vec<u64>,
}

/// One point of a run: its protocol and both observables.
#[derive(Clone, Debug)]
struct Point {
    label: String,
    coverage: Curve,
    t_theta: Curve,
}

impl Point {
    /// t_θ at level `theta` if every lattice reached it.
    fn t_at(&self, theta: f64, lattices: u64) -> Option<(f64, f64)> {
        let c = &self.t_theta;
        let i = c.axis.iter().position(|&x| (x - theta).abs() < 1e-9)?;
        (c.n[i] == lattices && c.mean[i].is_finite()).then(|| (c.mean[i], c.sem[i]))
    }

    fn theta_curve(&self) -> Vec<(f64, f64)> {
        let c = &self.coverage;
        c.axis.iter().copied().zip(c.mean.iter().copied()).collect()
    }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().map(num).collect())
        .unwrap_or_default()
}

/// Runs (or, with `--reuse`, reads) one sweep; points in protocol order.
fn sweep(
    o: &Options,
    name: &str,
    protocols: &[String],
    t_max: f64,
    theta_start: f64,
) -> Res<Vec<Point>> {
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
            .args([
                "--seed",
                &o.seed.to_string(),
                "--workers",
                &o.workers.to_string(),
            ])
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
    let out = Command::new(&o.granular)
        .arg("inspect")
        .arg(&file)
        .arg("--json")
        .output()?;
    if !out.status.success() {
        return Err(format!(
            "granular inspect {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    let v: Value = serde_json::from_slice(&out.stdout)?;
    let mut points: BTreeMap<u64, Point> = BTreeMap::new();
    for p in v["points"].as_array().ok_or("inspect: no points")? {
        let idx = p["point"].as_u64().ok_or("inspect: point index")?;
        let curve = Curve {
            axis: nums(&p["axis"]),
            mean: nums(&p["mean"]),
            sem: nums(&p["sem"]),
            n: p["n"]
                .as_array()
                .map(|a| a.iter().map(|x| x.as_u64().unwrap_or(0)).collect())
                .unwrap_or_default(),
        };
        let entry = points.entry(idx).or_insert_with(|| Point {
            label: p["label"].as_str().unwrap_or("").to_string(),
            coverage: Curve::default(),
            t_theta: Curve::default(),
        });
        match p["observable"].as_str() {
            Some("coverage") => entry.coverage = curve,
            Some("t_theta") => entry.t_theta = curve,
            _ => {}
        }
    }
    let points: Vec<Point> = points.into_values().collect();
    if points.len() != protocols.len() {
        return Err(format!(
            "{name}: {} points for {} protocols",
            points.len(),
            protocols.len()
        )
        .into());
    }
    for (pt, p) in points.iter().zip(protocols) {
        if !pt.label.contains(p.split(':').next().unwrap_or("")) {
            eprintln!("warning: {name}: point `{}` for protocol `{p}`", pt.label);
        }
    }
    Ok(points)
}

/// Prints a table and writes it to `out/file`.
fn emit(o: &Options, file: &str, text: &str) -> Res<()> {
    print!("{text}");
    println!();
    std::fs::write(o.out.join(file), text)?;
    Ok(())
}

fn levels() -> Vec<f64> {
    (0..24).map(|k| f64::from(880 + 5 * k) / 1000.0).collect()
}

/// Equilibrium coverage at constant P_des (this convention).
fn theta_eq(p: f64) -> f64 {
    1.0 - (1.0 + 2.0 / p).powf(-0.5)
}

/// The P_des whose equilibrium coverage is θ.
fn p_eq(theta: f64) -> f64 {
    2.0 / ((1.0 - theta).powi(-2) - 1.0)
}

/// Weighted linear fit y = a + b·x; returns (a, b, se_b, χ²/dof).
fn wls(x: &[f64], y: &[f64], sigma: &[f64]) -> (f64, f64, f64, f64) {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..x.len() {
        let w = 1.0 / (sigma[i] * sigma[i]);
        s += w;
        sx += w * x[i];
        sy += w * y[i];
        sxx += w * x[i] * x[i];
        sxy += w * x[i] * y[i];
    }
    let d = s * sxx - sx * sx;
    let b = (s * sxy - sx * sy) / d;
    let a = (sy - b * sx) / s;
    let chi2: f64 = (0..x.len())
        .map(|i| ((y[i] - a - b * x[i]) / sigma[i]).powi(2))
        .sum();
    let dof = x.len().saturating_sub(2).max(1) as f64;
    (a, b, (s / d).sqrt(), chi2 / dof)
}

/// Solves the 3×3 system m·x = r (Gaussian elimination with partial pivoting).
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let piv = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        if m[piv][c].abs() < 1e-300 {
            return None;
        }
        m.swap(c, piv);
        r.swap(c, piv);
        for row in c + 1..3 {
            let f = m[row][c] / m[c][c];
            for k in c..3 {
                m[row][k] -= f * m[c][k];
            }
            r[row] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| m[c][k] * x[k]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    Some(x)
}

/// Least-squares fit of y = p1 + p2·exp(−λx) (Levenberg–Marquardt); returns the parameters,
/// their standard errors (from s²·(JᵀJ)⁻¹) and the rms residual.
fn fit_exponential(x: &[f64], y: &[f64]) -> Option<([f64; 3], [f64; 3], f64)> {
    // Start: p1 = 0, ln y linear in x.
    let ly: Vec<f64> = y.iter().map(|v| v.max(1e-12).ln()).collect();
    let ones = vec![1.0; x.len()];
    let (a, b, _, _) = wls(x, &ly, &ones);
    let mut q = [0.0, a.exp(), -b];
    let model = |q: &[f64; 3], xi: f64| q[0] + q[1] * (-q[2] * xi).exp();
    let sse = |q: &[f64; 3]| -> f64 {
        x.iter()
            .zip(y)
            .map(|(&xi, &yi)| (yi - model(q, xi)).powi(2))
            .sum()
    };
    let mut mu = 1e-3;
    let mut cur = sse(&q);
    let normal = |q: &[f64; 3]| {
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for (&xi, &yi) in x.iter().zip(y) {
            let e = (-q[2] * xi).exp();
            let j = [1.0, e, -q[1] * xi * e];
            let r = yi - model(q, xi);
            for a in 0..3 {
                jtr[a] += j[a] * r;
                for b in 0..3 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        (jtj, jtr)
    };
    for _ in 0..500 {
        let (jtj, jtr) = normal(&q);
        let mut m = jtj;
        for a in 0..3 {
            m[a][a] *= 1.0 + mu;
        }
        let Some(d) = solve3(m, jtr) else { break };
        let trial = [q[0] + d[0], q[1] + d[1], q[2] + d[2]];
        let s = sse(&trial);
        if s.is_finite() && s < cur {
            let done = (cur - s) <= 1e-14 * cur;
            q = trial;
            cur = s;
            mu = (mu / 3.0).max(1e-12);
            if done {
                break;
            }
        } else {
            mu *= 4.0;
            if mu > 1e12 {
                break;
            }
        }
    }
    let (jtj, _) = normal(&q);
    let dof = x.len().saturating_sub(3).max(1) as f64;
    let s2 = cur / dof;
    // Inverse of JᵀJ column by column.
    let mut se = [f64::NAN; 3];
    for c in 0..3 {
        let mut e = [0.0; 3];
        e[c] = 1.0;
        if let Some(col) = solve3(jtj, e) {
            se[c] = (s2 * col[c]).sqrt();
        }
    }
    Some((q, se, (cur / x.len() as f64).sqrt()))
}

fn p_label(p: f64) -> String {
    format!("P_{{des}} = {p}")
}

fn main() -> Res<()> {
    let o = Options::parse()?;
    std::fs::create_dir_all(&o.out)?;
    let started = std::time::Instant::now();
    let k = o.lattices;
    let sizes = o.sizes();
    println!("# reversible dimer RSA, thesis ch. 9 analogues\n# {sizes}\n");

    // ---- constant P_des: two sweeps (long for small P_des, short for the rest) ----
    let small: Vec<String> = SMALL_P.iter().map(|p| format!("const:{p}")).collect();
    let large: Vec<String> = LARGE_P.iter().map(|p| format!("const:{p}")).collect();
    let mut consts: Vec<(f64, Point)> = Vec::new();
    for (ps, pts) in [
        (
            &SMALL_P[..],
            sweep(&o, "const_small", &small, o.t_long, 0.87)?,
        ),
        (
            &LARGE_P[..],
            sweep(&o, "const_large", &large, o.t_short, 0.87)?,
        ),
    ] {
        consts.extend(ps.iter().copied().zip(pts));
    }
    let family: Vec<&(f64, Point)> = FAMILY
        .iter()
        .filter_map(|f| consts.iter().find(|(p, _)| (p - f).abs() < 1e-12))
        .collect();

    // ---- 1. θ(t) at constant P_des, and crossings ----
    let mut chart = Chart::new(
        "Coverage at constant P_{des}",
        "t (attempts per site)",
        "\u{03b8}(t)",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_y_range(0.75, 1.0)
    .with_x_range(1.0, o.t_long)
    .with_legend(LegendPos::BottomRight)
    .with_grid(true);
    for (p, pt) in &family {
        chart.push(Series::line(p_label(*p), pt.theta_curve()));
    }
    chart.push(
        Series::line(
            "θ_{jam} = 1 − e^{−2}",
            vec![(1.0, 1.0 - (-2f64).exp()), (o.t_long, 1.0 - (-2f64).exp())],
        )
        .with_dash(Dash::Dotted)
        .with_color(plot::Color::BLACK),
    );
    chart.write_both(o.out.join("theta_t_const"))?;

    let mut tab = String::new();
    writeln!(
        tab,
        "# Crossings of the mean θ(t) curves at constant P_des ({sizes})"
    )?;
    writeln!(
        tab,
        "# sign changes of θ(P_a) − θ(P_b), P_a < P_b, ignoring bins where |Δθ| < 2 σ(Δθ);"
    )?;
    writeln!(
        tab,
        "# t interpolated linearly in ln t; 'P_a overtakes' = the smaller P_des goes ahead again"
    )?;
    writeln!(
        tab,
        "# equilibrium θ_eq = 1 − (1 + 2/P)^(−1/2): {}",
        family
            .iter()
            .map(|(p, _)| format!("{p}: {:.4}", theta_eq(*p)))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(
        tab,
        "{:>8} {:>8} {:>12} {:>8}  {}",
        "P_a", "P_b", "t_cross", "θ", "who goes ahead"
    )?;
    for (i, (pa, a)) in family.iter().enumerate() {
        for (pb, b) in family.iter().skip(i + 1) {
            let (ca, cb) = (&a.coverage, &b.coverage);
            let mut last: Option<(f64, f64, f64)> = None; // (t, diff, θ)
            let mut found = false;
            for (j, &t) in ca.axis.iter().enumerate() {
                let Some(jb) = cb.axis.iter().position(|&u| (u / t - 1.0).abs() < 1e-9) else {
                    continue;
                };
                let d = ca.mean[j] - cb.mean[jb];
                let s = (ca.sem[j].powi(2) + cb.sem[jb].powi(2)).sqrt();
                if !d.is_finite() || d.abs() < 2.0 * s {
                    continue;
                }
                if let Some((t0, d0, _)) = last {
                    if d0.signum() != d.signum() {
                        let f = d0 / (d0 - d);
                        let tc = (t0.ln() + f * (t.ln() - t0.ln())).exp();
                        let th = 0.5 * (ca.mean[j] + cb.mean[jb]);
                        let who = if d > 0.0 {
                            format!("{pa} overtakes {pb}")
                        } else {
                            format!("{pb} overtakes {pa}")
                        };
                        writeln!(tab, "{pa:>8} {pb:>8} {tc:>12.4e} {th:>8.4}  {who}")?;
                        found = true;
                    }
                }
                last = Some((t, d, ca.mean[j]));
            }
            if !found {
                let lead = match last {
                    Some((_, d, _)) if d > 0.0 => format!("{pa} ahead throughout (resolved bins)"),
                    Some(_) => format!("{pb} ahead throughout (resolved bins)"),
                    None => "not resolved".to_string(),
                };
                writeln!(tab, "{pa:>8} {pb:>8} {:>12} {:>8}  {lead}", "-", "-")?;
            }
        }
    }
    emit(&o, "crossings.txt", &tab)?;

    // ---- 2. t_θ(P_des) and γ ----
    let fit_set: Vec<&(f64, Point)> = consts
        .iter()
        .filter(|(p, _)| *p <= GAMMA_MAX_P + 1e-12)
        .collect();
    let max_fit_p = fit_set.iter().map(|(p, _)| *p).fold(0.0, f64::max);
    let mut tab = String::new();
    writeln!(
        tab,
        "# t_θ ∝ P_des^(−γ): weighted least squares of ln t_θ on ln P_des, σ = sem/mean ({sizes})"
    )?;
    writeln!(
        tab,
        "# P_des used: {}; levels reached by every lattice at all of them, θ ≤ θ_eq({max_fit_p}) − 0.01 = {:.4}",
        fit_set
            .iter()
            .map(|(p, _)| p.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        theta_eq(max_fit_p) - 0.01
    )?;
    writeln!(
        tab,
        "# se: from the weights; se·max(1, √(χ²/dof)) in the last column"
    )?;
    writeln!(
        tab,
        "# thesis (its own convention, comparison only): γ = {} ± {}",
        THESIS_GAMMA.0, THESIS_GAMMA.1
    )?;
    writeln!(
        tab,
        "{:>7} {:>8} {:>8} {:>9} {:>9}",
        "θ", "γ", "se", "χ²/dof", "se_scaled"
    )?;
    let mut gamma_fits: BTreeMap<i64, (f64, f64)> = BTreeMap::new();
    for th in levels() {
        if th > theta_eq(max_fit_p) - 0.01 {
            continue;
        }
        let pts: Option<Vec<(f64, f64, f64)>> = fit_set
            .iter()
            .map(|(p, pt)| pt.t_at(th, k).map(|(m, s)| (*p, m, s)))
            .collect();
        let Some(pts) = pts else { continue };
        let x: Vec<f64> = pts.iter().map(|q| q.0.ln()).collect();
        let y: Vec<f64> = pts.iter().map(|q| q.1.ln()).collect();
        let s: Vec<f64> = pts.iter().map(|q| (q.2 / q.1).max(1e-6)).collect();
        let (a, b, se, chi) = wls(&x, &y, &s);
        writeln!(
            tab,
            "{th:>7.3} {:>8.4} {se:>8.4} {chi:>9.2} {:>9.4}",
            -b,
            se * chi.sqrt().max(1.0)
        )?;
        gamma_fits.insert((th * 1000.0).round() as i64, (a, b));
    }
    emit(&o, "gamma.txt", &tab)?;

    let mut chart = Chart::new("Time to reach θ at constant P_{des}", "P_{des}", "t_{θ}")
        .with_scales(Scale::Log10, Scale::Log10)
        .with_legend(LegendPos::TopRight);
    let palette = plot::PALETTE;
    for (i, &th) in GAMMA_PLOT_LEVELS.iter().enumerate() {
        let color = palette[i % palette.len()];
        let pts: Vec<(f64, f64, f64)> = consts
            .iter()
            .filter_map(|(p, pt)| pt.t_at(th, k).map(|(m, s)| (*p, m, s)))
            .collect();
        chart.push(
            Series::points(
                format!("θ = {th:.3}"),
                pts.iter().map(|q| (q.0, q.1)).collect(),
            )
            .with_y_err(pts.iter().map(|q| q.2).collect())
            .with_color(color),
        );
        if let Some(&(a, b)) = gamma_fits.get(&((th * 1000.0).round() as i64)) {
            let line: Vec<(f64, f64)> = [SMALL_P[0], max_fit_p]
                .iter()
                .map(|&p| (p, (a + b * p.ln()).exp()))
                .collect();
            chart.push(
                Series::line(format!("fit, γ = {:.3}", -b), line)
                    .with_color(color)
                    .with_dash(Dash::Dashed),
            );
        }
    }
    chart.write_both(o.out.join("t_theta_vs_p"))?;

    // ---- 3. P_min(θ) and its exponential fit ----
    let mut tab = String::new();
    writeln!(
        tab,
        "# P_min(θ): the constant P_des with the smallest mean t_θ over the grid ({sizes})"
    )?;
    writeln!(
        tab,
        "# grid: {}",
        consts
            .iter()
            .map(|(p, _)| p.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(
        tab,
        "# refined: vertex of a weighted least-squares parabola in (ln P, ln t_θ) over the grid minimum and ≤ 2 neighbours each side;"
    )?;
    writeln!(
        tab,
        "# only levels whose grid minimum is interior (neighbours on both sides reached by every lattice);"
    )?;
    writeln!(
        tab,
        "# candidates: P_des with θ_eq(P_des) > θ (the others reach θ only by finite-size fluctuations)"
    )?;
    writeln!(tab, "# P_eq(θ) = the P_des whose equilibrium coverage is θ")?;
    writeln!(
        tab,
        "{:>7} {:>9} {:>11} {:>10} {:>9}",
        "θ", "P_grid", "t_θ(grid)", "P_refined", "P_eq(θ)"
    )?;
    let mut pmin: Vec<(f64, f64)> = Vec::new();
    let mut best_const: BTreeMap<i64, (f64, f64, f64)> = BTreeMap::new(); // θ → (P, t, sem)
    for th in levels() {
        // Only P_des whose equilibrium coverage exceeds θ: others reach θ by a finite-size
        // fluctuation only (their t_θ grows without bound with L).
        let reached: Vec<(usize, f64, f64, f64)> = consts
            .iter()
            .enumerate()
            .filter(|(_, (p, _))| theta_eq(*p) > th)
            .filter_map(|(i, (p, pt))| pt.t_at(th, k).map(|(m, s)| (i, *p, m, s)))
            .collect();
        let Some(&(ib, pb, tb, sb)) = reached.iter().min_by(|a, b| a.2.total_cmp(&b.2)) else {
            continue;
        };
        best_const.insert((th * 1000.0).round() as i64, (pb, tb, sb));
        let near: Vec<&(usize, f64, f64, f64)> = reached
            .iter()
            .filter(|r| r.0 + 2 >= ib && r.0 <= ib + 2)
            .collect();
        let has_lo = near.iter().any(|r| r.0 < ib);
        let has_hi = near.iter().any(|r| r.0 > ib);
        if !(has_lo && has_hi && near.len() >= 3) {
            writeln!(
                tab,
                "{th:>7.3} {pb:>9} {tb:>11.4e} {:>10} {:>9.5}",
                "edge",
                p_eq(th)
            )?;
            continue;
        }
        // Weighted least-squares parabola ln t = c0 + c1·x + c2·x², x = ln P, over the grid
        // minimum and up to two neighbours each side.
        let (mut m, mut r) = ([[0.0; 3]; 3], [0.0; 3]);
        for q in &near {
            let x = q.1.ln();
            let y = q.2.ln();
            let w = 1.0 / (q.3 / q.2).max(1e-4).powi(2);
            let b = [1.0, x, x * x];
            for a in 0..3 {
                r[a] += w * b[a] * y;
                for c in 0..3 {
                    m[a][c] += w * b[a] * b[c];
                }
            }
        }
        let (xlo, xhi) = near
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                (lo.min(q.1.ln()), hi.max(q.1.ln()))
            });
        let xv = match solve3(m, r) {
            Some(c) if c[2] > 0.0 => (-c[1] / (2.0 * c[2])).clamp(xlo, xhi),
            _ => pb.ln(),
        };
        let pr = xv.exp();
        writeln!(
            tab,
            "{th:>7.3} {pb:>9} {tb:>11.4e} {pr:>10.5} {:>9.5}",
            p_eq(th)
        )?;
        pmin.push((th, pr));
    }
    let (th_v, p_v): (Vec<f64>, Vec<f64>) = pmin.iter().copied().unzip();
    let fit = if pmin.len() >= 4 {
        fit_exponential(&th_v, &p_v)
    } else {
        None
    };
    let Some((q, se, rms)) = fit else {
        emit(&o, "p_min.txt", &tab)?;
        return Err("too few P_min points for the exponential fit".into());
    };
    writeln!(
        tab,
        "# fit P_min = P1 + P2·exp(−λθ), unweighted least squares (Levenberg–Marquardt), {} levels:",
        pmin.len()
    )?;
    writeln!(tab, "P1 = {:.5e} ± {:.1e}", q[0], se[0])?;
    writeln!(tab, "P2 = {:.5e} ± {:.1e}", q[1], se[1])?;
    writeln!(tab, "lambda = {:.4} ± {:.2}", q[2], se[2])?;
    writeln!(tab, "rms residual = {rms:.2e}")?;
    writeln!(
        tab,
        "# thesis (other convention): P1 = -5.915e-2, P2 = 32.30, λ = 6.393"
    )?;
    emit(&o, "p_min.txt", &tab)?;
    let pmin_fit = |th: f64| (q[0] + q[1] * (-q[2] * th).exp()).clamp(0.0, 1.0);

    let grid: Vec<f64> = (0..=100)
        .map(|i| 0.87 + 0.11 * f64::from(i) / 100.0)
        .collect();
    let chart = Chart::new("Fastest constant P_{des} for reaching θ", "θ", "P_{min}(θ)")
        .with_scales(Scale::Linear, Scale::Log10)
        .with_legend(LegendPos::TopRight)
        .with_grid(true)
        .with_series(Series::points("P_{min} from t_{θ} (refined)", pmin.clone()))
        .with_series(Series::line(
            format!("fit P_1 + P_2 e^{{−λθ}}, λ = {:.2}", q[2]),
            grid.iter()
                .map(|&t| (t, q[0] + q[1] * (-q[2] * t).exp()))
                .collect(),
        ))
        .with_series(
            Series::line(
                "P_{eq}(θ): θ_{eq}(P) = θ",
                grid.iter().map(|&t| (t, p_eq(t))).collect(),
            )
            .with_dash(Dash::Dashed),
        );
    chart.write_both(o.out.join("p_min"))?;

    // ---- 4. protocols against the best constant P_des ----
    let fmt_p = |p: f64| format!("{p:.6e}");
    let density = format!(
        "density:{},{},{},{}",
        fmt_p(q[0]),
        fmt_p(q[1]),
        fmt_p(q[2]),
        fmt_p(pmin_fit(0.88))
    );
    // Thesis form (0.05 → 0.01): θ_eq(0.05) = 0.844 is below jamming here, so the stepwise
    // start θ^(I) is set below it (0.80) or it would never fire.
    let thesis_form: Vec<String> = vec![
        "step:0.05..0.01/0.005@25".into(),
        "step:0.05..0.01/0.005@100".into(),
        "linear:0.05..0.01@12+0".into(),
        "linear:0.05..0.01@12+1000".into(),
    ];
    // Adapted to this convention (towards P_des = 0.001, θ_eq = 0.978), start θ^(I) = 0.87.
    let adapted: Vec<String> = vec![
        "step:0.02..0.002/0.002@200".into(),
        "step:0.02..0.002/0.002@1000".into(),
        "linear:0.02..0.001@12+2000".into(),
        "linear:0.02..0.001@12+20000".into(),
        density.clone(),
    ];
    let pa = sweep(&o, "protocols_thesis_form", &thesis_form, o.t_short, 0.80)?;
    let pb = sweep(&o, "protocols_adapted", &adapted, o.t_long, 0.87)?;
    let protos: Vec<(String, Point)> = thesis_form
        .iter()
        .cloned()
        .zip(pa)
        .chain(adapted.iter().cloned().zip(pb))
        .collect();
    let short_name = |s: &str| {
        if s.starts_with("density") {
            "density (refit)".to_string()
        } else {
            s.to_string()
        }
    };

    let mut tab = String::new();
    writeln!(
        tab,
        "# Protocols against the best constant P_des per level ({sizes})"
    )?;
    writeln!(
        tab,
        "# thesis-form protocols: t ≤ {:e}, θ_start = 0.80 (θ_eq(0.05) = 0.844 < 0.87 here); adapted: t ≤ {:e}, θ_start = 0.87",
        o.t_short, o.t_long
    )?;
    writeln!(tab, "# density (refit) = {density}, θ_start = 0.87")?;
    writeln!(
        tab,
        "# best constant: min mean t_θ over the constant grid with θ_eq(P) > θ; saved = 1 − t_θ(protocol)/t_θ(best constant), ± from the sems"
    )?;
    writeln!(tab, "# '-' = not reached by every lattice")?;
    write!(tab, "{:>6} {:>9} {:>11}", "θ", "P_best", "t_best")?;
    for (name, _) in &protos {
        write!(tab, " | {:>26}", short_name(name))?;
    }
    writeln!(tab)?;
    let mut saved_series: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); protos.len()];
    for th in levels() {
        let Some(&(pbst, tb, sb)) = best_const.get(&((th * 1000.0).round() as i64)) else {
            continue;
        };
        let row: Vec<Option<(f64, f64)>> = protos.iter().map(|(_, pt)| pt.t_at(th, k)).collect();
        if row.iter().all(Option::is_none) {
            continue;
        }
        write!(tab, "{th:>6.3} {pbst:>9} {tb:>11.4e}")?;
        for (i, r) in row.iter().enumerate() {
            match r {
                Some((t, s)) => {
                    let ratio = t / tb;
                    let err = ratio * ((s / t).powi(2) + (sb / tb).powi(2)).sqrt();
                    let cell = format!("{t:.3e} {:+.3}±{err:.3}", 1.0 - ratio);
                    write!(tab, " | {cell:>26}")?;
                    saved_series[i].push((th, 1.0 - ratio, err));
                }
                None => write!(tab, " | {:>26}", "-")?,
            }
        }
        writeln!(tab)?;
    }
    emit(&o, "time_saved.txt", &tab)?;

    // Ratio charts (log y: the ratios span more than a decade), one per protocol group.
    let n_thesis = thesis_form.len();
    for (stem, title, range, legend) in [
        (
            "time_ratio_thesis_form",
            "Thesis-form protocols (0.05 \u{2192} 0.01) vs best constant P_{des}",
            0..n_thesis,
            LegendPos::BottomRight,
        ),
        (
            "time_ratio_adapted",
            "Protocols towards small P_{des} vs best constant P_{des}",
            n_thesis..protos.len(),
            LegendPos::BottomLeft,
        ),
    ] {
        let mut chart = Chart::new(
            title,
            "\u{03b8}",
            "t_{\u{03b8}}(protocol) / t_{\u{03b8}}(best constant)",
        )
        .with_scales(Scale::Linear, Scale::Log10)
        .with_y_range(0.2, 30.0)
        .with_x_range(0.875, 0.985)
        .with_legend(legend)
        .with_grid(true);
        for (j, i) in range.enumerate() {
            let s = &saved_series[i];
            if s.is_empty() {
                continue;
            }
            chart.push(
                Series::line_points(
                    short_name(&protos[i].0),
                    s.iter().map(|q| (q.0, 1.0 - q.1)).collect(),
                )
                .with_y_err(s.iter().map(|q| q.2).collect())
                .with_color(palette[j % palette.len()]),
            );
        }
        chart.push(
            Series::line("equal time", vec![(0.88, 1.0), (0.98, 1.0)])
                .with_color(plot::Color::BLACK)
                .with_dash(Dash::Dotted),
        );
        chart.write_both(o.out.join(stem))?;
    }

    let mut chart = Chart::new(
        "Coverage under time-dependent protocols",
        "t (attempts per site)",
        "θ(t)",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_y_range(0.80, 1.0)
    .with_x_range(1.0, o.t_long)
    .with_legend(LegendPos::BottomRight)
    .with_grid(true);
    let mut colour = 0;
    for p in [0.001, 0.005] {
        if let Some((_, pt)) = consts.iter().find(|(q, _)| (q - p).abs() < 1e-12) {
            chart.push(
                Series::line(format!("const:{p}"), pt.theta_curve())
                    .with_dash(Dash::Dashed)
                    .with_color(palette[colour % palette.len()]),
            );
            colour += 1;
        }
    }
    for (name, pt) in &protos {
        // Keep the chart readable (seven colours); every protocol is in the table.
        if ["@100", "@1000", "+0", "+20000"]
            .iter()
            .any(|e| name.ends_with(e))
        {
            continue;
        }
        chart.push(
            Series::line(short_name(name), pt.theta_curve())
                .with_color(palette[colour % palette.len()]),
        );
        colour += 1;
    }
    chart.write_both(o.out.join("theta_t_protocols"))?;

    println!(
        "# total {:.1} s; figures and tables in {}",
        started.elapsed().as_secs_f64(),
        o.out.display()
    );
    Ok(())
}
