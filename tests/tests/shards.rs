//! Shards and exact merge through the real binaries: for every model, a run split into 3
//! shards run as separate processes and merged is bit-identical to the unsharded run
//! (ensembles, per-realization digests, step records); the merged file works with `inspect`,
//! `replay` and `fit`; shards of different runs, duplicates and incomplete sets exit 2 with a
//! message naming the problem and write no file; `--allow-partial` names what is missing and
//! marks the file partial.

mod util;

use std::path::Path;
use std::process::{Command, Stdio};
use util::*;

/// Step records and snapshots of a file, in a canonical order.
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

/// Runs the 3 shards of `args` at once as separate processes.
fn run_shards(dir: &Path, args: &[&str], prefix: &str) {
    let children: Vec<_> = (0..3)
        .map(|i| {
            let shard = format!("{i}/3");
            let out = format!("{prefix}{i}.mcap");
            Command::new(granular())
                .args(args)
                .args(["--shard", &shard, "--out", &out])
                .current_dir(dir)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("granular starts")
        })
        .collect();
    for (i, c) in children.into_iter().enumerate() {
        let out = c.wait_with_output().expect("granular runs");
        assert!(
            out.status.success(),
            "shard {i}/3 failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Unsharded vs 3 merged shards, bit for bit.
fn merged_equals_unsharded(name: &str, args: &[&str]) {
    let dir = test_dir(&format!("shards-{name}"));
    let mut whole = args.to_vec();
    whole.extend(["--out", "whole.mcap"]);
    ok(&dir, &whole);
    run_shards(&dir, args, "s");
    // any order of the files
    ok(
        &dir,
        &[
            "merge",
            "s2.mcap",
            "s0.mcap",
            "s1.mcap",
            "--out",
            "merged.mcap",
        ],
    );
    let (a, b) = (inspect(&dir, "whole.mcap"), inspect(&dir, "merged.mcap"));
    assert_eq!(b["points"], a["points"], "{name}: ensembles differ");
    assert_eq!(b["config"], a["config"], "{name}: configs differ");
    assert_eq!(b["complete"], true);
    assert_eq!(b["metadata"]["merge"]["partial"], "false");
    let d = digests(&dir.join("whole.mcap"));
    assert!(!d.is_empty());
    assert_eq!(
        digests(&dir.join("merged.mcap")),
        d,
        "{name}: digests differ"
    );
    assert_eq!(
        records(&dir, "merged.mcap"),
        records(&dir, "whole.mcap"),
        "{name}: step records differ"
    );
    // each shard holds only its part, so the parts really were split
    let parts: Vec<usize> = (0..3)
        .map(|i| digests(&dir.join(format!("s{i}.mcap"))).len())
        .collect();
    assert_eq!(parts.iter().sum::<usize>(), d.len(), "{name}: {parts:?}");
    assert!(parts.iter().all(|&n| n > 0 && n < d.len()), "{parts:?}");
    // the merged file replays like any run
    let (&(p, r), _) = d.iter().last().unwrap();
    ok(
        &dir,
        &[
            "replay",
            "merged.mcap",
            "--point",
            &p.to_string(),
            "--realization",
            &r.to_string(),
        ],
    );
}

#[test]
fn fractional_shards_merge_to_the_unsharded_run() {
    merged_equals_unsharded(
        "fractional",
        &[
            "run",
            "fractional",
            "--gamma",
            "2/3,3/2",
            "--bins",
            "40",
            "--t-max",
            "1e5",
            "--realizations",
            "301",
            "--seed",
            "11",
            "--workers",
            "1",
            "--quiet",
        ],
    );
}

#[test]
fn rsa_shards_merge_to_the_unsharded_run() {
    merged_equals_unsharded(
        "rsa",
        &[
            "run",
            "rsa",
            "--lattice",
            "2000",
            "--lattices",
            "7",
            "--t-max",
            "100",
            "--bins",
            "30",
            "--protocol",
            "const:0.02",
            "--protocol",
            "const:0",
            "--seed",
            "5",
            "--workers",
            "1",
            "--quiet",
        ],
    );
}

#[test]
fn rsa_text_convention_shards_merge_to_the_unsharded_run() {
    merged_equals_unsharded(
        "rsa-text",
        &[
            "run",
            "rsa",
            "--convention",
            "text",
            "--lattice",
            "2000",
            "--lattices",
            "7",
            "--t-max",
            "100",
            "--bins",
            "30",
            "--protocol",
            "const:0.02",
            "--protocol",
            "const:0",
            "--seed",
            "5",
            "--workers",
            "1",
            "--quiet",
        ],
    );
}

#[test]
fn tapping_shards_merge_to_the_unsharded_run() {
    merged_equals_unsharded(
        "tapping",
        &[
            "run",
            "tapping",
            "--disks",
            "120",
            "--taps",
            "3",
            "--replicas",
            "3",
            "--snapshot-every",
            "2",
            "--seed",
            "3",
            "--workers",
            "1",
            "--quiet",
        ],
    );
}

fn fails_with(dir: &Path, args: &[&str], needle: &str) {
    let out = run(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert!(!dir.join("bad.mcap").exists(), "{args:?} wrote a file");
}

#[test]
fn merging_the_wrong_shards_exits_2_naming_the_problem_and_partial_merges_say_so() {
    let dir = test_dir("shards-errors");
    let base = [
        "run",
        "fractional",
        "--gamma",
        "1",
        "--bins",
        "20",
        "--t-max",
        "1e4",
        "--realizations",
        "60",
        "--workers",
        "1",
        "--quiet",
    ];
    let with = |extra: &[&'static str]| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    run_shards(&dir, &with(&["--seed", "1"]), "s");
    ok(
        &dir,
        &with(&["--seed", "2", "--shard", "2/3", "--out", "other.mcap"]),
    );
    ok(
        &dir,
        &with(&[
            "--seed",
            "1",
            "--omega",
            "0.02",
            "--shard",
            "2/3",
            "--out",
            "bigger.mcap",
        ]),
    );
    ok(
        &dir,
        &with(&["--seed", "1", "--shard", "1/2", "--out", "half.mcap"]),
    );
    ok(&dir, &with(&["--seed", "1", "--out", "whole.mcap"]));
    let m = |files: &[&'static str], extra: &[&'static str]| {
        let mut v = vec!["merge"];
        v.extend_from_slice(files);
        v.extend_from_slice(&["--out", "bad.mcap"]);
        v.extend_from_slice(extra);
        v
    };
    fails_with(
        &dir,
        &m(&["s0.mcap", "s1.mcap", "other.mcap"], &[]),
        "master seeds 1 and 2",
    );
    fails_with(
        &dir,
        &m(&["s0.mcap", "s1.mcap", "bigger.mcap"], &[]),
        "configs",
    );
    fails_with(
        &dir,
        &m(&["s0.mcap", "half.mcap"], &[]),
        "into 3 and 2 shards",
    );
    fails_with(
        &dir,
        &m(&["s0.mcap", "s1.mcap", "s1.mcap"], &[]),
        "both shard 1/3 (a duplicate)",
    );
    fails_with(&dir, &m(&["s0.mcap", "s2.mcap"], &[]), "shard 1/3 missing");
    fails_with(&dir, &m(&["whole.mcap"], &[]), "is not a shard file");
    fails_with(&dir, &m(&["nothing.mcap"], &[]), "does not exist");
    // a shard cut short is named, not merged
    let bytes = std::fs::read(dir.join("s2.mcap")).unwrap();
    std::fs::write(dir.join("cut.mcap"), &bytes[..bytes.len() - 100]).unwrap();
    fails_with(
        &dir,
        &m(&["s0.mcap", "s1.mcap", "cut.mcap"], &[]),
        "incomplete",
    );
    // --allow-partial merges what is there, names what is missing, marks the file
    let out = run(
        &dir,
        &[
            "merge",
            "s0.mcap",
            "s2.mcap",
            "--out",
            "partial.mcap",
            "--allow-partial",
        ],
    );
    assert!(out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("shard 1/3 missing"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = inspect(&dir, "partial.mcap");
    assert_eq!(v["metadata"]["merge"]["partial"], "true");
    assert_eq!(v["metadata"]["merge"]["missing"], "1/3");
    // 60 realizations in blocks of 20: two of the three are in
    assert_eq!(v["points"][0]["n"][0], 40, "{}", v["points"][0]);
    assert_eq!(digests(&dir.join("partial.mcap")).len(), 40);
    // and the full set equals the unsharded run
    ok(
        &dir,
        &[
            "merge",
            "s0.mcap",
            "s1.mcap",
            "s2.mcap",
            "--out",
            "full.mcap",
        ],
    );
    assert_eq!(points(&dir, "full.mcap"), points(&dir, "whole.mcap"));
    ok(&dir, &["fit", "full.mcap", "--json"]);
}
