//! The tapping model through the real runtime: bit-identical results for any worker count,
//! replay of a replica, the per-tap coordination number against `granular analyze` of the
//! stored snapshots, the same structure from a snapshot's CSV as from the MCAP file, and bad
//! input.

mod util;

use util::*;

fn tapping<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        "tapping",
        "--disks",
        "150",
        "--taps",
        "4",
        "--replicas",
        "3",
        "--snapshot-every",
        "2",
        "--seed",
        "7",
        "--quiet",
    ];
    v.extend_from_slice(extra);
    v
}

fn series<'a>(points: &'a serde_json::Value, observable: &str) -> &'a serde_json::Value {
    points
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["observable"] == observable)
        .unwrap_or_else(|| panic!("no observable {observable}"))
}

#[test]
fn tapping_is_bit_identical_for_any_worker_count_and_structure_matches_analyze() {
    let dir = test_dir("tapping-determinism");
    ok(&dir, &tapping(&["--workers", "1", "--out", "w1.mcap"]));
    let reference = points(&dir, "w1.mcap");
    // 10 scalar observables and 7 connectivity fractions, one value per tap 0..=4
    assert_eq!(reference.as_array().unwrap().len(), 17);
    ok(&dir, &tapping(&["--workers", "3", "--out", "w3.mcap"]));
    assert_eq!(
        points(&dir, "w3.mcap"),
        reference,
        "workers 3 differ from 1"
    );
    let density = series(&reference, "density");
    assert_eq!(density["n"].as_array().unwrap().len(), 5);
    for (k, m) in density["mean"].as_array().unwrap().iter().enumerate() {
        let m = m.as_f64().unwrap();
        assert!((0.6..0.92).contains(&m), "tap {k}: bulk density {m}");
    }
    // the connectivity fractions of a tap add up to 1
    for k in 0..5 {
        let total: f64 = (0..=6)
            .map(|p| {
                series(&reference, &format!("connectivity_{p}"))["mean"][k]
                    .as_f64()
                    .unwrap()
            })
            .sum();
        assert!((total - 1.0).abs() < 1e-12, "tap {k}: Σ N_c^(p) = {total}");
    }
    // replay of a replica from its seed
    let v: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "replay",
            "w3.mcap",
            "--point",
            "0",
            "--realization",
            "2",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(v["matches"], true, "replay of replica 2: {v}");
    // replay of a replica's first taps against its step records
    let v: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "replay",
            "w3.mcap",
            "--point",
            "0",
            "--realization",
            "1",
            "--steps",
            "2",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(
        v["matches"], true,
        "replay of replica 1's first 2 taps: {v}"
    );
    assert_eq!(v["series"][0]["values"].as_array().unwrap().len(), 3, "{v}");
    // the per-tap coordination number is what `analyze` finds in the stored snapshots
    let a: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["analyze", "w1.mcap", "--tap", "2", "--json"])).unwrap();
    let tap = &a["taps"][0];
    assert_eq!(tap["replicas"], 3, "{tap}");
    let analyzed = tap["summary"]["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| (c["cutoff"].as_f64().unwrap() - 1.04).abs() < 1e-12)
        .expect("cutoff 1.04")["mean"]
        .as_f64()
        .unwrap();
    let streamed = series(&reference, "coordination")["mean"][2]
        .as_f64()
        .unwrap();
    assert!(
        (analyzed - streamed).abs() < 1e-12,
        "⟨N_c⟩ at tap 2: analyze {analyzed}, run {streamed}"
    );
    // the same packing from CSV gives the same structure as from the MCAP file
    let file = coordinator::runfile::reader::read_run(&dir.join("w1.mcap")).unwrap();
    let snap = file
        .records
        .iter()
        .find(|r| r.kind == "snapshot" && r.value["tap"] == 2 && r.value["realization"] == 1)
        .expect("snapshot of tap 2, replica 1");
    let d = snap.value["diameter"].as_f64().unwrap();
    let mut csv = String::from("x,y,d\n");
    for c in snap.value["centres"].as_array().unwrap() {
        csv.push_str(&format!(
            "{:?},{:?},{d:?}\n",
            c[0].as_f64().unwrap(),
            c[1].as_f64().unwrap()
        ));
    }
    std::fs::write(dir.join("snap.csv"), csv).unwrap();
    let from_csv: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &["analyze", "snap.csv", "--box-width", "1", "--json"],
    ))
    .unwrap();
    let from_mcap: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "analyze",
            "w1.mcap",
            "--tap",
            "2",
            "--replica",
            "1",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(
        from_csv["snapshots"][0]["summary"], from_mcap["snapshots"][0]["summary"],
        "structure of the same packing from CSV and from MCAP"
    );
    assert_eq!(
        from_csv["snapshots"][0]["cells"],
        from_mcap["snapshots"][0]["cells"]
    );
}

