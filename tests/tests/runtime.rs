//! The runtime end to end through real processes and files: determinism across worker counts
//! and unit sizes, replay, faults (a killed worker, a killed coordinator, stale resources).

mod util;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use util::*;

/// A small fractional run: two γ, 10 bins per decade, fixed seed, `realizations` each.
fn fractional<'a>(realizations: &'a str, seed: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        "fractional",
        "--gamma",
        "2/3,3/2",
        "--bins",
        "60",
        "--t-max",
        "1e6",
        "--quiet",
        "--realizations",
        realizations,
        "--seed",
        seed,
    ];
    v.extend_from_slice(extra);
    v
}

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    fractional("400", "2026", extra)
}

#[test]
fn ensembles_are_bit_identical_for_any_worker_count_and_unit_size_and_replay_matches() {
    let dir = test_dir("determinism");
    ok(
        &dir,
        &args(&["--workers", "1", "--unit-size", "100", "--out", "w1.mcap"]),
    );
    let reference = points(&dir, "w1.mcap");
    assert_eq!(reference.as_array().unwrap().len(), 2);
    for (w, u, f) in [
        ("2", "1", "w2u1.mcap"),
        ("4", "100", "w4.mcap"),
        ("2", "7", "w2u7.mcap"),
    ] {
        ok(&dir, &args(&["--workers", w, "--unit-size", u, "--out", f]));
        assert_eq!(
            points(&dir, f),
            reference,
            "workers {w}, unit size {u} differ from workers 1"
        );
    }
    for (p, r) in [("0", "0"), ("1", "17"), ("1", "399")] {
        let out = ok(
            &dir,
            &[
                "replay",
                "w2u1.mcap",
                "--point",
                p,
                "--realization",
                r,
                "--json",
            ],
        );
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(
            v["matches"], true,
            "replay of point {p} realization {r}: {v}"
        );
        assert_eq!(v["series"][0]["values"].as_array().unwrap().len(), 60);
    }
    // a replay against a tampered digest fails with exit code 1
    let out = run(
        &dir,
        &["replay", "w1.mcap", "--point", "0", "--realization", "400"],
    );
    assert_eq!(
        out.status.code(),
        Some(2),
        "out-of-range realization must be an input error"
    );
}

#[test]
fn a_worker_killed_mid_run_changes_nothing() {
    let dir = test_dir("kill-worker");
    // 30000 realizations: about a second on 2 cores, so the kill at 250 ms lands mid-run
    let reference_args = fractional(
        "30000",
        "7",
        &["--unit-size", "250", "--workers", "2", "--out", "ref.mcap"],
    );
    ok(&dir, &reference_args);
    let reference = points(&dir, "ref.mcap");

    let mut faulty_args = reference_args.clone();
    let pos = faulty_args.iter().position(|a| *a == "ref.mcap").unwrap();
    faulty_args[pos] = "faulty.mcap";
    let child = spawn(&dir, &faulty_args);
    let kids = wait_for_children(child.id(), 2, Duration::from_secs(20));
    assert_eq!(kids.len(), 2, "the run did not start two workers");
    // let it get going, then kill one worker outright
    std::thread::sleep(Duration::from_millis(250));
    let killed = kids[0];
    kill9(killed);
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "run failed after worker {killed} was killed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = inspect(&dir, "faulty.mcap");
    let failures: u64 = v["metadata"]["timing"]["worker_failures"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        failures >= 1,
        "the killed worker was not noticed: {}",
        v["metadata"]["timing"]
    );
    assert_eq!(
        v["points"], reference,
        "results changed after a worker was killed"
    );
}

#[test]
fn killing_the_coordinator_leaves_no_worker_and_the_next_run_works() {
    let dir = test_dir("kill-coordinator");
    let mut child = Command::new(granular())
        .args(fractional(
            "200000",
            "3",
            &["--workers", "2", "--out", "dead.mcap"],
        ))
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut workers = Vec::new();
    while start.elapsed() < Duration::from_secs(20) && workers.len() < 2 {
        std::thread::sleep(Duration::from_millis(100));
        workers = children(child.id());
    }
    assert_eq!(workers.len(), 2, "workers did not start");
    std::thread::sleep(Duration::from_millis(300));
    kill9(child.id());
    let _ = child.wait();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) && workers.iter().any(|&w| alive(w)) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let survivors: Vec<u32> = workers.iter().copied().filter(|&w| alive(w)).collect();
    for &w in &survivors {
        kill9(w);
    }
    assert!(
        survivors.is_empty(),
        "workers {survivors:?} outlived their coordinator"
    );
    // the killed run left stale iceoryx2 resources behind; a new run must not mind
    ok(&dir, &args(&["--workers", "2", "--out", "after.mcap"]));
    let v = inspect(&dir, "after.mcap");
    assert_eq!(v["complete"], true);
    // the file of the killed run stays readable
    let dead = run(&dir, &["inspect", "dead.mcap", "--json"]);
    assert!(
        dead.status.success(),
        "{}",
        String::from_utf8_lossy(&dead.stderr)
    );
}

#[test]
fn replay_reports_a_digest_that_does_not_match() {
    let dir = test_dir("replay-mismatch");
    ok(&dir, &args(&["--workers", "2", "--out", "r.mcap"]));
    let mut view = coordinator::runfile::view::RunView::open(&dir.join("r.mcap")).unwrap();
    let good = coordinator::ops::replay::replay(&view, 1, 5, None, None).unwrap();
    assert!(good.matches());
    // a file whose logged digest differs (as if the model or its seed had changed)
    let u = view
        .file
        .units
        .iter_mut()
        .find(|u| {
            u.point == 1 && u.first_realization <= 5 && 5 < u.first_realization + u.realizations
        })
        .unwrap();
    let k = (5 - u.first_realization) as usize;
    u.digests[k] ^= 1;
    let bad = coordinator::ops::replay::replay(&view, 1, 5, None, None).unwrap();
    assert!(!bad.matches(), "a changed digest was not noticed");
    assert_eq!(bad.digest, good.digest, "the replay itself must not change");
}

/// A coordinator that stops taking samples (SIGSTOP for 1.5 s) throttles the workers: their
/// sends block until it resumes, and nothing is lost or duplicated.
#[test]
fn a_stalled_coordinator_throttles_workers_without_losing_samples() {
    let dir = test_dir("stall");
    // about 1.5 s on 2 cores: still running when it is stalled, 200 ms after the start
    let reference = fractional("60000", "8", &["--workers", "2", "--out", "ref.mcap"]);
    ok(&dir, &reference);
    let mut stalled = reference.clone();
    let pos = stalled.iter().position(|a| *a == "ref.mcap").unwrap();
    stalled[pos] = "stalled.mcap";
    let child = spawn(&dir, &stalled);
    wait_for_children(child.id(), 2, Duration::from_secs(20));
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(
        children(child.id()).len(),
        2,
        "the run ended before it could be stalled"
    );
    let signal = |s: &str| {
        Command::new("kill")
            .arg(s)
            .arg(child.id().to_string())
            .status()
            .unwrap();
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(1500));
    let workers = children(child.id());
    assert!(
        workers.iter().all(|&w| alive(w)),
        "workers died while the coordinator was stalled"
    );
    signal("-CONT");
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        points(&dir, "stalled.mcap"),
        points(&dir, "ref.mcap"),
        "samples lost or duplicated"
    );
}
