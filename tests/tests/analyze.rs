//! `granular analyze` end to end: a CSV packing analysed by the real binary gives the library's
//! numbers (text, `--json`, `--out` files), and every bad input is refused with a message
//! naming the problem, exit code 2, and no file written.

mod util;

use std::f64::consts::PI;
use util::*;
use worker::structure::{Disk, StructureParameters, analyze, csv};

/// A patch of the triangular lattice of touching disks (d = 1), slightly rotated.
fn lattice() -> Vec<Disk> {
    let (s, c) = 0.2f64.sin_cos();
    let mut v = Vec::new();
    for r in 0..10 {
        for k in 0..12 {
            let x = k as f64 + 0.5 * (r % 2) as f64;
            let y = r as f64 * 3f64.sqrt() / 2.0;
            v.push(Disk {
                x: c * x - s * y + 3.0,
                y: s * x + c * y + 1.0,
                d: 1.0,
            });
        }
    }
    v
}

#[test]
fn a_csv_packing_gives_the_library_numbers() {
    let dir = test_dir("analyze-csv");
    let disks = lattice();
    std::fs::write(dir.join("p.csv"), csv::write_disks(&disks)).unwrap();
    std::fs::create_dir(dir.join("figs")).unwrap();
    let out = ok(&dir, &["analyze", "p.csv", "--json", "--out", "figs"]);
    let v: serde_json::Value = serde_json::from_str(&out).expect("--json is JSON");
    let lib = analyze(&disks, None, &StructureParameters::default()).unwrap();
    let snap = &v["snapshots"][0];
    let cells = snap["cells"].as_array().unwrap();
    assert_eq!(cells.len(), lib.cells.len());
    assert!(cells.len() >= 40, "{} closed cells", cells.len());
    let hexagon = 6.0 / (PI * 3f64.sqrt());
    for (c, l) in cells.iter().zip(&lib.cells) {
        let zeta = c["shape_factor"].as_f64().unwrap();
        assert_eq!(zeta, l.shape_factor, "ζ round-trips exactly through --json");
        assert!((zeta - hexagon).abs() < 1e-12, "ζ = {zeta}");
        assert_eq!(c["class"], "G1");
    }
    let pores = snap["pores"].as_array().unwrap();
    assert_eq!(pores.len(), lib.pores.len());
    for (p, l) in pores.iter().zip(&lib.pores) {
        assert_eq!(p["free_volume"].as_f64().unwrap(), l.free_volume);
    }
    let per_disk = snap["disks"].as_array().unwrap();
    assert_eq!(per_disk.len(), disks.len());
    for (i, d) in per_disk.iter().enumerate() {
        let got: Vec<u64> = d["contacts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        let want: Vec<u64> = lib
            .contact_numbers
            .iter()
            .map(|c| u64::from(c[i]))
            .collect();
        assert_eq!(got, want, "disk {i}");
    }
    let summary = &v["taps"][0]["summary"];
    assert_eq!(summary["closed_cells"], lib.summary.closed_cells);
    assert_eq!(summary["contacts"][1]["cutoff"], 1.04);
    assert_eq!(
        summary["contacts"][1]["mean"].as_f64().unwrap(),
        lib.summary.contacts[1].mean
    );
    for f in [
        "tessellation.svg",
        "tessellation.png",
        "shape_factor.svg",
        "shape_factor.png",
        "free_volume.svg",
        "free_volume.png",
        "distributions.csv",
    ] {
        let len = std::fs::metadata(dir.join("figs").join(f))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 100, "{f} missing or empty");
    }
    let dist = std::fs::read_to_string(dir.join("figs/distributions.csv")).unwrap();
    // P(ζ) has unit area: Σ density·width over the shape-factor rows
    let area: f64 = dist
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("shape_factor,"))
        .map(|l| {
            let f: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            f[2] * (f[1] - f[0])
        })
        .sum();
    assert!((area - 1.0).abs() < 1e-9, "P(ζ) area {area}");
    // the text report names the classes and the contacts
    let text = ok(&dir, &["analyze", "p.csv", "--cutoff", "1.04"]);
    assert!(text.contains("G1") && text.contains("1.04d"), "{text}");
}