#[test]
fn bad_tapping_input_is_refused_with_exit_code_2_and_no_file() {
    let dir = test_dir("tapping-bad");
    let cases: &[(&[&str], &str)] = &[
        (&["--disks", "0"], "--disks"),
        (&["--disks", "100000"], "--disks"),
        (&["--eps0", "0"], "--eps0"),
        (&["--eps0", "1.5"], "--eps0"),
        (&["--mu", "-0.1"], "--mu"),
        (&["--beta0", "1.5"], "--beta0"),
        (&["--v0", "0"], "--v0"),
        (&["--xi", "-1"], "--xi"),
        (&["--taps", "0"], "--taps"),
        (&["--switch", "3:0.5"], "--switch"),
        (&["--switch", "3:0.5@9"], "--switch"),
        (&["--eps0", "nan"], "--eps0"),
    ];
    assert_refused(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "50",
            "--taps",
            "3",
            "--replicas",
            "1",
            "--out",
            "x.mcap",
        ],
        cases,
        "x.mcap",
    );
    // the example config parses; flags override it (a small run)
    let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/tapping.toml");
    ok(
        &dir,
        &[
            "run",
            "--config",
            example.to_str().unwrap(),
            "tapping",
            "--disks",
            "60",
            "--xi",
            "2",
            "--taps",
            "2",
            "--replicas",
            "2",
            "--quiet",
            "--out",
            "example.mcap",
        ],
    );
    let v = inspect(&dir, "example.mcap");
    let plan = &v["config"]["plan"];
    assert_eq!(plan["points"].as_array().unwrap().len(), 1, "{plan}");
    assert_eq!(
        plan["points"][0]["model"]["tapping"]["snapshot_every"], 100,
        "{plan}"
    );
    assert_eq!(plan["points"][0]["realizations"], 2, "{plan}");
    // analyze: a tap or replica the file does not hold, and a run without snapshots
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "60",
            "--taps",
            "2",
            "--replicas",
            "1",
            "--snapshot-every",
            "2",
            "--quiet",
            "--out",
            "s.mcap",
        ],
    );
    for (extra, needle) in [
        (&["--tap", "1"][..], "--tap 1"),
        (&["--replica", "4"][..], "--replica 4"),
    ] {
        let mut args = vec!["analyze", "s.mcap"];
        args.extend_from_slice(extra);
        let out = run(&dir, &args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{extra:?}: {stderr}");
    }
}

