//! Speed–accuracy chart of the Mittag-Leffler numerics, from the CSVs of the `ml_bench`
//! example of `granular-worker`.
//!
//! Run: `cargo run --release -p granular --example ml_chart -- DIR` (or `scripts/bench/ml_chart.sh`),
//! after `cargo run --release -p granular-worker --example ml_bench -- --out-dir DIR`.
//!
//! Reads `DIR/ml_methods.csv` and `DIR/ml_error_vs_x.csv` and writes, as SVG and PNG:
//! * `DIR/ml_speed_accuracy`: median ns per evaluation against the maximum relative error
//!   over the reference points, one point per method, the method's coverage of the
//!   reference points in its label;
//! * `DIR/ml_error_vs_x`: relative error against x of the two methods that cover the whole
//!   domain (`composite`, i.e. `ml_neg`, and the `mittagleffler` crate), for each α in the CSV;
//! * `DIR/ml_error_vs_x_a{α}`: one chart per α with every method, the unchecked series and
//!   asymptotic expansion dotted, so the chart shows where each method fails.
//!
//! On the error-vs-x charts a relative error of 0 is drawn at 1e-17 and one above 10 (or
//! infinite, or NaN) at 10, as the y-axis label says.

use std::collections::BTreeMap;
use std::error::Error;
use std::path::{Path, PathBuf};

use plot::{Chart, Color, Dash, LegendPos, Marker, PALETTE, Scale, Series};

/// Relative errors below this (in particular 0) are drawn here.
const ERR_FLOOR: f64 = 1e-17;
/// Relative errors above this (and non-finite ones) are drawn here.
const ERR_CAP: f64 = 10.0;

/// How a method is drawn.
struct Look {
    /// Name in the CSVs.
    name: &'static str,
    /// Legend text.
    label: &'static str,
    color: Color,
    marker: Marker,
    dash: Dash,
}

const BLACK: Color = Color::BLACK;

/// The methods, in drawing order (later on top) for the error-vs-x charts.
const LOOKS: [Look; 7] = [
    Look {
        name: "series_unchecked",
        label: "series, unchecked",
        color: PALETTE[0],
        marker: Marker::Square,
        dash: Dash::Dotted,
    },
    Look {
        name: "asymptotic_unchecked",
        label: "asymptotic, unchecked",
        color: PALETTE[1],
        marker: Marker::TriangleUp,
        dash: Dash::Dotted,
    },
    Look {
        name: "quadrature",
        label: "quadrature",
        color: PALETTE[2],
        marker: Marker::Diamond,
        dash: Dash::Solid,
    },
    Look {
        name: "mittagleffler_crate",
        label: "mittagleffler crate",
        color: PALETTE[3],
        marker: Marker::TriangleDown,
        dash: Dash::DashDot,
    },
    Look {
        name: "series",
        label: "series",
        color: PALETTE[0],
        marker: Marker::Square,
        dash: Dash::Solid,
    },
    Look {
        name: "asymptotic",
        label: "asymptotic",
        color: PALETTE[1],
        marker: Marker::TriangleUp,
        dash: Dash::Solid,
    },
    Look {
        name: "composite",
        label: "composite (ml_neg)",
        color: BLACK,
        marker: Marker::Circle,
        dash: Dash::Dashed,
    },
];

/// Methods on the speed–accuracy chart (the unchecked variants have no useful maximum error).
const SPEED_METHODS: [&str; 5] = [
    "composite",
    "series",
    "asymptotic",
    "quadrature",
    "mittagleffler_crate",
];

fn look(name: &str) -> Option<&'static Look> {
    LOOKS.iter().find(|l| l.name == name)
}

/// A CSV file as its header and rows (no quoting: the bench writes none).
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Csv, Box<dyn Error>> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines
            .next()
            .ok_or_else(|| format!("{} is empty", path.display()))?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
            .collect();
        Ok(Csv { header, rows })
    }

    fn col(&self, name: &str) -> Result<usize, Box<dyn Error>> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column {name:?} in {:?}", self.header).into())
    }
}

