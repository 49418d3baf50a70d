//! Observation outside the seed (issue 31): snapshots, traces, diagnostics, the coordination
//! cutoff and checkpoints never change a realization. The same seed gives the same
//! realizations (digests, and the step records) with or without them, for every model, and
//! `replay` adds snapshots to a realization of a run made without them.

mod util;

use std::path::Path;
use util::*;

/// The step records' values of `observable` per (realization, step).
fn steps(path: &Path, observable: &str) -> Vec<(u64, u64, Option<f64>)> {
    let f = coordinator::runfile::reader::read_run(path).unwrap();
    let mut v: Vec<_> = f
        .records
        .iter()
        .filter(|r| r.kind == "step")
        .map(|r| {
            (
                r.value["realization"].as_u64().unwrap(),
                r.value["step"].as_u64().unwrap(),
                r.value[observable].as_f64(),
            )
        })
        .collect();
    v.sort_by_key(|&(r, s, _)| (r, s));
    v
}

const TAPPING: [&str; 14] = [
    "run",
    "tapping",
    "--disks",
    "150",
    "--taps",
    "6",
    "--replicas",
    "3",
    "--seed",
    "3",
    "--workers",
    "2",
    "--quiet",
    "--force",
];

#[test]
fn tapping_replicas_are_the_same_with_or_without_observation() {
    let dir = test_dir("observation-tapping");
    let run_with = |out: &str, extra: &[&str]| {
        ok(&dir, &[&TAPPING[..], extra, &["--out", out]].concat());
    };
    run_with("plain.mcap", &[]);
    run_with(
        "observed.mcap",
        &["--snapshot-every", "2", "--checkpoint-every", "1"],
    );
    run_with("diagnosed.mcap", &["--diagnostics", "--cutoff", "1.1"]);
    let (plain, observed) = (dir.join("plain.mcap"), dir.join("observed.mcap"));
    assert_eq!(
        digests(&plain),
        digests(&observed),
        "snapshots changed a replica"
    );
    for obs in ["global_density", "density", "coordination", "collisions"] {
        assert_eq!(steps(&plain, obs), steps(&observed, obs), "{obs}");
    }
    // diagnostics add observables and the cutoff changes what coordination counts; the
    // trajectory (its densities and collisions) is the same
    let diagnosed = dir.join("diagnosed.mcap");
    for obs in ["global_density", "density", "collisions"] {
        assert_eq!(steps(&plain, obs), steps(&diagnosed, obs), "{obs}");
    }
    assert_ne!(
        steps(&plain, "coordination"),
        steps(&diagnosed, "coordination"),
        "the cutoff should change the coordination number"
    );

    // replay adds snapshots to a replica of the run without them: the same as the run with
    let v: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "replay",
            "plain.mcap",
            "--point",
            "0",
            "--realization",
            "1",
            "--snapshot-every",
            "2",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(v["matches"], true, "{}", v["digest"]);
    let replayed = v["snapshots"].as_array().unwrap();
    let f = coordinator::runfile::reader::read_run(&observed).unwrap();
    let stored: Vec<&serde_json::Value> = f
        .records
        .iter()
        .filter(|r| r.kind == "snapshot" && r.value["realization"] == 1)
        .map(|r| &r.value)
        .collect();
    assert_eq!(replayed.len(), 4, "taps 0, 2, 4, 6");
    assert_eq!(stored.len(), replayed.len());
    for (a, b) in replayed.iter().zip(stored) {
        assert_eq!(a["tap"], b["tap"]);
        assert_eq!(a["centres"], b["centres"], "tap {}", a["tap"]);
        assert_eq!(a["centres"].as_array().unwrap().len(), 150);
    }
}

#[test]
fn a_v1_run_refuses_added_snapshots_and_keeps_its_own_seeds() {
    let dir = test_dir("observation-v1");
    ok(
        &dir,
        &[&TAPPING[..], &["--stream", "v1", "--out", "v1.mcap"]].concat(),
    );
    ok(&dir, &[&TAPPING[..], &["--out", "v2.mcap"]].concat());
    assert_ne!(
        digests(&dir.join("v1.mcap")),
        digests(&dir.join("v2.mcap")),
        "the versions' seeds should differ"
    );
    // a v1 replica replays (its own seed), but cannot take snapshots it did not have
    ok(
        &dir,
        &["replay", "v1.mcap", "--point", "0", "--realization", "0"],
    );
    let out = run(
        &dir,
        &[
            "replay",
            "v1.mcap",
            "--point",
            "0",
            "--realization",
            "0",
            "--snapshot-every",
            "2",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stream is v1"), "{err}");
}

#[test]
fn fractional_and_rsa_realizations_are_the_same_with_traces_and_checkpoints() {
    let dir = test_dir("observation-others");
    let cases: [(&str, Vec<&str>); 2] = [
        (
            "fractional",
            small_fractional(&["--seed", "5", "--workers", "2", "--quiet", "--force"]),
        ),
        (
            "rsa",
            vec![
                "run",
                "rsa",
                "--lattice",
                "2000",
                "--lattices",
                "6",
                "--t-max",
                "100",
                "--seed",
                "5",
                "--workers",
                "2",
                "--quiet",
                "--force",
            ],
        ),
    ];
    for (name, args) in cases {
        let plain = format!("{name}-plain.mcap");
        let observed = format!("{name}-observed.mcap");
        ok(&dir, &[&args[..], &["--out", &plain]].concat());
        ok(
            &dir,
            &[
                &args[..],
                &["--traces", "--checkpoint-every", "1", "--out", &observed],
            ]
            .concat(),
        );
        assert_eq!(
            digests(&dir.join(&plain)),
            digests(&dir.join(&observed)),
            "{name}"
        );
        assert_eq!(
            points(&dir, &plain),
            points(&dir, &observed),
            "{name}: ensembles"
        );
    }
}