#[test]
fn every_bad_input_is_refused_with_exit_code_2_and_no_file() {
    let good = csv::write_disks(&lattice());
    let cases: &[(&str, &str, &[&str], &str)] = &[
        ("overlap", "x,y,d\n0,0,1\n0.9,0,1\n0,2,1\n", &[], "overlap"),
        ("two-disks", "0,0,1\n2,0,1\n", &[], "at least 3 disks"),
        ("nan", "0,0,1\n2,0,1\nnan,1,1\n", &[], "not finite"),
        ("malformed", "0,0,1\n2,0\n0,2,1\n", &[], "line 2"),
        ("text", "0,0,1\n2,zero,1\n0,2,1\n", &[], "line 2"),
        ("collinear", "0,0,1\n2,0,1\n4,0,1\n", &[], "collinear"),
        (
            "outside-box",
            "0.2,1,1\n2,1,1\n1,2.5,1\n",
            &["--box-width", "3"],
            "left wall",
        ),
        ("cutoff", &good, &["--cutoff", "0.9"], "--cutoff"),
        (
            "tolerance",
            &good,
            &["--overlap-tolerance", "1"],
            "--overlap-tolerance",
        ),
        ("tap-on-csv", &good, &["--tap", "3"], "--tap"),
        ("out-missing", &good, &["--out", "nowhere"], "nowhere"),
        ("out-is-file", &good, &["--out", "p.csv"], "--out"),
    ];
    for (case, text, extra, needle) in cases {
        let dir = test_dir(&format!("analyze-bad-{case}"));
        std::fs::write(dir.join("p.csv"), text).unwrap();
        std::fs::create_dir(dir.join("figs")).unwrap();
        let mut args = vec!["analyze", "p.csv"];
        args.extend_from_slice(extra);
        if !extra.contains(&"--out") {
            args.extend_from_slice(&["--out", "figs"]);
        }
        let out = run(&dir, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{case}: {args:?} gave {} with\n{stderr}",
            out.status
        );
        assert!(
            stderr.to_lowercase().contains(&needle.to_lowercase()),
            "{case}: message does not mention {needle:?}:\n{stderr}"
        );
        let written: Vec<_> = std::fs::read_dir(dir.join("figs"))
            .unwrap()
            .flatten()
            .collect();
        assert!(written.is_empty(), "{case}: files were written");
    }
    // a missing input file, an MCAP run (not supported yet), existing outputs without --force
    let dir = test_dir("analyze-bad-files");
    std::fs::write(dir.join("p.csv"), &good).unwrap();
    std::fs::write(dir.join("run.mcap"), b"not yet").unwrap();
    std::fs::write(dir.join("distributions.csv"), b"keep me").unwrap();
    for (args, needle) in [
        (&["analyze", "missing.csv"][..], "missing.csv"),
        (&["analyze", "run.mcap"][..], "not a granular run file"),
        (&["analyze", "p.csv", "--out", "."][..], "--force"),
    ] {
        let out = run(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    assert_eq!(
        std::fs::read(dir.join("distributions.csv")).unwrap(),
        b"keep me"
    );
    assert!(!dir.join("tessellation.svg").exists());
}

/// A run of several points is never pooled: `analyze` without `--point` is refused naming the
/// points, `--point P` analyses that point alone and says which, and the JSON carries it.
#[test]
fn the_points_of_a_run_are_analysed_apart() {
    let dir = test_dir("analyze-points");
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--xi",
            "1,3",
            "--disks",
            "120",
            "--taps",
            "2",
            "--replicas",
            "2",
            "--snapshot-every",
            "2",
            "--workers",
            "1",
            "--out",
            "two.mcap",
            "--quiet",
        ],
    );
    let o = run(&dir, &["analyze", "two.mcap", "--tap", "2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--point") && err.contains("xi=1%") && err.contains("xi=3%"),
        "{err}"
    );
    let text = ok(&dir, &["analyze", "two.mcap", "--tap", "2", "--point", "1"]);
    assert!(
        text.contains("point 1 (type=A xi=3%), tap 2 (2 replicas)"),
        "{text}"
    );
    assert!(
        text.contains("disks                 240"),
        "2 replicas of 120: {text}"
    );
    let v: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &["analyze", "two.mcap", "--point", "0", "--json"],
    ))
    .unwrap();
    assert!(
        v["taps"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t["point"] == 0)
    );
    assert!(
        v["snapshots"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["point"] == 0)
    );
    let o = run(&dir, &["analyze", "two.mcap", "--point", "7"]);
    assert_eq!(o.status.code(), Some(2));
}
