//! `granular resume` through the real binaries: the coordinator is killed with SIGKILL at three
//! moments of a run (before any commit, after a few units, late), the killed file is readable
//! by `inspect`, and `resume` finishes it bit-identical (ensembles, per-realization digests,
//! step records) to an uninterrupted run — for fractional, RSA and tapping. A finished run is
//! refused (exit 2). A worker killed with SIGKILL during a long unit (fractional, RSA): the unit
//! resumes on a fresh worker after its last completed realization (logged, counted in the
//! timing metadata), and the result is bit-identical. Tapping replicas checkpoint every few taps: a killed worker's
//! replica, and a killed coordinator's replicas in progress, continue from their last
//! checkpoint, bit-identical to a run without checkpoints.

mod util;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use util::*;

fn records(dir: &Path, file: &str) -> Vec<String> {
    let f = coordinator::runfile::reader::read_run(&dir.join(file)).unwrap();
    let mut v: Vec<String> = f
        .records
        .iter()
        .map(|r| format!("{} {} {} {}", r.point, r.kind, r.log_time, r.value))
        .collect();
    v.sort();
    v
}

/// Distinct realizations with a checkpoint in a (possibly growing) file, 0 if it cannot be read
/// yet.
fn checkpointed_realizations(path: &Path) -> usize {
    coordinator::runfile::reader::read_run(path).map_or(0, |f| {
        let mut r: Vec<(u32, u64)> = f
            .checkpoints
            .iter()
            .map(|c| (c.point, c.realization))
            .collect();
        r.sort_unstable();
        r.dedup();
        r.len()
    })
}

