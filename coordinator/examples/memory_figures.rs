//! The anomalous memory response of the fractional model (thesis §8.3) as tables and charts,
//! through the real runtime: `granular run fractional` with intensity switches, read back with
//! `granular inspect --json`.
//!
//! `cargo run --release -p granular --example memory_figures -- [OPTIONS]` (see
//! `scripts/science/memory_figures.sh`) writes into the output directory:
//! 1. `dip_depth` — after a rise γ₁ → γ₂ at t_w the density may first fall: the depth of that
//!    dip, ρ(t_w⁻) − min ρ over (t_w, 4 t_w], against t_w for several pairs (γ₁, γ₂), with its
//!    standard error (the two bins' sems in quadrature; the minimum over ≈ 15 noisy bins biases
//!    the depth up by ≈ 1.5σ, so depths within ≈ 2σ of zero are no dip; a negative depth means
//!    the density kept rising). Only while ρ(t_w⁻) is below the new ρ_∞ is a fall anomalous
//!    (the table marks it);
//! 2. `case_b` — thesis case (b), γ 2/3 → 3/2 at t_w = 2·10^5, against constant 2/3 and the new
//!    ρ_∞ = 0.6;
//! 3. `pair_difference` — the two histories that reach the same density at the crossing t_w of
//!    γ = 3/2 and 11/9, then driven at one γ: switched − constant, in units of its standard
//!    error;
//! 4. `memory.txt` — every number behind the charts.
//!
//! Options: `--granular PATH` (default `target/release/granular`), `--out DIR` (default
//! `figures/fractional`), `--work DIR` for the run files (default `target/memory_figures`),
//! `--realizations N` (default 30000), `--seed S` (default 1).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;

use plot::{Chart, LegendPos, Scale, Series};
use serde_json::Value;
use worker::models::fractional::stationary_density;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The waiting times t_w of the dip scan: dense where ρ(t_w) approaches the new ρ_∞ from
/// below, where the dip is (measured: far below it the density keeps rising after the switch).
const T_W: [f64; 10] = [1e4, 3e4, 6e4, 1e5, 1.5e5, 2e5, 2.5e5, 3e5, 5e5, 1e6];
/// The pairs (γ₁, γ₂) of the dip scan (a rise of γ), as the CLI's fractions.
const PAIRS: [(&str, &str); 3] = [("2/3", "3/2"), ("1", "3/2"), ("2/3", "11/9")];
/// ρ_u = a/b of the thesis.
const RATIO: f64 = 1.0 / 3.0;

struct Options {
    granular: PathBuf,
    out: PathBuf,
    work: PathBuf,
    realizations: u64,
    seed: u64,
}

/// One ensemble curve: label, t, mean, sem.
struct Curve {
    label: String,
    t: Vec<f64>,
    m: Vec<f64>,
    s: Vec<f64>,
}

fn fraction(s: &str) -> f64 {
    let (p, q) = s.split_once('/').unwrap_or((s, "1"));
    p.parse::<f64>().unwrap() / q.parse::<f64>().unwrap()
}

/// Runs `granular run fractional --gamma BASE --switch …` and returns its curves.
fn run(o: &Options, name: &str, base: &str, switches: &[String]) -> Res<Vec<Curve>> {
    let file = o.work.join(format!("{name}.mcap"));
    let mut cmd = Command::new(&o.granular);
    cmd.args(["run", "fractional", "--gamma", base, "--quiet", "--force"])
        .args(["--realizations", &o.realizations.to_string()])
        .args(["--bins", "240", "--t-min", "1", "--t-max", "1e7"])
        .args(["--seed", &o.seed.to_string()])
        .arg("--out")
        .arg(&file);
    for s in switches {
        cmd.args(["--switch", s]);
    }
    let out = cmd.output()?;
    if !out.status.success() {
        return Err(format!(
            "granular run {name}: {}",
            String::from_utf8_lossy(&out.stderr)
        )
        .into());
    }
    let out = Command::new(&o.granular)
        .arg("inspect")
        .arg(&file)
        .arg("--json")
        .output()?;
    if !out.status.success() {
        return Err(format!("inspect {name}: {}", String::from_utf8_lossy(&out.stderr)).into());
    }
    let v: Value = serde_json::from_slice(&out.stdout)?;
    let f = |x: &Value| -> Vec<f64> {
        x.as_array()
            .map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect())
            .unwrap_or_default()
    };
    Ok(v["points"]
        .as_array()
        .ok_or("inspect: no points")?
        .iter()
        .map(|p| Curve {
            label: p["label"].as_str().unwrap_or("").to_string(),
            t: f(&p["axis"]),
            m: f(&p["mean"]),
            s: f(&p["sem"]),
        })
        .collect())
}

