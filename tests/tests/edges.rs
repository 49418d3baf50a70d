//! Reliability at the edges, through the real binaries: a file cut after its `/sums` records
//! is finished by `resume`; a run's lock refuses a second resume and a resume of a live run;
//! a killed resume's progress is kept; files of another version are refused by resume and
//! merge; merge never writes onto one of its inputs; a config table or model for another model,
//! and a repeated `--fix`, are refused; a closed stdout ends quietly and a full one exits 1
//! with one line; sizes beyond the machine's memory are refused before any work; `fit` refuses
//! a killed run, a window beyond the data and a single realization, and prints a batch error
//! from fits all on a bound as undetermined; and a tapping run killed (SIGKILL) at 10 seeded
//! moments, resumes included, ends as the uninterrupted run. The messages a user reads (a full
//! disk, a damaged file, …) are in `messages.rs`.

mod util;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use util::*;

/// Waits until `path` holds `units` committed units (panics if `child` ends first).
fn wait_units(child: &mut Child, path: &Path, units: usize) {
    let t0 = Instant::now();
    while committed(path) < units {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{} ended before {units} units",
            path.display()
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_file_cut_after_its_sums_is_finished_by_resume() {
    let dir = test_dir("edge-cut-after-sums");
    ok(&dir, &with_out(&small_fractional_run(), "whole.mcap"));
    assert!(
        !dir.join("whole.mcap.lock").exists(),
        "a clean exit removes the lock file"
    );
    let whole = std::fs::read(dir.join("whole.mcap")).unwrap();
    // the largest cut (in 1/200 steps of the size) that is incomplete yet holds the /sums
    // records: what a disk that fills during the final write leaves
    let t = dir.join("t.mcap");
    let cut = (100..200).rev().find(|k| {
        std::fs::write(&t, &whole[..whole.len() * k / 200]).unwrap();
        coordinator::runfile::reader::read_run(&t).is_ok_and(|f| !f.sums.is_empty() && !f.complete)
    });
    assert!(cut.is_some(), "no cut falls after /sums");
    ok(&dir, &["resume", "t.mcap", "--quiet"]);
    let (a, b) = (inspect(&dir, "whole.mcap"), inspect(&dir, "t.mcap"));
    assert_eq!(b["complete"], true);
    assert_eq!(b["points"], a["points"]);
    assert_eq!(
        digests(&dir.join("t.mcap")),
        digests(&dir.join("whole.mcap"))
    );
    // a complete file is still refused
    let o = run(&dir, &["resume", "whole.mcap"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("finished run"), "{}", stderr(&o));
}

#[test]
fn a_run_is_locked_while_its_coordinator_or_a_resume_is_alive() {
    let dir = test_dir("edge-lock");
    let mut long = small_fractional_run();
    long[9] = "400000";
    let file = "live.mcap";
    let path = dir.join(file);
    let mut child = start(&dir, &with_out(&long, file));
    wait_units(&mut child, &path, 2);
    let o = run(&dir, &["resume", file, "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("process {}", child.id())),
        "the holder is named: {}",
        stderr(&o)
    );
    sigkill(child);
    // the kernel released the dead coordinator's lock: a resume runs, and a second is refused
    let kept = committed(&path);
    let mut first = start(&dir, &["resume", file, "--quiet"]);
    wait_units(&mut first, &dir.join(format!("{file}.resuming")), kept + 1);
    let o = run(&dir, &["resume", file, "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("process {}", first.id())),
        "{}",
        stderr(&o)
    );
    // and the refused resume did not disturb the one running
    assert!(first.try_wait().unwrap().is_none());
    sigkill(first);
}

#[test]
fn a_killed_resumes_progress_is_kept() {
    let dir = test_dir("edge-killed-resume");
    ok(&dir, &with_out(&small_fractional_run(), "whole.mcap"));
    let file = "killed.mcap";
    let path = dir.join(file);
    let resuming = dir.join(format!("{file}.resuming"));
    let mut child = start(&dir, &with_out(&small_fractional_run(), file));
    wait_units(&mut child, &path, 3);
    sigkill(child);
    let at_kill = committed(&path);
    let mut resume = start(&dir, &["resume", file, "--quiet"]);
    wait_units(&mut resume, &resuming, at_kill + 20);
    sigkill(resume);
    let in_resuming = committed(&resuming);
    assert!(in_resuming >= at_kill + 20);
    ok(&dir, &["resume", file, "--quiet"]);
    let v = inspect(&dir, file);
    let kept: usize = v["metadata"]["resume"]["kept_units"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        kept >= in_resuming,
        "kept {kept} units; the killed resume held {in_resuming} (the killed run {at_kill})"
    );
    assert!(!resuming.exists());
    assert_eq!(v["points"], points(&dir, "whole.mcap"));
    assert_eq!(digests(&path), digests(&dir.join("whole.mcap")));
}

/// Rewrites the `program_version` of a run file in place (same length, so the file stays
/// readable), and returns the version written.
fn other_version(path: &Path) -> String {
    let mut bytes = std::fs::read(path).unwrap();
    let ours = proto::PROGRAM_VERSION.as_bytes();
    let key = b"program_version";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("a run metadata record");
    let v = at
        + bytes[at..]
            .windows(ours.len())
            .position(|w| w == ours)
            .expect("the version follows its key");
    let mut other = ours.to_vec();
    other[0] = if other[0] == b'9' { b'8' } else { b'9' };
    bytes[v..v + ours.len()].copy_from_slice(&other);
    std::fs::write(path, bytes).unwrap();
    String::from_utf8(other).unwrap()
}

#[test]
fn files_of_another_version_are_refused_by_resume_and_merge() {
    let dir = test_dir("edge-version");
    let file = "killed.mcap";
    let mut child = start(&dir, &with_out(&small_fractional_run(), file));
    wait_units(&mut child, &dir.join(file), 2);
    sigkill(child);
    let v = other_version(&dir.join(file));
    let before = std::fs::read(dir.join(file)).unwrap();
    let o = run(&dir, &["resume", file, "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&v) && stderr(&o).contains(proto::PROGRAM_VERSION),
        "both versions named: {}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(dir.join(file)).unwrap(), before, "clobbered");
    let mut shard = small_fractional_run();
    shard.extend(["--shard", "0/2"]);
    ok(&dir, &with_out(&shard, "s0.mcap"));
    *shard.last_mut().unwrap() = "1/2";
    ok(&dir, &with_out(&shard, "s1.mcap"));
    let v = other_version(&dir.join("s1.mcap"));
    let o = run(&dir, &["merge", "s0.mcap", "s1.mcap", "--out", "m.mcap"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&v) && stderr(&o).contains(proto::PROGRAM_VERSION),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("m.mcap").exists());
}

#[test]
fn merge_never_writes_onto_one_of_its_inputs() {
    let dir = test_dir("edge-merge-out");
    let mut shard = small_fractional_run();
    shard.extend(["--shard", "0/2"]);
    ok(&dir, &with_out(&shard, "s0.mcap"));
    *shard.last_mut().unwrap() = "1/2";
    ok(&dir, &with_out(&shard, "s1.mcap"));
    let before = std::fs::read(dir.join("s1.mcap")).unwrap();
    std::fs::create_dir(dir.join("sub")).unwrap();
    for out in ["s1.mcap", "./sub/../s1.mcap"] {
        let o = run(
            &dir,
            &["merge", "s0.mcap", "s1.mcap", "--out", out, "--force"],
        );
        assert_eq!(o.status.code(), Some(2), "{out}: {}", stderr(&o));
        assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
        assert_eq!(std::fs::read(dir.join("s1.mcap")).unwrap(), before);
    }
}

#[test]
fn a_config_for_another_model_and_a_repeated_fix_are_refused() {
    let dir = test_dir("edge-misconfig");
    std::fs::write(
        dir.join("tapping.toml"),
        "model = \"tapping\"\n[fractional]\nrealizations = 10\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("tapping2.toml"),
        "model = \"tapping\"\n[tapping]\ntaps = 4\n",
    )
    .unwrap();
    assert_refused(
        &dir,
        &["run", "--out", "x.mcap", "--quiet"],
        &[
            (
                &["--config", "tapping.toml"],
                "[fractional] table is for another model",
            ),
            (&["rsa", "--config", "tapping2.toml"], "model = \"tapping\""),
        ],
        "x.mcap",
    );
    ok(&dir, &with_out(&small_fractional_run(), "f.mcap"));
    let o = run(
        &dir,
        &[
            "fit",
            "f.mcap",
            "--law",
            "ml",
            "--fix",
            "alpha=0.9",
            "--fix",
            "alpha=0.8",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("more than once"), "{}", stderr(&o));
}

/// Runs `granular ARGS` with its stdout closed before it writes (a reader that went away).
fn closed_stdout(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut child = Command::new(granular())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

fn full_stdout(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(granular())
        .args(args)
        .current_dir(dir)
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .stderr(Stdio::piped())
        .output()
        .unwrap()
}

#[test]
fn a_closed_stdout_ends_quietly_and_a_full_one_with_one_line() {
    let dir = test_dir("edge-stdout");
    ok(&dir, &with_out(&small_fractional_run(), "f.mcap"));
    let cases: [&[&str]; 5] = [
        &["inspect", "f.mcap"],
        &["inspect", "f.mcap", "--json"],
        &["ml", "--alpha", "0.5", "--x", "1,2,3"],
        &["replay", "f.mcap", "--point", "0", "--realization", "3"],
        &["fit", "f.mcap", "--law", "ml"],
    ];
    for args in cases {
        let o = closed_stdout(&dir, args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
        let o = full_stdout(&dir, args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert_eq!(
            stderr(&o).trim_end().lines().collect::<Vec<_>>(),
            ["error: writing to standard output: No space left on device (os error 28)"],
            "{args:?}"
        );
    }
    let o = full_stdout(&dir, &with_out(&small_fractional_run(), "g.mcap"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("error: writing to standard output")
            && !stderr(&o).contains("panicked"),
        "{}",
        stderr(&o)
    );
    assert_eq!(inspect(&dir, "g.mcap")["complete"], true);
}

/// A killed run is interrupted: `inspect`, `fit` and `report` show the curves of its
/// committed units, marked partial, and name `granular resume`.
#[test]
fn an_interrupted_run_is_shown_partial_by_every_reader() {
    let dir = test_dir("edge-fit-killed");
    let file = "killed.mcap";
    let mut child = start(&dir, &with_out(&small_fractional_run(), file));
    wait_units(&mut child, &dir.join(file), 2);
    sigkill(child);
    let v = inspect(&dir, file);
    assert_eq!(v["state"], "interrupted", "{}", v["state"]);
    assert_eq!(v["partial"], true);
    let units = v["units"].as_u64().unwrap();
    let committed: u64 = coordinator::runfile::reader::read_run(&dir.join(file))
        .unwrap()
        .units
        .iter()
        .filter(|u| u.point == 0)
        .map(|u| u.realizations)
        .sum();
    assert!(units >= 2 && committed > 0);
    let first = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["point"] == 0)
        .expect("point 0's committed curve");
    assert_eq!(first["n"][0].as_u64(), Some(committed), "{first}");
    let text = ok(&dir, &["inspect", file]);
    assert!(
        text.contains("state: interrupted") && text.contains("granular resume"),
        "{text}"
    );
    let fit = ok(&dir, &["fit", file, "--law", "ml"]);
    assert!(
        fit.starts_with("INTERRUPTED") && fit.contains("partial"),
        "{fit}"
    );
    let docs: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["fit", file, "--law", "ml", "--json"])).unwrap();
    assert!(!docs.as_array().unwrap().is_empty());
    assert!(
        docs.as_array()
            .unwrap()
            .iter()
            .all(|d| d["partial"] == true)
    );
    ok(&dir, &["report", file, "--out", "rep"]);
    let html = std::fs::read_to_string(dir.join("rep/index.html")).unwrap();
    assert!(
        html.contains("PARTIAL"),
        "the report does not say it is partial"
    );
}

/// The `run --out x.mcap` cases of absurd sizes: each needs more memory than any machine has.
const ABSURD: [(&[&str], &str); 5] = [
    (
        &["tapping", "--disks", "99999999999999"],
        "99999999999999 disks",
    ),
    (&["rsa", "--lattice", "4294967294"], "4294967294 sites"),
    (
        &["fractional", "--bins", "4294967295"],
        "4294967295 time bins",
    ),
    (
        &[
            "fractional",
            "--realizations",
            "999999999999999",
            "--unit-size",
            "1",
        ],
        "the run's bins and units",
    ),
    (
        &["tapping", "--taps", "4000000000"],
        "the run's bins and units",
    ),
];

#[test]
fn absurd_sizes_are_refused_by_a_bound_from_memory_before_any_work() {
    let dir = test_dir("edge-absurd-sizes");
    for (args, size) in ABSURD {
        let o = run(
            &dir,
            &[&["run"][..], args, &["--out", "x.mcap", "--quiet"]].concat(),
        );
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("more than this machine's") && e.contains("(MemTotal)") && e.contains(size),
            "{args:?}: the estimate, the bound and the size are named: {e}"
        );
        assert!(
            !e.contains("panicked") && !e.contains("memory allocation"),
            "{e}"
        );
        assert!(!dir.join("x.mcap").exists(), "{args:?} wrote a file");
        assert!(!dir.join("x.mcap.lock").exists(), "{args:?} left a lock");
    }
    // nothing clobbered: an existing file given with --force is left as it was
    std::fs::write(dir.join("kept.mcap"), "kept").unwrap();
    let o = run(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "99999999999999",
            "--out",
            "kept.mcap",
            "--force",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("kept.mcap")).unwrap(), b"kept");
    // the bound is in the help
    let help = ok(&dir, &["run", "tapping", "--help"]);
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        help.contains("≥ 21") && help.contains("1 KiB per disk"),
        "{help}"
    );
    // a huge size that fits (10⁶ disks: about 1 GB in one worker) starts: its file appears
    let mut child = start(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "1000000",
            "--workers",
            "1",
            "--out",
            "big.mcap",
            "--quiet",
        ],
    );
    let t0 = Instant::now();
    while !dir.join("big.mcap").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "a run of 10⁶ disks was refused"
        );
        assert!(t0.elapsed() < Duration::from_secs(30), "no file appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    sigkill(child);
}

#[test]
fn fit_refuses_a_window_beyond_the_data_and_a_single_realization() {
    let dir = test_dir("edge-fit-window");
    ok(&dir, &with_out(&small_fractional_run(), "f.mcap"));
    for (window, needle) in [
        (["--from", "1e7"], "--from 10000000 lies beyond the data"),
        (["--to", "1e-9"], "lies before the data"),
    ] {
        for json in [false, true] {
            let mut args = vec!["fit", "f.mcap", window[0], window[1]];
            if json {
                args.push("--json");
            }
            let o = run(&dir, &args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            assert!(
                stderr(&o).contains(needle) && stderr(&o).contains("run from t = "),
                "the data's range is said: {}",
                stderr(&o)
            );
            assert!(o.stdout.is_empty());
        }
    }
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "150",
            "--taps",
            "4",
            "--replicas",
            "1",
            "--workers",
            "1",
            "--out",
            "one.mcap",
            "--quiet",
        ],
    );
    let o = run(&dir, &["fit", "one.mcap"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 realization per point") && stderr(&o).contains("≥ 2"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_batch_error_whose_batch_fits_all_sit_on_a_bound_is_undetermined() {
    // seed 3 (portable powers, the default; the v1 seed key and the engine's rules these
    // replicas were found with): of the 8 replicas' batch fits of global_density, the 6 that
    // converge all hold alpha at its bound 1 (their spread, 0, is no error bar)
    let dir = test_dir("edge-fit-bound");
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "150",
            "--taps",
            "40",
            "--replicas",
            "8",
            "--seed",
            "3",
            "--stream",
            "v1",
            "--rules",
            "engine",
            "--workers",
            "2",
            "--out",
            "t.mcap",
            "--quiet",
        ],
    );
    let text = ok(&dir, &["fit", "t.mcap", "--law", "ml", "--from", "10"]);
    assert!(!text.contains("± 0.000e0"), "{text}");
    let global = &text[text.find("global_density").expect("the global_density fit")..];
    let alpha = global
        .lines()
        .find(|l| l.trim_start().starts_with("alpha"))
        .unwrap();
    assert!(
        alpha.contains("at bound 1") && alpha.contains("batch: undetermined"),
        "{alpha}"
    );
    let docs: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &["fit", "t.mcap", "--law", "ml", "--from", "10", "--json"],
    ))
    .unwrap();
    let doc = docs
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["observable"] == "global_density")
        .unwrap();
    let fit = &doc["fits"][0];
    assert_eq!(
        fit["batch_undetermined"],
        serde_json::json!(["alpha"]),
        "{fit}"
    );
    assert!(fit["batch_stderr"].get("alpha").is_none(), "{fit}");
    assert!(fit["batch_stderr"]["tau"].as_f64().unwrap() > 0.0, "{fit}");
}

/// The steps a run file holds, in checkpointed taps: every tap of its committed replicas, and
/// the last checkpoint of each replica in progress (0 if the file cannot be read yet).
fn steps_held(path: &Path, taps: u64) -> u64 {
    let Ok(f) = coordinator::runfile::reader::read_run(path) else {
        return 0;
    };
    let done = |point: u32, r: u64| {
        f.units.iter().any(|u| {
            u.point == point
                && (u.first_realization..u.first_realization + u.realizations).contains(&r)
        })
    };
    let mut last: BTreeMap<(u32, u64), u64> = BTreeMap::new();
    for c in f
        .checkpoints
        .iter()
        .filter(|c| !done(c.point, c.realization))
    {
        let e = last.entry((c.point, c.realization)).or_default();
        *e = (*e).max(c.step);
    }
    f.units.iter().map(|u| u.realizations * taps).sum::<u64>() + last.values().sum::<u64>()
}

/// What the run `file` holds: the more of the file and a killed resume's `.resuming` beside
/// it (the one the next resume continues from).
fn progress(dir: &Path, file: &str, taps: u64) -> u64 {
    steps_held(&dir.join(file), taps).max(steps_held(&dir.join(format!("{file}.resuming")), taps))
}

/// A small deterministic generator (xorshift64*) for the kill moments.
struct Moments(u64);

impl Moments {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn ten_random_kills_of_a_tapping_run_and_its_resumes_end_as_the_uninterrupted_run() {
    // 2 replicas × 40 taps of 150 disks, a checkpoint every 2 taps; the coordinator (the run,
    // then each resume) is SIGKILLed at 10 moments drawn from a fixed seed: once the file holds
    // a drawn share of the work, after a drawn extra delay (so kills fall between checkpoints,
    // and some before a resume has read its file)
    const TAPS: u64 = 40;
    let args = [
        "run",
        "tapping",
        "--disks",
        "150",
        "--taps",
        "40",
        "--replicas",
        "2",
        "--checkpoint-every",
        "2",
        "--seed",
        "23",
        "--workers",
        "2",
        "--quiet",
    ];
    let dir = test_dir("edge-ten-kills");
    let t0 = Instant::now();
    ok(&dir, &with_out(&args, "whole.mcap"));
    let total = 2 * TAPS;
    let file = "killed.mcap";
    let mut moments = Moments(0x9e37_79b9_7f4a_7c15);
    let mut targets: Vec<u64> = (0..10)
        .map(|_| (moments.next() * 0.8 * total as f64) as u64)
        .collect();
    targets.sort();
    let mut held = 0;
    let mut log = Vec::new();
    for (k, &target) in targets.iter().enumerate() {
        let delay = Duration::from_millis((moments.next() * 40.0) as u64);
        let mut child = if k == 0 {
            start(&dir, &with_out(&args, file))
        } else {
            start(&dir, &["resume", file, "--quiet"])
        };
        let waited = Instant::now();
        while progress(&dir, file, TAPS) < target {
            assert!(
                child.try_wait().unwrap().is_none(),
                "kill {k}: the run ended before {target} of {total} steps"
            );
            assert!(
                waited.elapsed() < Duration::from_secs(60),
                "kill {k}: no progress"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(delay);
        assert!(
            child.try_wait().unwrap().is_none(),
            "kill {k}: the run ended before its kill"
        );
        let seen = progress(&dir, file, TAPS);
        sigkill(child);
        let now = progress(&dir, file, TAPS);
        log.push(format!(
            "kill {k} at ≥ {target} steps + {delay:?}: {now} held"
        ));
        assert!(
            now >= held && now >= seen,
            "kill {k}: progress went back from {held} (seen {seen} at the kill) to {now}: {log:?}"
        );
        held = now;
    }
    ok(&dir, &["resume", file, "--quiet"]);
    let v = inspect(&dir, file);
    assert_eq!(v["complete"], true, "{log:?}");
    assert_eq!(v["points"], points(&dir, "whole.mcap"), "{log:?}");
    assert_eq!(
        digests(&dir.join(file)),
        digests(&dir.join("whole.mcap")),
        "{log:?}"
    );
    assert!(!dir.join(format!("{file}.resuming")).exists());
    eprintln!("{}\nwall time {:.1?}", log.join("\n"), t0.elapsed());
}
