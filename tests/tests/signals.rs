//! A run stopped by SIGINT or SIGTERM stops cleanly and resumably: exit 130 or 143 (128 + the
//! signal), a message naming the signal and the resume command, and `granular resume` then
//! finishes it to the ensembles of an uninterrupted run.

mod util;

use std::process::Command;
use std::time::{Duration, Instant};
use util::*;

fn stopped_by(signal: &str, code: i32, name: &str) {
    let dir = test_dir(&format!("signal-{name}"));
    let args = [
        "run",
        "fractional",
        "--gamma",
        "1",
        "--realizations",
        "20000",
        "--unit-size",
        "100",
        "--workers",
        "2",
        "--quiet",
    ];
    let mut stopped: Vec<&str> = args.to_vec();
    stopped.extend(["--out", "stopped.mcap"]);
    let child = spawn(&dir, &stopped);
    // wait until some units are committed, so that there is something to keep
    let start = Instant::now();
    while committed(&dir.join("stopped.mcap")) < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no unit committed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // the run finished before the signal arrived: nothing to check
        eprintln!("{name}: the run finished first");
        return;
    }
    assert_eq!(out.status.code(), Some(code), "{name}: {err}");
    assert!(
        err.contains(&format!("stopped by {name}")) && err.contains("granular resume"),
        "{name}: {err}"
    );
    ok(&dir, &["resume", "stopped.mcap", "--quiet"]);
    let mut whole: Vec<&str> = args.to_vec();
    whole.extend(["--out", "whole.mcap"]);
    ok(&dir, &whole);
    let (a, b) = (inspect(&dir, "stopped.mcap"), inspect(&dir, "whole.mcap"));
    assert_eq!(a["points"], b["points"], "{name}: the resumed run differs");
}

#[test]
fn sigint_stops_with_130_and_the_run_resumes() {
    stopped_by("-INT", 130, "SIGINT");
}

#[test]
fn sigterm_stops_with_143_and_the_run_resumes() {
    stopped_by("-TERM", 143, "SIGTERM");
}

/// Log lines of the coordinator and of its workers carry no ANSI colour codes into a pipe
/// (here the test's), even at `RUST_LOG=debug`.
#[test]
fn logs_into_a_pipe_have_no_colour_codes() {
    let dir = test_dir("no-colour");
    let out = Command::new(granular())
        .args([
            "run",
            "fractional",
            "--gamma",
            "1",
            "--realizations",
            "200",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "c.mcap",
        ])
        .env("RUST_LOG", "debug")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("DEBUG"), "no debug log: {err}");
    assert!(!err.contains('\u{1b}'), "ANSI codes in a pipe:\n{err}");
}
