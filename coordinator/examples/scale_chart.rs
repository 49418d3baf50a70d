//! Charts of the runtime against the worker count, from the CSV of `scripts/bench/bench_scale.sh`.
//!
//! Run: `cargo run --release -p granular --example scale_chart -- DIR` (the script does).
//!
//! Reads `DIR/scale.csv` (one row per worker count W) and writes, as SVG and PNG:
//! * `DIR/scale_memory`: the coordinator's peak RSS against W, beside the stated bound
//!   16 MB + 0.75 MB·W and, for reference, the peak RSS issue 7 measured before the fix;
//! * `DIR/scale_time`: wall time of the run, start-up (spawn → every worker said hello) and
//!   shutdown (last commit → every worker exited) against W;
//! * `DIR/scale_cost`: what many workers cost: the wall time relative to the fastest run, and
//!   the CPU time of all processes (coordinator and workers, user + system) relative to the
//!   run with one worker. (The run's own `overhead_fraction`, 1 − kernel/(wall·W), is no
//!   measure beyond the cores: a preempted realization's kernel time includes the wait.)

use std::error::Error;
use std::path::{Path, PathBuf};

use plot::{Chart, Color, Dash, LegendPos, Marker, PALETTE, Scale, Series};

/// Coordinator peak RSS before the fix, MB, by W (issue 7: 2000 fractional realizations).
const BEFORE_MB: [(f64, f64); 7] = [
    (1.0, 18.0),
    (2.0, 18.0),
    (4.0, 18.0),
    (8.0, 19.0),
    (16.0, 26.0),
    (32.0, 212.0),
    (64.0, 2700.0),
];

/// The bound the e2e test asserts: 16 MB plus 0.75 MB per worker.
fn bound_mb(w: f64) -> f64 {
    16.0 + 0.75 * w
}

struct Row {
    workers: f64,
    wall: f64,
    startup: f64,
    shutdown: f64,
    peak_mb: f64,
    cpu: f64,
}

fn read(path: &Path) -> Result<Vec<Row>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{} is empty", path.display()))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("no column {name:?} in {header:?}"))
    };
    let (w, wall, st, sd, rss, cpu) = (
        col("workers")?,
        col("wall_s")?,
        col("startup_s")?,
        col("shutdown_s")?,
        col("peak_rss_mb")?,
        col("cpu_s")?,
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            let num = |i: usize| -> Result<f64, Box<dyn Error>> {
                let s = f.get(i).ok_or("short row")?;
                s.parse::<f64>()
                    .map_err(|e| format!("bad number {s:?}: {e}").into())
            };
            Ok(Row {
                workers: num(w)?,
                wall: num(wall)?,
                startup: num(st)?,
                shutdown: num(sd)?,
                peak_mb: num(rss)?,
                cpu: num(cpu)?,
            })
        })
        .collect()
}

fn series(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.workers, f(r))).collect()
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir: PathBuf = std::env::args()
        .nth(1)
        .ok_or("usage: scale_chart DIR (with DIR/scale.csv)")?
        .into();
    let rows = read(&dir.join("scale.csv"))?;
    if rows.is_empty() {
        return Err("scale.csv has no rows".into());
    }
    let w_max = rows.iter().map(|r| r.workers).fold(1.0, f64::max);

    let bound: Vec<(f64, f64)> = [1.0, w_max].iter().map(|&w| (w, bound_mb(w))).collect();
    Chart::new(
        "Coordinator peak memory against the worker count",
        "workers W (2 cores: oversubscribed beyond 2)",
        "peak RSS of the coordinator, MB",
    )
    .with_scales(Scale::Log10, Scale::Log10)
    .with_grid(true)
    .with_size(900, 620)
    .with_legend(LegendPos::TopLeft)
    .with_series(
        Series::line_points("before the fix (issue 7)", BEFORE_MB.to_vec())
            .with_color(PALETTE[3])
            .with_marker(Marker::TriangleUp)
            .with_dash(Dash::Dashed),
    )
    .with_series(
        Series::line("bound asserted by the tests: 16 MB + 0.75 MB·W", bound)
            .with_color(Color::BLACK)
            .with_dash(Dash::Dotted),
    )
    .with_series(
        Series::line_points("now", series(&rows, |r| r.peak_mb))
            .with_color(PALETTE[0])
            .with_marker(Marker::Circle),
    )
    .write_both(dir.join("scale_memory"))?;

    Chart::new(
        "Wall, start-up and shutdown against the worker count",
        "workers W (2 cores: oversubscribed beyond 2)",
        "seconds",
    )
    .with_scales(Scale::Log10, Scale::Log10)
    .with_grid(true)
    .with_size(900, 620)
    .with_legend(LegendPos::TopLeft)
    .with_series(
        Series::line_points("wall of the run", series(&rows, |r| r.wall))
            .with_color(PALETTE[0])
            .with_marker(Marker::Circle),
    )
    .with_series(
        Series::line_points(
            "start-up: spawn → all workers connected",
            series(&rows, |r| r.startup.max(1e-4)),
        )
        .with_color(PALETTE[1])
        .with_marker(Marker::Square),
    )
    .with_series(
        Series::line_points(
            "shutdown: last commit → all workers exited",
            series(&rows, |r| r.shutdown.max(1e-4)),
        )
        .with_color(PALETTE[2])
        .with_marker(Marker::Diamond),
    )
    .write_both(dir.join("scale_time"))?;

    let best_wall = rows.iter().map(|r| r.wall).fold(f64::INFINITY, f64::min);
    let one = rows
        .iter()
        .find(|r| r.workers == 1.0)
        .ok_or("scale.csv has no row for W = 1")?;
    Chart::new(
        "What many workers cost",
        "workers W (2 cores: oversubscribed beyond 2)",
        "ratio",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_grid(true)
    .with_size(900, 620)
    .with_legend(LegendPos::TopLeft)
    .with_series(
        Series::line_points("wall / fastest wall", series(&rows, |r| r.wall / best_wall))
            .with_color(PALETTE[0])
            .with_marker(Marker::Circle),
    )
    .with_series(
        Series::line_points(
            "CPU time of all processes / CPU time at W = 1",
            series(&rows, |r| r.cpu / one.cpu),
        )
        .with_color(PALETTE[1])
        .with_marker(Marker::Square),
    )
    .write_both(dir.join("scale_cost"))?;
    Ok(())
}
