//! Charts of the tapping model's science runs (`scripts/science/tapping_science.sh`), from the CSVs of
//! the `tapping_study` example of `granular-worker`, drawn with `coordinator::plot`.
//!
//! Run: `cargo run --release -p granular --example tapping_chart -- DIR`. Reads from DIR and
//! writes there, as SVG and PNG, whichever inputs exist:
//! * `estimators`: density against tap, mean over replicas ± standard error, for the bulk
//!   estimator (Voronoi cells of the disks in the bulk window), the first version's centre
//!   count in the same window, the global density and all closed Voronoi cells
//!   (`estimators_a_xi3.csv`), and the same estimators on the thesis's program's packings
//!   (`peer_a_xi3.csv`, one run);
//! * `speed_accuracy`: thread CPU seconds per tap against the density reached (mean over taps
//!   11–20 and replicas, ± the standard error of the replicas' means), one point per setting of
//!   `stop_speed2` (`sweep_speed2_*.csv`) and of the rate factor (`sweep_rate_*.csv`);
//! * `speed_accuracy_rules_density`, `speed_accuracy_rules_nc`: CPU seconds per settle against
//!   the density and ⟨N_c⟩ at the last tap (± standard error over the replicas), one point per
//!   type and settle option that changes trajectories (`speed_accuracy_rules.csv` of
//!   `scripts/bench/tapping_speed_accuracy.sh`);
//! * `collapse`: per tap, the fraction of disks stopped by the lifting fallback and by the rate
//!   criterion, types A and B at ξ = 1, 3, 5 % (`collapse_*.csv`).

use std::error::Error;
use std::path::Path;

use plot::{Chart, Dash, LegendPos, Marker, PALETTE, Scale, Series};

/// A CSV of the study: header and numeric rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Option<Csv> {
        let text = std::fs::read_to_string(path).ok()?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next()?.split(',').map(str::to_owned).collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|v| v.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Some(Csv { header, rows })
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Per tap: mean and standard error over replicas of `f(row)`.
    fn per_tap(&self, f: impl Fn(&[f64]) -> f64) -> Vec<(f64, f64, f64)> {
        let tap = self.col("tap");
        let mut taps: Vec<u64> = self.rows.iter().map(|r| r[tap] as u64).collect();
        taps.sort_unstable();
        taps.dedup();
        taps.iter()
            .map(|&t| {
                let v: Vec<f64> = self
                    .rows
                    .iter()
                    .filter(|r| r[tap] as u64 == t)
                    .map(|r| f(r))
                    .collect();
                let (m, se) = mean_se(&v);
                (t as f64, m, se)
            })
            .collect()
    }
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

fn series(label: &str, pts: &[(f64, f64, f64)]) -> Series {
    Series::line_points(label, pts.iter().map(|p| (p.0, p.1)).collect())
        .with_y_err(pts.iter().map(|p| p.2).collect())
}

fn estimators(dir: &Path) -> Result<(), Box<dyn Error>> {
    let Some(ours) = Csv::read(&dir.join("estimators_a_xi3.csv")) else {
        return Ok(());
    };
    let mut chart = Chart::new(
        "Type A, ξ = 3 %, N = 1000: density estimators",
        "tap",
        "packing density",
    )
    .with_legend(LegendPos::BottomRight);
    let names = [
        ("bulk", "bulk: Voronoi cells in the window"),
        ("count", "centres counted in the window (v1)"),
        ("global", "global N·a/(W·h)"),
        ("voronoi", "all closed Voronoi cells"),
    ];
    for (k, (col, label)) in names.iter().enumerate() {
        let c = ours.col(col);
        chart.push(series(label, &ours.per_tap(|r| r[c])).with_color(PALETTE[k]));
    }
    if let Some(peer) = Csv::read(&dir.join("peer_a_xi3.csv")) {
        // the program's tap 0 is the initial pouring; its tap k is the engine's tap k − 1
        for (k, (col, _)) in names.iter().enumerate().take(3) {
            let c = peer.col(col);
            let pts: Vec<(f64, f64)> = peer
                .rows
                .iter()
                .filter(|r| r[0] >= 1.0)
                .map(|r| (r[0] - 1.0, r[c]))
                .collect();
            chart.push(
                Series::line_points(format!("thesis program: {col}"), pts)
                    .with_color(PALETTE[k])
                    .with_dash(Dash::Dashed)
                    .with_marker(Marker::Circle)
                    .open_markers(),
            );
        }
    }
    chart.write_both(dir.join("estimators"))?;
    Ok(())
}

/// Mean density over taps 11–20 and CPU time per tap of one sweep CSV: (cpu, rho, se).
fn sweep_point(csv: &Csv) -> (f64, f64, f64) {
    let (tap, bulk, cpu, rep) = (
        csv.col("tap"),
        csv.col("bulk"),
        csv.col("cpu_s"),
        csv.col("replica"),
    );
    let mut reps: Vec<u64> = csv.rows.iter().map(|r| r[rep] as u64).collect();
    reps.sort_unstable();
    reps.dedup();
    let per_rep: Vec<f64> = reps
        .iter()
        .map(|&k| {
            let v: Vec<f64> = csv
                .rows
                .iter()
                .filter(|r| r[rep] as u64 == k && r[tap] >= 11.0)
                .map(|r| r[bulk])
                .collect();
            mean_se(&v).0
        })
        .collect();
    let (rho, se) = mean_se(&per_rep);
    let cpus: Vec<f64> = csv
        .rows
        .iter()
        .filter(|r| r[tap] >= 1.0)
        .map(|r| r[cpu])
        .collect();
    (mean_se(&cpus).0, rho, se)
}