fn num(s: &str) -> Result<f64, Box<dyn Error>> {
    s.parse::<f64>()
        .map_err(|e| format!("bad number {s:?}: {e}").into())
}

/// The relative error as drawn on a log axis.
fn clamp_err(e: f64) -> f64 {
    if e.is_nan() || e > ERR_CAP {
        ERR_CAP
    } else {
        e.max(ERR_FLOOR)
    }
}

fn error_axis_label() -> String {
    "relative error (0 drawn at 10^{\u{2212}17}; > 10, \u{221e} or NaN at 10)".to_string()
}

fn speed_accuracy(dir: &Path) -> Result<PathBuf, Box<dyn Error>> {
    let csv = Csv::read(&dir.join("ml_methods.csv"))?;
    let (cm, ccov, cerr, cmed, cmean) = (
        csv.col("method")?,
        csv.col("coverage")?,
        csv.col("max_rel_error")?,
        csv.col("median_ns")?,
        csv.col("mean_ns")?,
    );
    let mut chart = Chart::new(
        "Mittag-Leffler E_{\u{03b1}}(\u{2212}x): cost and accuracy per method",
        "median ns per evaluation (over the reference points)",
        "max relative error where the method answers",
    )
    .with_scales(Scale::Log10, Scale::Log10)
    .with_grid(true)
    .with_size(900, 620)
    .with_legend(LegendPos::TopLeft);
    let mut lo_err = f64::INFINITY;
    let mut hi_err = 0.0f64;
    let (mut lo_ns, mut hi_ns) = (f64::INFINITY, 0.0f64);
    for name in SPEED_METHODS {
        let Some(row) = csv.rows.iter().find(|r| r[cm] == name) else {
            eprintln!("ml_methods.csv has no method {name}; left out");
            continue;
        };
        let l = look(name).expect("every speed method has a look");
        let cov = num(&row[ccov])?;
        let err = num(&row[cerr])?;
        let med = num(&row[cmed])?;
        let mean = num(&row[cmean])?;
        println!(
            "{name:<20} coverage {:5.1}%  max rel err {err:9.2e}  median {med:8.1} ns  \
             mean {mean:8.1} ns",
            100.0 * cov
        );
        let cover = if cov >= 1.0 {
            "answers everywhere".to_string()
        } else {
            format!("answers at {:.0}% of the points", 100.0 * cov)
        };
        let label = format!("{}: {med:.0} ns, {} ({cover})", l.label, sci(err));
        lo_err = lo_err.min(err);
        hi_err = hi_err.max(err);
        lo_ns = lo_ns.min(med);
        hi_ns = hi_ns.max(med);
        chart.push(
            Series::points(label, vec![(med, err.max(ERR_FLOOR))])
                .with_color(l.color)
                .with_marker(l.marker),
        );
    }
    // Room around the points: a decade below, and above them room for the legend; a little
    // on either side in time.
    if lo_err.is_finite() && hi_err > 0.0 {
        let lo = 10f64.powf((lo_err.max(ERR_FLOOR).log10() - 1.0).floor());
        // The legend (top left) takes about a quarter of the height: leave that empty.
        let hi = 10f64.powf(hi_err.log10().ceil() + 7.0);
        chart = chart.with_y_range(lo, hi);
    }
    if lo_ns.is_finite() && hi_ns > 0.0 {
        let lo = 10f64.powf((lo_ns.log10() - 0.3).floor());
        let hi = 10f64.powf((hi_ns.log10() + 0.3).ceil());
        chart = chart.with_x_range(lo, hi);
    }
    let stem = dir.join("ml_speed_accuracy");
    chart.write_both(&stem)?;
    Ok(stem)
}

