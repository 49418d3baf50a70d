//! `granular run … --target-sem S` through the real binaries: each point adds units in
//! realization order until the largest standard error of its density over the bins is ≤ S,
//! or its cap (`--realizations`) is done. The file (ensembles, digests, the `/target` stop
//! record) is the same for 1 and 3 workers and after a kill and `resume`; the sem reached is
//! ≤ S and the prefix one unit shorter was not (checked from the file's per-unit exact sums);
//! the cap is honoured; a bad S is refused with exit 2 and nothing written.

mod util;

use coordinator::domain::accumulate::BinSums;
use coordinator::runtime::target::max_sem;
use std::path::Path;
use util::*;

/// γ = 2/3 needs about 3600 realizations for S = 2e-3 (more than its cap of 3000), γ = 3/2
/// about 1400: one point stops at the target, the other at its cap.
const ARGS: [&str; 7] = [
    "--unit-size",
    "25",
    "--seed",
    "17",
    "--quiet",
    "--target-sem",
    "2e-3",
];
const S: f64 = 2e-3;

fn with(extra: &[&str]) -> Vec<String> {
    small_fractional(&ARGS)
        .into_iter()
        .chain(extra.iter().copied())
        .map(str::to_string)
        .collect()
}

fn run_ok(dir: &Path, args: &[String]) {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(dir, &a);
}