fn speed_accuracy(dir: &Path) -> Result<(), Box<dyn Error>> {
    let mut chart = Chart::new(
        "Type A, ξ = 3 %: cost of a tap against the density reached (taps 11–20)",
        "CPU seconds per tap",
        "bulk density",
    )
    .with_scales(Scale::Log10, Scale::Linear);
    let mut any = false;
    for (k, (prefix, what, values)) in [
        (
            "sweep_speed2_",
            "stop_speed2 = ",
            &["1e-4", "1e-5", "1e-6", "1e-7"][..],
        ),
        (
            "sweep_rate_",
            "rate factor = ",
            &["100", "10000", "1e9"][..],
        ),
    ]
    .iter()
    .enumerate()
    {
        for (j, v) in values.iter().enumerate() {
            let Some(csv) = Csv::read(&dir.join(format!("{prefix}{v}.csv"))) else {
                continue;
            };
            any = true;
            let (cpu, rho, se) = sweep_point(&csv);
            println!("{what}{v}: cpu/tap {cpu:.3} s, density {rho:.4} ± {se:.4}");
            chart.push(
                Series::points(format!("{what}{v}"), vec![(cpu, rho)])
                    .with_y_err(vec![se])
                    .with_color(PALETTE[(3 * k + j) % PALETTE.len()])
                    .with_marker(if k == 0 {
                        Marker::Circle
                    } else {
                        Marker::Square
                    }),
            );
        }
    }
    if any {
        chart.write_both(dir.join("speed_accuracy"))?;
    }
    Ok(())
}

fn speed_accuracy_rules(dir: &Path) -> Result<(), Box<dyn Error>> {
    let Ok(text) = std::fs::read_to_string(dir.join("speed_accuracy_rules.csv")) else {
        return Ok(());
    };
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("speed_accuracy_rules.csv: no column {name}"))
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let (typ, case, cpu) = (col("type")?, col("case")?, col("cpu_s_per_settle")?);
    let mut cases: Vec<&str> = Vec::new();
    for r in &rows {
        if !cases.contains(&r[case]) {
            cases.push(r[case]);
        }
    }
    for (stem, value, err, what) in [
        (
            "speed_accuracy_rules_density",
            "density_at_last",
            "density_at_last_sem",
            "bulk density",
        ),
        (
            "speed_accuracy_rules_nc",
            "nc_at_last",
            "nc_at_last_sem",
            "⟨N_c⟩",
        ),
    ] {
        let (v, e) = (col(value)?, col(err)?);
        // The CPU axis spans the data (a factor of a few), not whole decades; the chart grows
        // with the legend's entries, which sit below the plot.
        let cpus = rows.iter().filter_map(|r| r[cpu].parse::<f64>().ok());
        let (lo, hi) = cpus.fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(c), b.max(c)));
        let mut chart = Chart::new(
            format!("ξ = 3 %: cost of a settle against the {what} at the last tap"),
            "CPU seconds per settle",
            what,
        )
        .with_scales(Scale::Log10, Scale::Linear)
        .with_legend(LegendPos::TopRight)
        .with_size(800, 420 + 24 * rows.len() as u32);
        if lo.is_finite() && hi > 0.0 {
            chart = chart.with_x_range(lo / 1.3, hi * 1.3);
        }
        for r in &rows {
            let num = |k: usize| r[k].parse::<f64>().unwrap_or(f64::NAN);
            let k = cases.iter().position(|c| *c == r[case]).unwrap_or(0);
            chart.push(
                Series::points(format!("{} {}", r[typ], r[case]), vec![(num(cpu), num(v))])
                    .with_y_err(vec![num(e)])
                    .with_color(PALETTE[k % PALETTE.len()])
                    .with_marker(if r[typ] == "A" {
                        Marker::Circle
                    } else {
                        Marker::Square
                    }),
            );
        }
        chart.write_both(dir.join(stem))?;
    }
    Ok(())
}

fn collapse(dir: &Path) -> Result<(), Box<dyn Error>> {
    let mut chart = Chart::new(
        "Stopped by the lifting fallback (solid), by the rate criterion (dashed)",
        "tap",
        "fraction of disks",
    )
    .with_legend(LegendPos::TopRight);
    let mut any = false;
    let mut k = 0;
    for t in ["a", "b"] {
        for xi in [1, 3, 5] {
            let Some(csv) = Csv::read(&dir.join(format!("collapse_{t}_xi{xi}.csv"))) else {
                continue;
            };
            any = true;
            let (lift, rate) = (csv.col("by_lift"), csv.col("by_rate"));
            let n = {
                let c = [csv.col("by_speed"), rate, lift, csv.col("by_cap")];
                csv.rows[0]
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| c.contains(i))
                    .map(|(_, v)| v)
                    .sum::<f64>()
            };
            let color = PALETTE[k % PALETTE.len()];
            k += 1;
            let name = format!("{} ξ={xi}%", t.to_uppercase());
            chart.push(
                series(&format!("{name} lift"), &csv.per_tap(|r| r[lift] / n)).with_color(color),
            );
            chart.push(
                series(&format!("{name} rate"), &csv.per_tap(|r| r[rate] / n))
                    .with_color(color)
                    .with_dash(Dash::Dashed),
            );
        }
    }
    if any {
        chart.write_both(dir.join("collapse"))?;
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args().nth(1).ok_or("usage: tapping_chart DIR")?;
    let dir = Path::new(&dir);
    estimators(dir)?;
    speed_accuracy(dir)?;
    speed_accuracy_rules(dir)?;
    collapse(dir)?;
    Ok(())
}
