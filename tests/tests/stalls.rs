//! A stopped worker cannot hang a run (issue 31): with `--stall-timeout 2`, a worker that
//! holds a replica and is stopped (SIGSTOP, as an NFS stall or a swapped-out process would
//! leave it) is found stalled, killed and replaced; its replica continues from its last
//! checkpoint on another worker, and the finished file equals an uninterrupted run's. `watch`
//! shows the stall.

mod util;

use std::process::Command;
use std::time::{Duration, Instant};
use util::*;

const RUN: [&str; 16] = [
    "run",
    "tapping",
    "--disks",
    "200",
    "--taps",
    "300",
    "--replicas",
    "4",
    "--workers",
    "2",
    "--checkpoint-every",
    "2",
    "--seed",
    "7",
    "--quiet",
    "--force",
];

fn stop(pid: u32) {
    let ok = Command::new("kill")
        .args(["-STOP", &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Runs [`RUN`] into `file`, stops `how_many` of its workers once a checkpoint is in the file,
/// and returns the run's stderr.
fn run_stopping(dir: &std::path::Path, file: &str, how_many: usize) -> String {
    let args = [&RUN[..], &["--stall-timeout", "2", "--out", file]].concat();
    let child = spawn(dir, &args);
    let kids = wait_for_children(child.id(), 2, Duration::from_secs(20));
    assert_eq!(kids.len(), 2, "the run did not start two workers");
    let start = Instant::now();
    while checkpoints(&dir.join(file)) == 0 {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    for &k in &kids[..how_many] {
        stop(k);
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "the run failed:\n{err}");
    for &k in &kids[..how_many] {
        assert!(!alive(k), "stopped worker {k} is still there");
    }
    err
}

fn stalled_run_equals_the_uninterrupted_one(how_many: usize) {
    let dir = test_dir(&format!("stall-{how_many}"));
    ok(&dir, &[&RUN[..], &["--out", "ref.mcap"]].concat());
    let err = run_stopping(&dir, "stalled.mcap", how_many);
    assert!(err.contains("worker stalled"), "no stall reported:\n{err}");
    let v = inspect(&dir, "stalled.mcap");
    let stalled: u32 = v["metadata"]["timing"]["workers_stalled"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    // at least the stopped ones (a worker slow to start on a loaded machine may be one more)
    assert!(stalled as usize >= how_many, "{}", v["metadata"]["timing"]);
    assert_eq!(
        v["points"],
        points(&dir, "ref.mcap"),
        "the stalled run's ensembles differ"
    );
    assert_eq!(
        digests(&dir.join("stalled.mcap")),
        digests(&dir.join("ref.mcap")),
        "a replica's digest differs"
    );
    // watch names the stalls, in text and in JSON
    let text = ok(&dir, &["watch", "stalled.mcap", "--once"]);
    assert!(text.matches("STALLED").count() >= how_many, "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["watch", "stalled.mcap", "--once", "--json"])).unwrap();
    let events = json["worker_events"].as_array().unwrap();
    let holding: Vec<_> = events
        .iter()
        .filter(|e| e["event"] == "stalled" && e["units_returned"] == 1)
        .collect();
    assert!(holding.len() >= how_many, "{json}");
    for e in holding {
        assert!(e["silent_s"].as_f64().unwrap() >= 2.0, "{e}");
        assert_eq!(e["limit_s"].as_f64(), Some(2.0), "{e}");
    }
}

#[test]
fn a_stopped_worker_is_replaced_and_the_run_equals_an_uninterrupted_one() {
    stalled_run_equals_the_uninterrupted_one(1);
}

#[test]
fn all_workers_stopped_are_replaced_and_the_run_equals_an_uninterrupted_one() {
    stalled_run_equals_the_uninterrupted_one(2);
}

#[test]
fn bad_stall_limits_are_refused_with_what_is_allowed() {
    let dir = test_dir("stall-bad");
    for bad in ["-1", "soon", "nan"] {
        let out = run(
            &dir,
            &[
                "run",
                "fractional",
                "--realizations",
                "10",
                "--stall-timeout",
                bad,
                "--out",
                "x.mcap",
            ],
        );
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--stall-timeout") && err.contains("allowed"),
            "{bad}: {err}"
        );
        assert!(!dir.join("x.mcap").exists(), "{bad}");
    }
}