/// `2.7e-15` as chart markup `2.7·10^{−15}`.
fn sci(v: f64) -> String {
    if !v.is_finite() || v <= 0.0 {
        return format!("{v}");
    }
    let e = v.log10().floor() as i32;
    let m = v / 10f64.powi(e);
    let (m, e) = if format!("{m:.1}") == "10.0" {
        (1.0, e + 1)
    } else {
        (m, e)
    };
    let exp = if e < 0 {
        format!("\u{2212}{}", -e)
    } else {
        e.to_string()
    };
    format!("{m:.1}\u{00b7}10^{{{exp}}}")
}

/// α → method → (x, relative error as drawn), x ascending.
type Curves = BTreeMap<String, BTreeMap<String, Vec<(f64, f64)>>>;

fn read_curves(dir: &Path) -> Result<Curves, Box<dyn Error>> {
    let csv = Csv::read(&dir.join("ml_error_vs_x.csv"))?;
    let (ca, cx, cm, ce) = (
        csv.col("alpha")?,
        csv.col("x")?,
        csv.col("method")?,
        csv.col("rel_error")?,
    );
    let mut curves = Curves::new();
    for r in &csv.rows {
        let x = num(&r[cx])?;
        let e = clamp_err(num(&r[ce])?);
        curves
            .entry(r[ca].clone())
            .or_default()
            .entry(r[cm].clone())
            .or_default()
            .push((x, e));
    }
    for by_method in curves.values_mut() {
        for pts in by_method.values_mut() {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
    }
    Ok(curves)
}

/// A line through the points where consecutive points are neighbours on the x grid of the
/// α; a gap (points the method declined) breaks the line.
fn broken_line(pts: &[(f64, f64)], grid: &[f64]) -> Vec<(f64, f64)> {
    let idx = |x: f64| grid.iter().position(|&g| g == x);
    let mut out = Vec::with_capacity(pts.len());
    let mut prev: Option<usize> = None;
    for &(x, e) in pts {
        let i = idx(x);
        if let (Some(p), Some(i)) = (prev, i)
            && i != p + 1
        {
            out.push((f64::NAN, f64::NAN));
        }
        out.push((x, e));
        prev = i;
    }
    out
}

/// The maximum of the (clamped) errors in each decade [10^k, 10^(k+1)) of x, drawn at the
/// geometric mean of the decade's x values.
fn decade_max(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    // decade → (Σ ln x, count, max error)
    let mut bins: BTreeMap<i32, (f64, f64, f64)> = BTreeMap::new();
    for &(x, e) in pts {
        // The grid's decades are computed values: nudge 0.99999999e-3 into the 1e-3 decade.
        let k = (x.log10() + 1e-9).floor() as i32;
        let b = bins.entry(k).or_insert((0.0, 0.0, 0.0));
        b.0 += x.ln();
        b.1 += 1.0;
        b.2 = b.2.max(e);
    }
    bins.into_values()
        .map(|(sl, n, e)| ((sl / n).exp(), e))
        .collect()
}

/// The points of a line from [`broken_line`] that have no neighbour to join.
fn isolated(line: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let gap = |i: Option<usize>| i.and_then(|i| line.get(i)).is_none_or(|p| p.0.is_nan());
    (0..line.len())
        .filter(|&i| !line[i].0.is_nan() && gap(i.checked_sub(1)) && gap(Some(i + 1)))
        .map(|i| line[i])
        .collect()
}

fn x_grid(by_method: &BTreeMap<String, Vec<(f64, f64)>>) -> Vec<f64> {
    let mut g: Vec<f64> = by_method
        .values()
        .flat_map(|v| v.iter().map(|p| p.0))
        .collect();
    g.sort_by(f64::total_cmp);
    g.dedup();
    g
}

/// (α, method, per-decade maxima) of the overview chart.
type Binned = (String, &'static str, Vec<(f64, f64)>);

fn error_vs_x(dir: &Path, curves: &Curves) -> Result<Vec<PathBuf>, Box<dyn Error>> {
    let mut written = Vec::new();
    let base = |title: String| {
        Chart::new(title, "x", error_axis_label())
            .with_scales(Scale::Log10, Scale::Log10)
            .with_grid(true)
            .with_size(960, 760)
    };

    // Overview: the two methods that cover the whole domain, every α. Raw, their errors
    // flicker between 0 and an ulp or two from one x to the next; the maximum over each
    // decade of x reads better, and the per-α charts below show the raw values.
    let mut binned: Vec<Binned> = Vec::new();
    for (alpha, by_method) in curves {
        for name in ["mittagleffler_crate", "composite"] {
            if let Some(pts) = by_method.get(name) {
                binned.push((alpha.clone(), name, decade_max(pts)));
            }
        }
    }
    // Both stay far below the cap: fit the top to the data, with room for the legend.
    let top = binned
        .iter()
        .flat_map(|b| b.2.iter().map(|p| p.1))
        .fold(ERR_FLOOR, f64::max);
    let mut all = Chart::new(
        "Relative error of E_{\u{03b1}}(\u{2212}x): composite vs the mittagleffler crate",
        "x (each point: the maximum over one decade of x)",
        "max relative error in the decade (0 drawn at 10^{\u{2212}17})",
    )
    .with_scales(Scale::Log10, Scale::Log10)
    .with_grid(true)
    .with_size(960, 760)
    .with_y_range(ERR_FLOOR / 10.0, 10f64.powf(top.log10().ceil() + 1.5))
    .with_legend(LegendPos::TopLeft);
    let alphas: Vec<&String> = curves.keys().collect();
    for (alpha, name, pts) in binned {
        let k = alphas.iter().position(|a| **a == alpha).unwrap_or(0);
        let (label, dash, marker, open) = if name == "composite" {
            ("composite (ml_neg)", Dash::Solid, Marker::Circle, false)
        } else {
            ("mittagleffler crate", Dash::Dashed, Marker::Square, true)
        };
        let mut s = Series::line_points(format!("{label}, \u{03b1} = {alpha}"), pts)
            .with_color(PALETTE[k % PALETTE.len()])
            .with_dash(dash)
            .with_marker(marker);
        if open {
            s = s.open_markers();
        }
        all.push(s);
    }
    let stem = dir.join("ml_error_vs_x");
    all.write_both(&stem)?;
    written.push(stem);

    // One chart per α with every method.
    for (alpha, by_method) in curves {
        let grid = x_grid(by_method);
        let mut chart = base(format!(
            "Relative error of E_{{\u{03b1}}}(\u{2212}x), \u{03b1} = {alpha}, per method"
        ))
        // Capped errors lie at 10: the legend (top left) goes above them.
        .with_y_range(ERR_FLOOR / 10.0, 1e10)
        .with_legend(LegendPos::TopLeft);
        for l in &LOOKS {
            let Some(pts) = by_method.get(l.name) else {
                continue;
            };
            let cov = 100.0 * pts.len() as f64 / grid.len() as f64;
            let label = if pts.len() == grid.len() {
                l.label.to_string()
            } else {
                format!("{} (answers at {cov:.0}% of the x values)", l.label)
            };
            chart.push(
                Series::line(label, broken_line(pts, &grid))
                    .with_color(l.color)
                    .with_dash(l.dash),
            );
            // A point with no neighbour on the line draws no segment: mark it instead.
            let lone = isolated(&broken_line(pts, &grid));
            if !lone.is_empty() {
                chart.push(
                    Series::points("", lone)
                        .with_color(l.color)
                        .with_marker(l.marker),
                );
            }
        }
        for name in by_method.keys().filter(|n| look(n).is_none()) {
            eprintln!("alpha {alpha}: method {name} has no look; left out");
        }
        let stem = dir.join(format!("ml_error_vs_x_a{alpha}"));
        chart.write_both(&stem)?;
        written.push(stem);
    }
    Ok(written)
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: ml_chart DIR (the --out-dir of ml_bench)")?,
    );
    let mut stems = vec![speed_accuracy(&dir)?];
    stems.extend(error_vs_x(&dir, &read_curves(&dir)?)?);
    for s in stems {
        println!("wrote {}.svg and {}.png", s.display(), s.display());
    }
    Ok(())
}