/// (ρ(t_w⁻), depth, σ, t of the minimum) of the dip after a switch at t_w.
fn dip(c: &Curve, t_w: f64) -> (f64, f64, f64, f64) {
    let before = c.t.iter().rposition(|&x| x < t_w).unwrap();
    let (i_min, _) = (0..c.t.len())
        .filter(|&i| c.t[i] > t_w && c.t[i] <= 4.0 * t_w)
        .map(|i| (i, c.m[i]))
        .fold(
            (before, f64::INFINITY),
            |a, b| if b.1 < a.1 { b } else { a },
        );
    let depth = c.m[before] - c.m[i_min];
    let sigma = (c.s[before].powi(2) + c.s[i_min].powi(2)).sqrt();
    (c.m[before], depth, sigma, c.t[i_min])
}

fn main() -> Res<()> {
    let mut o = Options {
        granular: "target/release/granular".into(),
        out: "figures/fractional".into(),
        work: "target/memory_figures".into(),
        realizations: 30_000,
        seed: 1,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--granular" => o.granular = v.into(),
            "--out" => o.out = v.into(),
            "--work" => o.work = v.into(),
            "--realizations" => o.realizations = v.parse()?,
            "--seed" => o.seed = v.parse()?,
            other => return Err(format!("unknown option {other}").into()),
        }
        i += 2;
    }
    std::fs::create_dir_all(&o.out)?;
    std::fs::create_dir_all(&o.work)?;
    let mut table = String::new();
    writeln!(
        table,
        "# Memory response of the fractional model (thesis §8.3), {} realizations per curve, seed {}",
        o.realizations, o.seed
    )?;

    // 1. dip depth against t_w, per pair
    writeln!(
        table,
        "\n# dip after a rise g1 -> g2 at t_w: depth = rho(t_w-) - min rho over (t_w, 4 t_w]"
    )?;
    writeln!(
        table,
        "{:>6} {:>6} {:>10} {:>9} {:>9} {:>11} {:>10} {:>7} {:>10}  anomalous",
        "g1", "g2", "t_w", "rho(t_w-)", "rho_inf2", "depth", "sigma", "z", "t_min"
    )?;
    let mut chart = Chart::new(
        "Dip after a rise of γ at t_{w}",
        "t_{w}",
        "ρ(t_{w}^{−}) − min ρ over (t_{w}, 4t_{w}]",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_legend(LegendPos::TopLeft)
    .with_grid(true);
    let mut case_b = None;
    let mut best = None;
    for (g1, g2) in PAIRS {
        let switches: Vec<String> = T_W.iter().map(|tw| format!("{g1}:{g2}@{tw:e}")).collect();
        let name = format!("dip_{}_{}", g1.replace('/', "-"), g2.replace('/', "-"));
        let curves = run(&o, &name, g1, &switches)?;
        let rho_new = stationary_density(RATIO, fraction(g2));
        let mut pts = Vec::new();
        let mut err = Vec::new();
        for (tw, sw) in T_W.iter().zip(&switches) {
            let want = format!("gamma={}", sw.replacen(':', "->", 1));
            let c = curves
                .iter()
                .find(|c| c.label == want)
                .ok_or_else(|| format!("no curve {want}"))?;
            let (rho_w, depth, sigma, t_min) = dip(c, *tw);
            writeln!(
                table,
                "{g1:>6} {g2:>6} {tw:>10.3e} {rho_w:>9.5} {rho_new:>9.4} {depth:>11.3e} {sigma:>10.2e} {:>7.1} {t_min:>10.3e}  {}",
                depth / sigma,
                if rho_w < rho_new && depth > 2.0 * sigma {
                    "yes: below the new rho_inf and falling"
                } else {
                    ""
                }
            )?;
            if rho_w < rho_new && best.is_none_or(|b: (f64, f64, &str, &str)| depth > b.0) {
                best = Some((depth, *tw, g1, g2));
            }
            pts.push((*tw, depth));
            err.push(sigma);
            if g1 == "2/3" && g2 == "3/2" && *tw == 2e5 {
                let base = curves.iter().find(|c| c.label == "gamma=2/3").unwrap();
                case_b = Some((
                    Curve {
                        label: c.label.clone(),
                        t: c.t.clone(),
                        m: c.m.clone(),
                        s: c.s.clone(),
                    },
                    Curve {
                        label: base.label.clone(),
                        t: base.t.clone(),
                        m: base.m.clone(),
                        s: base.s.clone(),
                    },
                ));
            }
        }
        chart.push(Series::line_points(format!("γ {g1} → {g2}"), pts).with_y_err(err));
    }
    chart.write_both(o.out.join("dip_depth"))?;
    if let Some((depth, tw, g1, g2)) = best {
        writeln!(
            table,
            "# largest anomalous dip (below the new rho_inf): {depth:.3e} at t_w = {tw:.3e}, gamma {g1} -> {g2}"
        )?;
    }

    // 2. case (b) around its t_w
    if let Some((sw, base)) = case_b {
        let window = |c: &Curve| -> (Vec<(f64, f64)>, Vec<f64>) {
            let idx: Vec<usize> = (0..c.t.len())
                .filter(|&i| c.t[i] >= 5e4 && c.t[i] <= 2e6)
                .collect();
            (
                idx.iter().map(|&i| (c.t[i], c.m[i])).collect(),
                idx.iter().map(|&i| c.s[i]).collect(),
            )
        };
        let (ps, es) = window(&sw);
        let (pb, eb) = window(&base);
        let rho_new = stationary_density(RATIO, 1.5);
        let chart = Chart::new("Case (b): γ 2/3 → 3/2 at t_{w} = 2·10^{5}", "t", "ρ(t)")
            .with_scales(Scale::Log10, Scale::Linear)
            .with_legend(LegendPos::TopLeft)
            .with_grid(true)
            .with_series(Series::line_points("switched 2/3 → 3/2", ps).with_y_err(es))
            .with_series(Series::line("constant γ = 2/3", pb).with_y_err(eb))
            .with_series(Series::line(
                "new ρ_{∞} = 0.6",
                vec![(5e4, rho_new), (2e6, rho_new)],
            ));
        chart.write_both(o.out.join("case_b"))?;
    }

    // 3. the pair that reaches the same density at the same t_w
    let t_w = worker::models::fractional::exact_crossing_time(1.5, 11.0 / 9.0, 10.0, 1e7)
        .expect("the means cross");
    let tw = format!("{t_w:.17e}");
    writeln!(
        table,
        "\n# pair: gamma 3/2 and 11/9 cross at t_w = {t_w:.5e}; switched - constant after t_w"
    )?;
    let mut chart = Chart::new(
        "Same density at t_{w}, same γ afterwards",
        "t",
        "(switched − constant)/σ",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_legend(LegendPos::TopRight)
    .with_grid(true);
    for (base, other, name) in [
        ("3/2", "11/9", "pair_to_11-9"),
        ("11/9", "3/2", "pair_to_3-2"),
    ] {
        let switch = format!("{base}:{other}@{tw}");
        // point 0: constant γ = other; point 1: switched base → other
        let a = run(&o, name, other, std::slice::from_ref(&switch))?;
        let (cst, sw) = (&a[0], &a[1]);
        let pts: Vec<(f64, f64)> = (0..sw.t.len())
            .filter(|&i| sw.t[i] > 0.3 * t_w && sw.t[i] < 1e7)
            .map(|i| {
                let z = (sw.m[i] - cst.m[i]) / (sw.s[i].powi(2) + cst.s[i].powi(2)).sqrt();
                (sw.t[i], z)
            })
            .collect();
        let (t_ext, z_ext) = pts
            .iter()
            .filter(|p| p.0 > t_w)
            .fold(
                (0.0, 0.0f64),
                |a, p| if p.1.abs() > a.1.abs() { *p } else { a },
            );
        writeln!(
            table,
            "{} vs {}: largest |z| after t_w {z_ext:.1} at t = {t_ext:.3e}",
            sw.label, cst.label
        )?;
        chart.push(Series::line(
            format!("γ {base} → {other} at t_{{w}}, against γ = {other} throughout"),
            pts,
        ));
    }
    chart.write_both(o.out.join("pair_difference"))?;
    std::fs::write(o.out.join("memory.txt"), &table)?;
    print!("{table}");
    Ok(())
}