fn resume_is_bit_identical(name: &str, args: &[&str], moments: [usize; 3]) {
    let dir = test_dir(&format!("resume-{name}"));
    let mut whole = args.to_vec();
    whole.extend(["--out", "whole.mcap"]);
    ok(&dir, &whole);
    let reference = inspect(&dir, "whole.mcap");
    let total = reference["units"].as_u64().unwrap() as usize;
    for (k, &after) in moments.iter().enumerate() {
        let file = format!("killed{k}.mcap");
        let at = kill_at(&dir, args, &file, after)
            .unwrap_or_else(|| panic!("{name}: the run ended before the kill after {after} units"));
        assert!(at < total, "{name}: killed after all {total} units");
        // the killed file is readable
        let v = inspect(&dir, &file);
        assert_eq!(v["complete"], false, "{name}: {v}");
        assert_eq!(v["units"].as_u64().unwrap() as usize, at);
        // interrupted: its committed units' curves, marked partial
        assert_eq!(v["state"], "interrupted", "{name}");
        assert_eq!(v["partial"], true, "{name}");
        assert_eq!(
            v["points"].as_array().unwrap().is_empty(),
            at == 0,
            "{name}"
        );
        ok(&dir, &["resume", &file, "--quiet"]);
        let r = inspect(&dir, &file);
        assert_eq!(
            r["points"], reference["points"],
            "{name}: kill {k} ensembles"
        );
        assert_eq!(r["config"], reference["config"]);
        assert_eq!(r["complete"], true);
        assert_eq!(
            r["metadata"]["resume"]["kept_units"],
            at.to_string(),
            "{name}: kill {k}"
        );
        assert_eq!(
            digests(&dir.join(&file)),
            digests(&dir.join("whole.mcap")),
            "{name}: kill {k} digests"
        );
        assert_eq!(records(&dir, &file), records(&dir, "whole.mcap"));
        assert!(!dir.join(format!("{file}.resuming")).exists());
    }
    // a finished run is not resumed
    let out = run(&dir, &["resume", "whole.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("finished run"));
}

#[test]
fn fractional_resumes_bit_identical_after_coordinator_kills() {
    // the small run over 100 times the time span (about 1 s on 2 cores): the first kill comes
    // 150 ms after the start, and the small run itself is done by then
    let mut args = small_fractional_run();
    let t_max = args.iter().position(|a| *a == "--t-max").expect("a t-max") + 1;
    args[t_max] = "1e8";
    resume_is_bit_identical("fractional", &args, [0, 7, 60]);
}

#[test]
fn rsa_resumes_bit_identical_after_coordinator_kills() {
    resume_is_bit_identical(
        "rsa",
        &[
            "run",
            "rsa",
            "--lattice",
            "20000",
            "--lattices",
            "12",
            "--t-max",
            "2000",
            "--bins",
            "30",
            "--protocol",
            "const:0.02",
            "--seed",
            "4",
            "--workers",
            "2",
            "--quiet",
        ],
        [0, 2, 7],
    );
}

#[test]
fn rsa_text_convention_resumes_bit_identical_after_coordinator_kills() {
    resume_is_bit_identical(
        "rsa-text",
        &[
            "run",
            "rsa",
            "--convention",
            "text",
            "--lattice",
            "20000",
            "--lattices",
            "12",
            "--t-max",
            "2000",
            "--bins",
            "30",
            "--protocol",
            "const:0.02",
            "--seed",
            "4",
            "--workers",
            "2",
            "--quiet",
        ],
        [0, 2, 7],
    );
}

#[test]
fn tapping_resumes_bit_identical_after_coordinator_kills() {
    resume_is_bit_identical(
        "tapping",
        &[
            "run",
            "tapping",
            "--disks",
            "150",
            "--taps",
            "4",
            "--replicas",
            "6",
            "--snapshot-every",
            "2",
            "--seed",
            "8",
            "--workers",
            "2",
            "--quiet",
        ],
        [0, 1, 3],
    );
}

#[test]
fn tapping_with_the_text_rules_resumes_bit_identical_after_coordinator_kills() {
    resume_is_bit_identical(
        "tapping-rules",
        &[
            "run",
            "tapping",
            "--disks",
            "150",
            "--taps",
            "4",
            "--replicas",
            "4",
            "--rules",
            "text",
            "--rule",
            "lift-move=program",
            "--diagnostics",
            "--seed",
            "9",
            "--workers",
            "2",
            "--quiet",
        ],
        [0, 1, 2],
    );
}

#[test]
fn a_killed_workers_long_unit_resumes_after_its_last_completed_realization() {
    let dir = test_dir("resume-worker-kill");
    let args = [
        "run",
        "fractional",
        "--gamma",
        "2/3",
        "--bins",
        "40",
        "--t-max",
        "1e11",
        "--realizations",
        "16000",
        "--unit-size",
        "8000",
        "--seed",
        "23",
        "--workers",
        "2",
        "--quiet",
    ];
    let mut whole = args.to_vec();
    whole.extend(["--out", "whole.mcap"]);
    ok(&dir, &whole);
    let mut child = Command::new(granular())
        .args(args)
        .args(["--out", "killed.mcap"])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait until both workers run their (long) units, then SIGKILL one of them
    let start = Instant::now();
    let victim = loop {
        let workers = children(child.id());
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before a worker was killed"
        );
        // (each unit takes about 1.5 s on a 2-core machine)
        if workers.len() >= 2 && start.elapsed() > Duration::from_millis(400) {
            break workers[0];
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "workers did not start"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let killed = Command::new("kill")
        .args(["-9", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("resumes from its last completed realization"),
        "{log}"
    );
    let v = inspect(&dir, "killed.mcap");
    let timing = &v["metadata"]["timing"];
    assert_eq!(timing["worker_failures"], "1", "{timing}");
    assert_eq!(timing["units_resumed"], "1", "{timing}");
    let kept: u64 = timing["realizations_kept"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(kept > 0 && kept < 8000, "kept {kept}");
    assert_eq!(v["points"], points(&dir, "whole.mcap"));
    assert_eq!(
        digests(&dir.join("killed.mcap")),
        digests(&dir.join("whole.mcap"))
    );
}

#[test]
fn a_killed_workers_rsa_unit_resumes_after_its_last_completed_lattice() {
    // 2 units of 4 lattices, one per worker; a lattice is RSA's step (it runs whole), so the
    // dead worker's unit keeps its completed lattices
    let dir = test_dir("resume-worker-kill-rsa");
    let args = [
        "run",
        "rsa",
        "--lattice",
        "100000",
        "--lattices",
        "8",
        "--unit-size",
        "4",
        "--t-max",
        "5000",
        "--bins",
        "30",
        "--seed",
        "6",
        "--workers",
        "2",
        "--quiet",
    ];
    let mut whole = args.to_vec();
    whole.extend(["--out", "whole.mcap"]);
    let t0 = Instant::now();
    ok(&dir, &whole);
    // a lattice takes about a quarter of the run: kill one worker half way into its second;
    // on a loaded machine the lattices of the killed run may be slower than those of the
    // first, so a kill that came before the victim's first lattice was done (nothing kept)
    // is tried again later into the run
    let lattice = t0.elapsed() / 4;
    let mut tries = Vec::new();
    let v = loop {
        let delay = lattice * (3 + 2 * tries.len() as u32) / 2;
        let mut child = Command::new(granular())
            .args(args)
            .args(["--out", "killed.mcap", "--force"])
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let victim = wait_for_children(child.id(), 2, Duration::from_secs(20))[0];
        std::thread::sleep(delay);
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before a worker was killed ({delay:?} in)"
        );
        kill9(victim);
        let out = child.wait_with_output().unwrap();
        let log = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{log}");
        let v = inspect(&dir, "killed.mcap");
        let timing = &v["metadata"]["timing"];
        assert_eq!(timing["worker_failures"], "1", "{timing}");
        // every try ends with the whole run's numbers
        assert_eq!(v["points"], points(&dir, "whole.mcap"));
        tries.push(format!("{delay:?}: {timing}"));
        if timing["units_resumed"] == "1" || tries.len() == 3 {
            break v;
        }
    };
    let timing = &v["metadata"]["timing"];
    assert_eq!(
        timing["units_resumed"], "1",
        "(lattice {lattice:?}) tries: {tries:?}"
    );
    let kept: u64 = timing["realizations_kept"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!((1..4).contains(&kept), "kept {kept}");
    assert_eq!(v["points"], points(&dir, "whole.mcap"));
    assert_eq!(
        digests(&dir.join("killed.mcap")),
        digests(&dir.join("whole.mcap"))
    );
}

/// Starts `args --out file` and kills the coordinator with SIGKILL once the file satisfies
/// `ready`; false if the run finished first.
fn kill_when(
    dir: &Path,
    args: &[&str],
    file: &str,
    ready: impl Fn(&coordinator::runfile::reader::RunFile) -> bool,
) -> bool {
    let mut child = start(dir, &[args, &["--out", file]].concat());
    let path = dir.join(file);
    loop {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if coordinator::runfile::reader::read_run(&path).is_ok_and(|f| ready(&f)) {
            sigkill(child);
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn traces(dir: &Path, file: &str) -> Vec<String> {
    let f = coordinator::runfile::reader::read_run(&dir.join(file)).unwrap();
    let mut v: Vec<String> = f
        .traces
        .iter()
        .map(|t| format!("{} {} {:?}", t.point, t.realization, t.values))
        .collect();
    v.sort();
    v
}

#[test]
fn fractional_units_continue_from_their_progress_after_coordinator_kills() {
    // units of 500 realizations checkpoint every 50: a killed coordinator's units in progress
    // continue after their last 50, traces included
    let dir = test_dir("resume-fractional-progress");
    let args = small_fractional(&[
        "--unit-size",
        "500",
        "--checkpoint-every",
        "50",
        "--traces",
        "--seed",
        "19",
        "--workers",
        "2",
        "--quiet",
    ]);
    let mut whole = args.to_vec();
    whole[13] = "0"; // the reference checkpoints never
    whole.extend(["--out", "whole.mcap"]);
    ok(&dir, &whole);
    let reference = inspect(&dir, "whole.mcap");
    for (k, records) in [2usize, 9, 30].into_iter().enumerate() {
        // …and while a unit is in progress (its progress is in the file, its commit is
        // not) and at most half done, so that the unit cannot commit between this read and
        // the kill, even on a loaded machine (a unit near its end did, once: kept 6 units,
        // continued none)
        let in_progress = |f: &coordinator::runfile::reader::RunFile| {
            f.unit_progress.iter().any(|p| {
                let committed = f
                    .units
                    .iter()
                    .any(|u| u.point == p.point && u.first_realization == p.first_realization);
                let done = f
                    .unit_progress
                    .iter()
                    .filter(|q| q.point == p.point && q.first_realization == p.first_realization)
                    .map(|q| q.next_realization - q.first_realization)
                    .max()
                    .unwrap_or(0);
                !committed && 2 * done <= p.realizations
            })
        };
        // a unit is at most half done for a few tens of milliseconds, which the polling can
        // miss on a loaded machine (the run then ends first): up to five fresh runs
        let ready = |f: &coordinator::runfile::reader::RunFile| {
            f.unit_progress.len() >= records && in_progress(f)
        };
        let file = (0..5)
            .map(|attempt| format!("killed{k}-{attempt}.mcap"))
            .find(|file| kill_when(&dir, &args, file, ready))
            .unwrap_or_else(|| {
                panic!("kill {k}: five runs ended before {records} progress records")
            });
        ok(&dir, &["resume", &file, "--quiet"]);
        let r = inspect(&dir, &file);
        assert_ne!(
            r["metadata"]["resume"]["units_continued"], "0",
            "kill {k}: {}",
            r["metadata"]["resume"]
        );
        assert_eq!(r["points"], reference["points"], "kill {k} ensembles");
        assert_eq!(digests(&dir.join(&file)), digests(&dir.join("whole.mcap")));
        let (got, want) = (traces(&dir, &file), traces(&dir, "whole.mcap"));
        assert!(
            got == want,
            "kill {k} traces: {} records, {} in the uninterrupted run",
            got.len(),
            want.len()
        );
    }
}

#[test]
fn a_unit_cut_between_its_traces_and_its_sums_runs_again_without_duplicate_traces() {
    // a coordinator killed after writing a unit's traces but before its sums and unit record:
    // the resume runs that unit again and must not keep the first copy of its traces
    let dir = test_dir("resume-traces-without-sums");
    let mut args = small_fractional(&[
        "--unit-size",
        "1000",
        "--traces",
        "--seed",
        "5",
        "--workers",
        "2",
        "--quiet",
    ]);
    args.extend(["--out", "whole.mcap"]);
    ok(&dir, &args);
    let whole = dir.join("whole.mcap");
    let f = coordinator::runfile::reader::read_run(&whole).unwrap();
    let plan = coordinator::runfile::config::StoredConfig::read(&f.meta.config)
        .unwrap()
        .plan;
    let cut = dir.join("cut.mcap");
    let mut w = coordinator::runfile::writer::RunWriter::create(&cut, &f.meta).unwrap();
    w.copy_records(&f, &plan, &whole, &|_, _| true).unwrap();
    let (last, kept) = f.units.split_last().unwrap();
    for u in kept {
        let s = f
            .unit_sums
            .iter()
            .find(|s| s.point == u.point && s.first_realization == u.first_realization)
            .unwrap();
        w.write_unit_sums(s, 0).unwrap();
        w.write_unit(u, 0).unwrap();
    }
    w.finish().unwrap();
    let reference = traces(&dir, "whole.mcap");
    assert!(
        traces(&dir, "cut.mcap") == reference,
        "the cut file holds every trace"
    );
    ok(&dir, &["resume", "cut.mcap", "--quiet"]);
    let r = inspect(&dir, "cut.mcap");
    assert_eq!(
        r["metadata"]["resume"]["kept_units"],
        (kept.len()).to_string()
    );
    let after = traces(&dir, "cut.mcap");
    assert!(
        after == reference,
        "unit {} (point {}) ran again and must leave its traces once: {} trace records, {} in \
         the uninterrupted run",
        last.unit,
        last.point,
        after.len(),
        reference.len()
    );
    assert_eq!(digests(&cut), digests(&whole));
    assert_eq!(r["points"], inspect(&dir, "whole.mcap")["points"]);
}

/// Tapping with a checkpoint every 3 taps, 2 replicas (one per worker).
const TAPPING_CHECKPOINTED: [&str; 17] = [
    "run",
    "tapping",
    "--disks",
    "300",
    "--taps",
    "36",
    "--replicas",
    "2",
    "--snapshot-every",
    "5",
    "--seed",
    "31",
    "--workers",
    "2",
    "--quiet",
    "--checkpoint-every",
    "3",
];

/// The reference: the same run without checkpoints.
fn tapping_reference(dir: &Path) {
    let mut whole = TAPPING_CHECKPOINTED[..15].to_vec();
    whole.extend(["--checkpoint-every", "0", "--out", "whole.mcap"]);
    ok(dir, &whole);
}

#[test]
fn a_killed_workers_tapping_replica_continues_from_its_checkpoint() {
    let dir = test_dir("resume-worker-kill-tapping");
    tapping_reference(&dir);
    let mut child = Command::new(granular())
        .args(TAPPING_CHECKPOINTED)
        .args(["--out", "killed.mcap"])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // once both replicas have checkpointed (and none is done), SIGKILL a worker: whichever it
    // is, its replica has a checkpoint to continue from
    let start = Instant::now();
    let path = dir.join("killed.mcap");
    let victim = loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before a worker was killed"
        );
        let workers = children(child.id());
        if workers.len() >= 2 && checkpointed_realizations(&path) >= 2 {
            break workers[0];
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no checkpoints appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(committed(&path), 0, "a replica finished before the kill");
    let killed = Command::new("kill")
        .args(["-9", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("and its checkpoint"), "{log}");
    let v = inspect(&dir, "killed.mcap");
    let timing = &v["metadata"]["timing"];
    assert_eq!(timing["worker_failures"], "1", "{timing}");
    assert_eq!(timing["resumed_from_checkpoint"], "1", "{timing}");
    let kept: u64 = timing["steps_kept"].as_str().unwrap().parse().unwrap();
    assert!(
        kept >= 3 && kept.is_multiple_of(3) && kept < 37,
        "steps kept {kept}"
    );
    assert_eq!(v["points"], points(&dir, "whole.mcap"));
    assert_eq!(
        digests(&dir.join("killed.mcap")),
        digests(&dir.join("whole.mcap"))
    );
    assert_eq!(records(&dir, "killed.mcap"), records(&dir, "whole.mcap"));
}

#[test]
fn a_killed_coordinators_tapping_replicas_continue_from_their_checkpoints() {
    let dir = test_dir("resume-tapping-checkpoints");
    tapping_reference(&dir);
    let reference = inspect(&dir, "whole.mcap");
    // kill when the file holds 2, then 4 (then 8) checkpoints and no replica is done, and
    // resume each time: the second and third resumes continue from checkpoints that a resume
    // wrote
    let file = "killed.mcap";
    let path = dir.join(file);
    let mut continued = Vec::new();
    for (k, wanted) in [2usize, 4, 8].into_iter().enumerate() {
        let mut child = if k == 0 {
            start(
                &dir,
                &[&TAPPING_CHECKPOINTED[..], &["--out", file]].concat(),
            )
        } else {
            start(&dir, &["resume", file, "--quiet"])
        };
        // a resume writes beside the file until it ends
        let watched = if k == 0 {
            path.clone()
        } else {
            dir.join(format!("{file}.resuming"))
        };
        let start = Instant::now();
        loop {
            assert!(
                child.try_wait().unwrap().is_none(),
                "kill {k}: the run ended before {wanted} checkpoints"
            );
            if checkpoints(&watched) >= wanted {
                break;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "kill {k}: no checkpoints"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        sigkill(child);
        if k > 0 {
            // the killed resume left the file as it was; its progress is in `.resuming`
            std::fs::rename(&watched, &path).unwrap();
        }
        let v = inspect(&dir, file);
        assert_eq!(v["complete"], false, "kill {k}: {v}");
        if let Some(c) = v["metadata"]["resume"]["checkpoints_continued"].as_str() {
            continued.push(c.to_string());
        }
    }
    ok(&dir, &["resume", file, "--quiet"]);
    let r = inspect(&dir, file);
    continued.push(
        r["metadata"]["resume"]["checkpoints_continued"]
            .as_str()
            .unwrap()
            .to_string(),
    );
    assert!(
        continued.iter().all(|c| c != "0"),
        "every resume continued from checkpoints: {continued:?}"
    );
    assert_eq!(r["points"], reference["points"]);
    assert_eq!(r["complete"], true);
    assert_eq!(digests(&dir.join(file)), digests(&dir.join("whole.mcap")));
    assert_eq!(records(&dir, file), records(&dir, "whole.mcap"));
}
