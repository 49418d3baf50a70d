//! Terminal conventions (issue 30, item 5): `run`, `resume`, `merge` and `report` print one
//! JSON document with `--json` (what was written, where, how long); `run` prints its timing
//! report only with `--timing` (it is always in the file).

mod util;

use util::*;

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

#[test]
fn run_resume_merge_and_report_say_what_they_wrote_in_json() {
    let dir = test_dir("terminal-json");
    let base = small_fractional(&["--seed", "4", "--workers", "2", "--quiet"]);
    let v = json(&ok(
        &dir,
        &[&base[..], &["--out", "r.mcap", "--json"]].concat(),
    ));
    assert_eq!(v["file"], "r.mcap");
    assert_eq!(v["state"], "finished");
    assert_eq!(v["points"], 2);
    assert_eq!(v["realizations"], 6000, "two points of 3000");
    assert!(v["wall_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["timing"]["workers"], "2");

    // the tables without the timing report, unless asked for
    let plain = ok(&dir, &[&base[..], &["--out", "p.mcap"]].concat());
    assert!(
        !plain.contains("timing:") && plain.ends_with("p.mcap\n"),
        "{plain}"
    );
    let timed = ok(
        &dir,
        &[&base[..], &["--out", "t.mcap", "--timing"]].concat(),
    );
    assert!(
        timed.contains("timing:") && timed.contains("wall_s"),
        "{timed}"
    );

    for s in ["0/2", "1/2"] {
        let out = format!("s{}.mcap", &s[..1]);
        ok(&dir, &[&base[..], &["--shard", s, "--out", &out]].concat());
    }
    let m = json(&ok(
        &dir,
        &["merge", "s0.mcap", "s1.mcap", "--out", "m.mcap", "--json"],
    ));
    assert_eq!(m["file"], "m.mcap");
    assert_eq!(m["shards"], serde_json::json!(["0/2", "1/2"]));
    assert_eq!(m["partial"], false);
    assert_eq!(
        inspect(&dir, "m.mcap")["points"],
        inspect(&dir, "r.mcap")["points"]
    );

    let r = json(&ok(&dir, &["report", "r.mcap", "--out", "rep", "--json"]));
    assert!(r["figures"].as_u64().unwrap() >= 1, "{r}");
    assert!(dir.join(r["index"].as_str().unwrap()).is_file(), "{r}");

    // resume --json of a killed run
    let args = [&base[..], &["--unit-size", "25"]].concat();
    assert!(
        kill_at(&dir, &args, "k.mcap", 3).is_some(),
        "the run ended first"
    );
    let k = json(&ok(&dir, &["resume", "k.mcap", "--quiet", "--json"]));
    assert_eq!(k["file"], "k.mcap");
    assert_eq!(k["state"], "finished");
    assert_eq!(
        inspect(&dir, "k.mcap")["points"],
        inspect(&dir, "r.mcap")["points"]
    );
}

#[test]
fn inspect_selects_a_point_and_an_observable_in_three_formats() {
    let dir = test_dir("terminal-inspect");
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "100",
            "--taps",
            "4",
            "--replicas",
            "3",
            "--xi",
            "1,3",
            "--quiet",
            "--out",
            "t.mcap",
        ],
    );
    let sel = ["--point", "1", "--observable", "global_density"];
    let doc = json(&ok(
        &dir,
        &[&["inspect", "t.mcap", "--json"][..], &sel].concat(),
    ));
    let pts = doc["points"].as_array().unwrap();
    assert_eq!(pts.len(), 1);
    assert_eq!(
        (pts[0]["point"].as_u64(), pts[0]["observable"].as_str()),
        (Some(1), Some("global_density"))
    );
    // CSV: one row per tap, full precision, the same numbers as the JSON
    let csv = ok(
        &dir,
        &[&["inspect", "t.mcap", "--format", "csv"][..], &sel].concat(),
    );
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "point,label,observable,axis_name,axis,mean,sem,n");
    assert_eq!(lines.len(), 1 + 5, "taps 0..=4");
    for (k, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[4], k.to_string(), "taps print as integers: {line}");
        let mean: f64 = f[5].parse().unwrap();
        assert_eq!(
            mean.to_bits(),
            pts[0]["mean"][k].as_f64().unwrap().to_bits()
        );
        assert_eq!(f[7], "3");
    }
    // the table: taps as integers, means rounded to their errors' digits
    let text = ok(&dir, &[&["inspect", "t.mcap"][..], &sel].concat());
    let table = &text[text.find("point 1: ").unwrap()..];
    assert_eq!(table.matches(" — ").count(), 1, "one curve: {table}");
    let row = table.lines().nth(2).unwrap();
    let cells: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cells[0], "0", "{row}");
    assert!(
        cells[1].len() <= 8,
        "the mean carries only the digits its error supports: {row}"
    );
    // a point or observable the run does not have is named, with what it has
    for (args, needle) in [
        (&["--point", "2"][..], "points 0 to 1"),
        (&["--observable", "nope"][..], "global_density"),
    ] {
        let o = run(&dir, &[&["inspect", "t.mcap"][..], args].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{err}");
    }
}

/// Progress that moves (issue 30, item 4): before any replica is committed, `watch` counts the
/// replicas in progress by their checkpointed taps.
#[test]
fn watch_counts_replicas_in_progress_by_their_checkpoints() {
    let dir = test_dir("terminal-progress");
    let args = [
        "run",
        "tapping",
        "--disks",
        "200",
        "--taps",
        "300",
        "--replicas",
        "2",
        "--workers",
        "2",
        "--checkpoint-every",
        "5",
        "--quiet",
        "--out",
        "p.mcap",
    ];
    let child = spawn(&dir, &args);
    let start = std::time::Instant::now();
    while checkpoints(&dir.join("p.mcap")) < 4 {
        assert!(start.elapsed().as_secs() < 60, "no checkpoints");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    sigkill(child);
    let v = json(&ok(&dir, &["watch", "p.mcap", "--once", "--json"]));
    assert_eq!(v["state"], "interrupted", "{v}");
    assert_eq!(v["done"], 0, "no replica is committed yet: {v}");
    let partial = v["in_progress"].as_f64().unwrap();
    // at least 4 checkpoints of 5 taps of two 300-tap replicas
    assert!((10.0 / 300.0..2.0).contains(&partial), "{v}");
    let text = ok(&dir, &["watch", "p.mcap", "--once"]);
    assert!(text.contains("worth in progress"), "{text}");
}
