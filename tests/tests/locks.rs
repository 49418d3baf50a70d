//! Every writer honours the run lock, and liveness is the lock's (issue 31): `merge` and
//! `report` refuse a file a live run holds (exit 2, the holder named) and leave it alone; a
//! leftover lock file naming a live, unrelated pid does not make a killed run look live.

mod util;

use std::time::{Duration, Instant};
use util::*;

#[test]
fn merge_and_report_refuse_a_live_runs_file_and_the_run_finishes_intact() {
    let dir = test_dir("locks-live");
    for s in ["0/2", "1/2"] {
        let out = format!("s{}.mcap", &s[..1]);
        ok(
            &dir,
            &small_fractional(&["--shard", s, "--out", &out, "--quiet", "--seed", "3"]),
        );
    }
    let live = [
        "run",
        "tapping",
        "--disks",
        "200",
        "--taps",
        "400",
        "--replicas",
        "2",
        "--workers",
        "2",
        "--seed",
        "5",
        "--quiet",
        "--out",
        "live.mcap",
    ];
    let child = spawn(&dir, &live);
    let start = Instant::now();
    while checkpoints(&dir.join("live.mcap")) == 0 {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid = child.id().to_string();
    for args in [
        &[
            "merge",
            "s0.mcap",
            "s1.mcap",
            "--force",
            "--out",
            "live.mcap",
        ][..],
        &["report", "live.mcap", "--out", "rep"][..],
    ] {
        let out = run(&dir, args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("in use by process") && err.contains(&pid),
            "{args:?}: {err}"
        );
    }
    assert!(!dir.join("rep").exists(), "report wrote into its --out");
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = inspect(&dir, "live.mcap");
    assert_eq!(v["complete"], true);
    assert_eq!(
        v["config"]["plan"]["points"][0]["realizations"], 2,
        "the file is not the run's"
    );
    // once the run has ended, the merge may replace it
    ok(
        &dir,
        &[
            "merge",
            "s0.mcap",
            "s1.mcap",
            "--force",
            "--out",
            "live.mcap",
        ],
    );
}

#[test]
fn a_stale_lock_naming_a_live_unrelated_process_is_not_a_live_run() {
    let dir = test_dir("locks-stale");
    let args = small_fractional(&["--workers", "1", "--quiet", "--unit-size", "25"]);
    // a run killed after its first unit leaves its file unfinished and its lock file behind
    assert!(
        kill_at(&dir, &args, "k.mcap", 1).is_some(),
        "the run finished first"
    );
    // the lock file now names a live process that is not a run (this test)
    std::fs::write(dir.join("k.mcap.lock"), format!("{}\n", std::process::id())).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["watch", "k.mcap", "--once", "--json"])).unwrap();
    assert!(v["state"] != "running" && v["state"] != "live", "{v}");
    assert!(v["holder"].is_null(), "{v}");
    ok(&dir, &["resume", "k.mcap", "--quiet"]);
}

#[test]
fn a_resume_does_not_rename_over_a_file_replaced_meanwhile() {
    let dir = test_dir("locks-replaced");
    let args = [
        "run",
        "tapping",
        "--disks",
        "200",
        "--taps",
        "400",
        "--replicas",
        "2",
        "--workers",
        "2",
        "--seed",
        "5",
        "--quiet",
        "--out",
        "r.mcap",
    ];
    let child = spawn(&dir, &args);
    let start = Instant::now();
    while checkpoints(&dir.join("r.mcap")) == 0 {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    sigkill(child);
    let resume = spawn(&dir, &["resume", "r.mcap", "--quiet"]);
    let resuming = dir.join("r.mcap.resuming");
    let start = Instant::now();
    while checkpoints(&resuming) < 2 {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    // another program replaces the file the resume is finishing
    std::fs::write(dir.join("r.mcap"), b"someone else's file").unwrap();
    let out = resume.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("changed while it was resumed"), "{err}");
    assert_eq!(
        std::fs::read(dir.join("r.mcap")).unwrap(),
        b"someone else's file"
    );
    assert_eq!(inspect(&dir, "r.mcap.resuming")["complete"], true);
}
