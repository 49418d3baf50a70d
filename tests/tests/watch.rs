//! `granular watch` through the real binaries: a run is watched while it goes (`--json`, one
//! document per look): the realizations done and each bin's `n` grow look by look, the run is
//! `live` until it is `finished`, and the last look's curves are `inspect --json`'s of the
//! finished file, bit for bit. Its `--html` page, opened in headless Chromium while the run
//! goes, reloads itself and shows its charts loaded. On a killed run's file `watch` says it
//! was killed, and its partial ensembles are exactly those of a run that stopped there (a run
//! of as many realizations, same seed).

mod util;

use serde_json::Value;
use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use util::*;

const RUN: &[&str] = &[
    "run",
    "fractional",
    "--bins",
    "40",
    "--t-max",
    "1e6",
    "--unit-size",
    "25",
    "--seed",
    "5",
    "--quiet",
];

fn lines(out: &[u8]) -> Vec<Value> {
    out.lines()
        .map(|l| serde_json::from_str(&l.unwrap()).expect("a watch --json line is JSON"))
        .collect()
}

/// The curve of point `p` in a watch document, as `inspect --json` writes a series.
fn curve(d: &Value, p: usize) -> [Value; 4] {
    let q = &d["points"][p];
    [
        q["axis"].clone(),
        q["mean"].clone(),
        q["sem"].clone(),
        q["n"].clone(),
    ]
}

