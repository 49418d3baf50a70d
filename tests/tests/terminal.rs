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
