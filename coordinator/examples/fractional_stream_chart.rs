//! The fractional model's random stream versions against the exact law: for each point of the
//! run files given (point estimator, no switch), z = (mean − exact)/sem at every bin, against t,
//! one line per file and point, labelled with the point and its stream version (a colour per
//! point, dashed for stream 1).
//!
//! Run: `cargo run --release -p granular --example fractional_stream_chart -- OUT_STEM RUN.mcap…`
//! (writes OUT_STEM.svg and OUT_STEM.png). `figures/fractional/stream_exact_z` is drawn from a
//! stream-1 and a stream-2 run of `--gamma 3/7,1 --realizations 400000 --seed 11`.

use std::error::Error;
use std::path::Path;

use coordinator::ops::report::fractional::exact_density;
use coordinator::ops::report::{curve, open_run};
use plot::{Chart, Dash, LegendPos, PALETTE, Scale, Series};
use worker::models::ModelSpec;
use worker::models::fractional::{Estimator, StreamVersion};

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (stem, runs) = args
        .split_first()
        .ok_or("usage: fractional_stream_chart OUT_STEM RUN.mcap…")?;
    let mut chart = Chart::new(
        "fractional model: ensemble mean against the exact law, per bin",
        "t",
        "z = (mean \u{2212} exact) / standard error",
    )
    .with_scales(Scale::Log10, Scale::Linear)
    .with_grid(true)
    .with_size(900, 560)
    .with_legend(LegendPos::TopLeft);
    let mut k = 0;
    for path in runs {
        let run = open_run(Path::new(path))?;
        for (i, spec) in run.plan.points.iter().enumerate() {
            let ModelSpec::Fractional(p) = &spec.model else {
                continue;
            };
            if p.switch.is_some() || p.estimator != Estimator::Point {
                continue;
            }
            let Some(series) = run.series(i, "density") else {
                continue;
            };
            let z: Vec<(f64, f64)> = curve(series)
                .into_iter()
                .filter(|r| r.2 > 0.0)
                .map(|(t, mean, sem)| (t, (mean - exact_density(p, t)) / sem))
                .collect();
            let n = series.rows.last().map_or(0, |r| r.n);
            let mut s = Series::line(
                format!(
                    "{}, stream {}, {n} realizations",
                    spec.label,
                    p.stream.number()
                ),
                z,
            )
            .with_color(PALETTE[i % PALETTE.len()]);
            if p.stream == StreamVersion::V1 {
                s = s.with_dash(Dash::Dashed);
            }
            chart.push(s);
            k += 1;
        }
    }
    if k == 0 {
        return Err("no point-estimator point without a switch in the runs".into());
    }
    chart.write_both(stem)?;
    println!("{stem}.svg, {stem}.png: {k} curves");
    Ok(())
}