/// Non-default rules through the binaries: bit-identical for 1 and 3 workers, replay matches,
/// the rules are in the label and the stored config, they change the result, and
/// `--diagnostics` adds its 10 observables without changing the others (nor the seeds), and
/// `--max-collisions` stops a settle at its cap.
#[test]
fn non_default_rules_are_bit_identical_for_any_worker_count_and_diagnostics_change_nothing() {
    let dir = test_dir("tapping-rules");
    let rules = [
        "--rules",
        "text",
        "--rule",
        "lift-move=program",
        "--diagnostics",
    ];
    let with = |extra: &[&'static str]| {
        let mut v = rules.to_vec();
        v.extend_from_slice(extra);
        v
    };
    ok(
        &dir,
        &tapping(&with(&["--workers", "1", "--out", "r1.mcap"])),
    );
    let reference = points(&dir, "r1.mcap");
    // 10 scalar observables, 7 connectivity fractions, 10 diagnostics
    assert_eq!(reference.as_array().unwrap().len(), 27);
    ok(
        &dir,
        &tapping(&with(&["--workers", "3", "--out", "r3.mcap"])),
    );
    assert_eq!(
        points(&dir, "r3.mcap"),
        reference,
        "workers 3 differ from 1"
    );
    let v = inspect(&dir, "r1.mcap");
    let label = v["points"][0]["label"].as_str().unwrap().to_string();
    assert!(
        label.contains("floor-kick=none") && label.contains("lift-off=stopped"),
        "{label}"
    );
    let stored = v["config"]["plan"]["points"][0]["model"]["tapping"]["disks"].clone();
    assert_eq!(stored["rules"]["lift_move"], "program", "{stored}");
    assert_eq!(stored["rules"]["momentum"], "zeroed", "{stored}");
    assert_eq!(stored["rules"]["stop_support"], "any", "{stored}");
    assert_eq!(stored["floor_kick"], 0.0, "{stored}");
    let replay: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "replay",
            "r3.mcap",
            "--point",
            "0",
            "--realization",
            "1",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(replay["matches"], true, "{replay}");
    // the engine's rules, with and without diagnostics
    ok(&dir, &tapping(&["--workers", "2", "--out", "e.mcap"]));
    ok(
        &dir,
        &tapping(&["--workers", "2", "--diagnostics", "--out", "ed.mcap"]),
    );
    let (e, ed) = (points(&dir, "e.mcap"), points(&dir, "ed.mcap"));
    for p in e.as_array().unwrap() {
        let o = p["observable"].as_str().unwrap();
        assert_eq!(
            series(&ed, o)["mean"],
            p["mean"],
            "{o} changed by --diagnostics"
        );
        assert_eq!(series(&ed, o)["sem"], p["sem"], "{o}");
    }
    assert_ne!(
        series(&reference, "density")["mean"],
        series(&e, "density")["mean"],
        "the rules made no difference"
    );
    // the diagnostics are counts of disks and collisions: the collisions by kind add up
    let tap = |o: &str, k: usize| series(&ed, o)["mean"][k].as_f64().unwrap();
    for k in 0..5 {
        let kinds: f64 = [
            "collisions_moving",
            "collisions_stopped",
            "collisions_floor",
            "collisions_wall",
        ]
        .iter()
        .map(|o| tap(o, k))
        .sum();
        assert!(
            (kinds - tap("collisions", k)).abs() < 1e-9,
            "tap {k}: {kinds}"
        );
        assert!(tap("unsupported", k) <= 150.0 && tap("stopped_moving", k) <= 150.0);
        for o in ["collisions_zero_time", "collisions_late"] {
            assert!(tap(o, k) <= tap("collisions", k), "tap {k}: {o}");
        }
    }
    // a bad rule is refused with exit code 2 and no file
    let out = run(
        &dir,
        &tapping(&["--rule", "lift-off=never", "--out", "bad.mcap"]),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("any, stopped"));
    assert!(!dir.join("bad.mcap").exists());
    // a cap of 3000 collisions ends every settle at the cap (150 disks need ≈ 2·10⁴), with
    // the disks still moving counted in stopped_by_cap; the default cap is not reached
    ok(
        &dir,
        &tapping(&["--max-collisions", "3000", "--out", "cap.mcap"]),
    );
    let capped = points(&dir, "cap.mcap");
    for k in 0..5 {
        let at = |p: &serde_json::Value, o: &str| series(p, o)["mean"][k].as_f64().unwrap();
        assert_eq!(at(&capped, "collisions"), 3000.0, "tap {k}");
        assert!(at(&capped, "stopped_by_cap") > 0.0, "tap {k}");
        assert_eq!(at(&reference, "stopped_by_cap"), 0.0, "tap {k}");
    }
    // so is a zero collision cap
    let out = run(
        &dir,
        &tapping(&["--max-collisions", "0", "--out", "bad.mcap"]),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-collisions"));
    assert!(!dir.join("bad.mcap").exists());
}
