//! Writes a small, fixed sample run file, for testing readers of the layout (e.g.
//! the Python package in `python/`) against the Rust writer.
//!
//! `cargo run -p granular --example write_sample_run -- OUT.mcap [--expect OUT.json]`
//!
//! With `--expect`, also writes what the Rust reader makes of the file, as the `inspect --json`
//! document ([`coordinator::runfile::reader::RunFile::inspect_json`]).

use std::{collections::BTreeMap, path::PathBuf};

use coordinator::runfile::reader::read_run;
use coordinator::runfile::records::{EnsembleRow, RunMeta, UnitRecord};
use coordinator::runfile::writer::RunWriter;

fn awkward(i: usize) -> f64 {
    let xs = [
        0.1 + 0.2,
        1.0 / 3.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -0.0,
        123_456_789.123_456_79,
        std::f64::consts::PI * 1e-7,
        9_007_199_254_740_994.0,
        2.0 / 3.0 * 1e21,
    ];
    xs[i % xs.len()] * if i.is_multiple_of(2) { 1.0 } else { -1.0 }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (out, expect) = match args.as_slice() {
        [out] => (PathBuf::from(out), None),
        [out, flag, json] if flag == "--expect" => (PathBuf::from(out), Some(PathBuf::from(json))),
        _ => return Err("usage: write_sample_run OUT.mcap [--expect OUT.json]".into()),
    };
    let meta = RunMeta {
        config: serde_json::json!({
            "model": {"kind": "fractional", "alpha": 0.7, "beta": 0.1 + 0.2},
            "points": [{"label": "low", "rate": 1e-3}, {"label": "high", "rate": 2.5}],
            "realizations": 6,
        }),
        master_seed: 0xdead_beef_0123_4567,
        program_version: env!("CARGO_PKG_VERSION").into(),
        protocol_version: proto::PROTOCOL_VERSION,
        run_id: "sample".into(),
        started: "2026-01-01T00:00:00Z".into(),
        command_line: "write_sample_run".into(),
        source_revision: None,
    };
    let mut w = RunWriter::create(&out, &meta)?;
    let labels = ["low", "high"];
    let axis: Vec<f64> = (0..8).map(|i| f64::from(i) * 0.125).collect();
    for unit in 0..4u64 {
        let point = (unit % 2) as u32;
        for r in 0..3 {
            let realization = unit / 2 * 3 + r;
            let values: Vec<f64> = (0..8).map(|i| awkward(i + realization as usize)).collect();
            w.write_trace(
                point,
                labels[point as usize],
                realization,
                "t",
                &axis,
                &values,
            )?;
        }
        w.write_unit(
            &UnitRecord {
                unit,
                point,
                label: labels[point as usize].into(),
                first_realization: unit / 2 * 3,
                realizations: 3,
                worker: (unit % 2) as u32,
                lease: unit + 1,
                wall_ns: 1_000 * (unit + 1),
                digests: vec![u64::MAX - unit, unit, 0x0123_4567_89ab_cdef],
            },
            1_000_000 * (unit + 1),
        )?;
    }
    for point in 0..2u32 {
        let rows = |k: usize, shift: usize| -> Vec<EnsembleRow> {
            (0..k)
                .map(|i| EnsembleRow {
                    axis: i as f64 * 0.1,
                    mean: awkward(i + shift),
                    sem: if i == 0 {
                        f64::NAN
                    } else {
                        awkward(i + shift + 1).abs() / 7.0
                    },
                    n: 6,
                })
                .collect()
        };
        let label = labels[point as usize];
        w.write_ensemble(point, label, "density", "t", &rows(10, point as usize))?;
        w.write_ensemble(point, label, "angle", "theta", &rows(5, 3))?;
    }
    let timing: BTreeMap<String, String> = [("wall_s".to_string(), "0.25".to_string())]
        .into_iter()
        .collect();
    w.write_metadata("timing", timing)?;
    w.finish()?;
    if let Some(expect) = expect {
        let doc = read_run(&out)?.inspect_json();
        std::fs::write(expect, serde_json::to_string(&doc)? + "\n")?;
    }
    Ok(())
}
