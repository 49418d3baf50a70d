//! Writes a demonstration chart: `cargo run -p granular --example plot_demo -- OUT_DIR`
//! produces OUT_DIR/demo.svg and OUT_DIR/demo.png (and a linear-axis demo_lin.*).

use std::path::PathBuf;

use plot::{Chart, Dash, LegendPos, Scale, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out)?;

    // Log–log: a power law with error bars, a logarithmic relaxation, and a guide line.
    let ts: Vec<f64> = (0..=30).map(|i| 10f64.powf(f64::from(i) * 0.15)).collect();
    let power: Vec<(f64, f64)> = ts.iter().map(|&t| (t, 0.5 * t.powf(-0.4))).collect();
    let err: Vec<f64> = power.iter().map(|p| 0.12 * p.1).collect();
    let logr: Vec<(f64, f64)> = ts
        .iter()
        .map(|&t| (t, 0.35 / (1.0 + 0.8 * t.ln())))
        .collect();
    let guide: Vec<(f64, f64)> = [1.0, 3e4]
        .iter()
        .map(|&t: &f64| (t, 0.8 * t.powf(-0.5)))
        .collect();
    let chart = Chart::new(
        "Compaction of a tapped granular column",
        "tap number t",
        "1 \u{2212} \u{03c1}(t)/\u{03c1}_{\u{221e}}",
    )
    .with_scales(Scale::Log10, Scale::Log10)
    .with_series(Series::points("fractional model, \u{03b1} = 0.4", power).with_y_err(err))
    .with_series(Series::line_points("logarithmic law", logr).open_markers())
    .with_series(Series::line("t^{\u{2212}1/2} guide", guide).with_dash(Dash::Dashed))
    .with_legend(LegendPos::BottomLeft);
    chart.write_both(out.join("demo"))?;

    // Linear axes with a grid.
    let xs: Vec<(f64, f64)> = (0..=40)
        .map(|i| f64::from(i) * 0.25)
        .map(|x| (x, (-x / 3.0).exp() * x.cos()))
        .collect();
    let lin = Chart::new("Damped oscillation", "x", "y")
        .with_grid(true)
        .with_series(Series::line("e^{\u{2212}x/3} cos x", xs));
    lin.write_both(out.join("demo_lin"))?;

    println!("wrote {}", out.join("demo.{svg,png}").display());
    Ok(())
}