fn inspect_curve(v: &Value, p: usize, observable: &str) -> [Value; 4] {
    let s = v["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["point"] == p && s["observable"] == observable)
        .unwrap_or_else(|| panic!("no {observable} series of point {p}"));
    [
        s["axis"].clone(),
        s["mean"].clone(),
        s["sem"].clone(),
        s["n"].clone(),
    ]
}

fn wait_for(what: &str, timeout: Duration, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn watch_follows_a_live_run_to_the_numbers_inspect_prints() {
    let dir = test_dir("watch-live");
    std::fs::create_dir(dir.join("page")).unwrap();
    let mut args = RUN.to_vec();
    args.extend([
        "--gamma",
        "3/2,1",
        "--realizations",
        "40000",
        "--workers",
        "2",
        "--out",
        "live.mcap",
    ]);
    let mut run = spawn(&dir, &args);
    wait_for("the run file", Duration::from_secs(20), || {
        dir.join("live.mcap").exists()
    });
    let watch = Command::new(granular())
        .args([
            "watch",
            "live.mcap",
            "--json",
            "--every",
            "0.5",
            "--html",
            "page",
        ])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

    // the page, while the run goes: a reloading page whose charts load in a browser
    let page = dir.join("page");
    let index = page.join("index.html");
    wait_for("the page with charts", Duration::from_secs(30), || {
        std::fs::read_to_string(&index).is_ok_and(|h| h.contains("<img"))
    });
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(
        html.contains("<meta http-equiv=\"refresh\" content=\"1\">"),
        "a live page reloads itself: {}",
        &html[..html.len().min(400)]
    );
    assert!(html.contains("live"), "the page says the run is live");
    let n_png = html.matches("<img src=").count();
    let n_svg = html.matches(".svg\">SVG</a>").count();
    assert!(
        n_png > 0 && n_svg == n_png,
        "{n_png} charts, {n_svg} SVG links"
    );
    // the probe's copy does not reload (it would reload before the probe reports)
    let still = html.replace("<meta http-equiv=\"refresh\" content=\"1\">", "");
    check_page_in_browser(&page, &still, n_png, n_svg);
    assert!(
        run.try_wait().unwrap().is_none(),
        "the run ended before the browser check: make it longer"
    );

    let out = watch.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "watch failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(run.wait().unwrap().success());
    let docs = lines(&out.stdout);
    assert!(docs.len() >= 3, "{} looks", docs.len());
    let last = docs.last().unwrap();
    assert_eq!(last["state"], "finished");
    assert!(
        docs[..docs.len() - 1]
            .iter()
            .all(|d| d["state"] == "running")
    );
    // the numbers grow, and a point's n is its realizations done (every bin of the point
    // estimator holds a value per realization)
    let mut seen = Vec::new();
    for d in &docs {
        let done = d["done"].as_u64().unwrap();
        assert!(
            seen.last().is_none_or(|&s| s <= done),
            "done went back: {seen:?} then {done}"
        );
        seen.push(done);
        if d["points"].as_array().unwrap().is_empty() {
            // the file not readable yet: the run is starting
            assert_eq!(d["state"], "running");
            continue;
        }
        assert_eq!(d["planned"], 80000);
        for p in d["points"].as_array().unwrap() {
            let n = p["n"].as_array().unwrap();
            assert!(
                n.iter().all(|x| x == &p["done"]),
                "n {:?} of {}",
                &n[..3.min(n.len())],
                p["done"]
            );
        }
    }
    seen.dedup();
    assert!(seen.len() >= 3, "the looks saw the run grow: {seen:?}");
    assert!(
        docs.iter()
            .any(|d| d["state"] == "running" && d["eta_s"].as_f64().is_some_and(|e| e > 0.0)),
        "a live look gives an ETA"
    );
    assert_eq!(last["done"], 80000);
    let finished = inspect(&dir, "live.mcap");
    for p in 0..2 {
        assert_eq!(last["points"][p]["observable"], "density");
        assert_eq!(
            curve(last, p),
            inspect_curve(&finished, p, "density"),
            "point {p}: watch's last look against inspect --json"
        );
    }
    // the finished page no longer reloads
    let html = std::fs::read_to_string(&index).unwrap();
    assert!(!html.contains("http-equiv=\"refresh\""));
}

#[test]
fn watch_on_a_killed_run_says_so_and_shows_the_run_as_if_it_stopped_there() {
    let dir = test_dir("watch-killed");
    let mut args = RUN.to_vec();
    args.extend([
        "--gamma",
        "3/2",
        "--realizations",
        "20000",
        "--workers",
        "1",
    ]);
    let at = kill_at(&dir, &args, "killed.mcap", 12).expect("the run ended before the kill");
    assert!(at >= 12);
    let out = ok(&dir, &["watch", "killed.mcap", "--json"]);
    let docs = lines(out.as_bytes());
    assert_eq!(docs.len(), 1, "a killed run is shown once");
    let d = &docs[0];
    assert_eq!(d["state"], "interrupted");
    assert_eq!(d["holder"], Value::Null);
    let done = d["done"].as_u64().unwrap();
    assert_eq!(done, 25 * at as u64, "{at} units of 25");
    let text = ok(&dir, &["watch", "killed.mcap"]);
    assert!(
        text.contains("INTERRUPTED") && text.contains("granular resume"),
        "{text}"
    );
    assert!(text.contains(&format!("{done} of 20000")), "{text}");
    // one worker commits units in order: the killed file holds realizations 0..done, which a
    // run of `done` realizations computes
    let mut args = RUN.to_vec();
    let n = done.to_string();
    args.extend([
        "--gamma",
        "3/2",
        "--realizations",
        &n,
        "--workers",
        "1",
        "--out",
        "stopped.mcap",
    ]);
    ok(&dir, &args);
    let stopped = inspect(&dir, "stopped.mcap");
    assert_eq!(curve(d, 0), inspect_curve(&stopped, 0, "density"));
    // inspect shows the interrupted run's committed curve, the same
    let killed = inspect(&dir, "killed.mcap");
    assert_eq!(killed["state"], "interrupted");
    assert_eq!(
        inspect_curve(&killed, 0, "density"),
        inspect_curve(&stopped, 0, "density")
    );
}

#[test]
fn watch_refuses_a_missing_file_or_directory() {
    let dir = test_dir("watch-bad");
    let o = run(&dir, &["watch", "none.mcap"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
    let mut args = RUN.to_vec();
    args.extend([
        "--gamma",
        "3/2,1",
        "--realizations",
        "50",
        "--workers",
        "1",
        "--out",
        "r.mcap",
    ]);
    ok(&dir, &args);
    let o = run(&dir, &["watch", "r.mcap", "--html", "nodir"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&dir, &["watch", "r.mcap", "--every", "0"]);
    assert_eq!(o.status.code(), Some(2));
    // a finished file is shown once
    let text = ok(&dir, &["watch", "r.mcap"]);
    assert!(
        text.contains("finished") && text.contains("50 of 50"),
        "{text}"
    );
}