/// Per point: the stop record's (realizations, units, sem, reached).
fn stops(v: &serde_json::Value) -> Vec<(u64, u64, f64, bool)> {
    v["target"]
        .as_array()
        .expect("a target run's inspect --json has `target`")
        .iter()
        .map(|t| {
            (
                t["realizations"].as_u64().unwrap(),
                t["units"].as_u64().unwrap(),
                t["sem"].as_f64().unwrap(),
                t["reached"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// Per point: the largest sem of the density over the prefixes of all its units, and of all
/// but the last one, from the file's per-unit exact sums.
fn prefix_sems(dir: &Path, file: &str) -> Vec<(f64, Option<f64>, u64)> {
    let f = coordinator::runfile::reader::read_run(&dir.join(file)).unwrap();
    let plan = coordinator::runfile::config::StoredConfig::read(&f.meta.config)
        .unwrap()
        .plan;
    let mut out = Vec::new();
    for (p, point) in plan.points.iter().enumerate() {
        let obs = worker::models::observables(point);
        let o = obs.iter().position(|o| o.name == "density").unwrap();
        let mut units: Vec<_> = f
            .unit_sums
            .iter()
            .filter(|u| u.point as usize == p)
            .collect();
        units.sort_by_key(|u| u.first_realization);
        // a prefix from realization 0, without gaps
        let mut next = 0;
        for u in &units {
            assert_eq!(
                u.first_realization, next,
                "{file}: point {p}'s units have a gap"
            );
            next += u.realizations;
        }
        let sum = |us: &[&coordinator::runfile::records::UnitSumsRecord]| {
            let mut s = BinSums::new(obs[o].axis.len());
            for u in us {
                for b in u.sums[o].iter().flatten() {
                    s.merge(b);
                }
            }
            s
        };
        let all = max_sem(&obs[o], &sum(&units)).unwrap();
        let shorter = max_sem(&obs[o], &sum(&units[..units.len() - 1]));
        out.push((all, shorter, next));
    }
    out
}

#[test]
fn a_target_run_stops_at_the_same_prefix_for_any_worker_count_and_after_a_kill() {
    let dir = test_dir("target-sem");
    run_ok(&dir, &with(&["--workers", "1", "--out", "w1.mcap"]));
    run_ok(&dir, &with(&["--workers", "3", "--out", "w3.mcap"]));
    let one = inspect(&dir, "w1.mcap");
    let three = inspect(&dir, "w3.mcap");
    assert_eq!(one["points"], three["points"], "ensembles, W = 1 against 3");
    assert_eq!(
        one["target"], three["target"],
        "stop record, W = 1 against 3"
    );
    assert_eq!(one["units"], three["units"]);
    assert_eq!(digests(&dir.join("w1.mcap")), digests(&dir.join("w3.mcap")));
    assert_eq!(one["config"]["target"]["sem"], S);
    assert_eq!(one["config"]["target"]["observable"], "density");

    let st = stops(&one);
    let prefixes = prefix_sems(&dir, "w1.mcap");
    let curves = curves(&one["points"]);
    for (p, (&(n, units, sem, reached), &(all, shorter, next))) in
        st.iter().zip(&prefixes).enumerate()
    {
        // the record is the file's per-unit data, and the largest sem inspect prints
        assert_eq!(
            next, n,
            "point {p}: the units hold the realizations the record says"
        );
        assert_eq!(units, n.div_ceil(25), "point {p}");
        assert_eq!(all, sem, "point {p}: the record's sem from the unit sums");
        let printed = curves[p].2.iter().copied().filter(|s| s.is_finite());
        assert_eq!(
            printed.fold(0.0, f64::max),
            sem,
            "point {p}: inspect's largest sem"
        );
        assert_eq!(
            curves[p].3[curves[p].3.len() - 1],
            n,
            "point {p}: n of the last bin"
        );
        if reached {
            assert!(sem <= S, "point {p}: sem {sem} > S = {S}");
            let shorter = shorter.unwrap();
            assert!(
                shorter > S,
                "point {p}: one unit fewer ({} realizations) already had sem {shorter} ≤ S",
                n - 25
            );
        } else {
            assert_eq!(
                n, 3000,
                "point {p}: stopped short of S = {S} and of the cap"
            );
            assert!(sem > S, "point {p}: sem {sem} ≤ S but not reached");
        }
    }
    assert!(
        st[1].3 && st[1].0 < 3000,
        "γ = 3/2 stops at S before the cap: {st:?}"
    );
    assert!(
        !st[0].3 && st[0].0 == 3000,
        "γ = 2/3 stops at its cap: {st:?}"
    );

    // killed after 7 and after 60 units, resumed: the same file
    let base: Vec<String> = with(&["--workers", "2"]);
    let base: Vec<&str> = base.iter().map(String::as_str).collect();
    for (k, after) in [7usize, 60].into_iter().enumerate() {
        let file = format!("killed{k}.mcap");
        let at = kill_at(&dir, &base, &file, after).expect("the run ended before the kill");
        let killed = inspect(&dir, &file);
        assert_eq!(killed["complete"], false);
        assert!(
            killed.get("target").is_none(),
            "a killed run has no stop record yet"
        );
        ok(&dir, &["resume", &file, "--quiet"]);
        let r = inspect(&dir, &file);
        assert_eq!(
            r["points"], one["points"],
            "kill {k} after {at} units: ensembles"
        );
        assert_eq!(r["target"], one["target"], "kill {k}: stop record");
        assert_eq!(r["metadata"]["resume"]["kept_units"], at.to_string());
        assert_eq!(
            digests(&dir.join(&file)),
            digests(&dir.join("w1.mcap")),
            "kill {k}"
        );
    }
}

#[test]
fn the_cap_is_honoured() {
    let dir = test_dir("target-sem-cap");
    // both points need more than 1000 realizations for S = 2e-3
    let mut args = with(&["--workers", "2", "--out", "cap.mcap"]);
    let i = args.iter().position(|a| a == "3000").unwrap();
    args[i] = "1000".into();
    run_ok(&dir, &args);
    let v = inspect(&dir, "cap.mcap");
    for (p, &(n, units, sem, reached)) in stops(&v).iter().enumerate() {
        assert_eq!(
            (n, units, reached),
            (1000, 40, false),
            "point {p}: sem {sem}"
        );
        assert!(sem > S, "point {p}: sem {sem}");
    }
    for (p, c) in curves(&v["points"]).iter().enumerate() {
        assert!(c.3.iter().all(|&n| n == 1000), "point {p}: n {:?}", c.3);
    }
}

#[test]
fn a_bad_target_is_refused_and_writes_nothing() {
    let dir = test_dir("target-sem-bad");
    let base = &[
        "run",
        "fractional",
        "--realizations",
        "10",
        "--quiet",
        "--out",
        "bad.mcap",
    ];
    assert_refused(
        &dir,
        base,
        &[
            (&["--target-sem", "0"], "not > 0"),
            (&["--target-sem", "-1e-3"], "not > 0"),
            (&["--target-sem", "nan"], "not finite"),
            (&["--target-sem", "inf"], "not finite"),
            (&["--target-sem", "1e-3", "--shard", "0/2"], "--shard"),
            (
                &["--target-sem", "1e-3", "--target-observable", "coverage"],
                "no such observable",
            ),
            (&["--target-observable", "density"], "needs --target-sem"),
        ],
        "bad.mcap",
    );
    std::fs::write(
        dir.join("zero.toml"),
        "model = \"fractional\"\ntarget_sem = 0\n",
    )
    .unwrap();
    assert_refused(
        &dir,
        base,
        &[(&["--config", "zero.toml"], "target_sem")],
        "bad.mcap",
    );
}
