//! `granular run … --target-fit SPEC` through the real binaries: each point adds units in
//! realization order until the Mittag-Leffler law fitted to its density has every named
//! parameter determined with a 68 % jackknife interval no wider than asked, or its cap is done.
//! The file (ensembles, digests, the `/target` record with the fit) is the same for 1 and 3
//! workers and after a kill and `resume`; the record's widths are those of the prefix it
//! names, rebuilt from the file's per-unit exact sums, and the prefix one unit shorter did not
//! meet the target; bad specifications are refused with exit 2 and nothing written.

mod util;

use coordinator::domain::accumulate::BinSums;
use coordinator::domain::target::parse_fit_target;
use coordinator::runtime::target::fit_state;
use std::path::Path;
use util::*;

/// γ = 3/2 meets τ ± 5 %, α ± 0.02 after about 850 realizations; γ = 2/3 does not within its
/// cap of 3000 (its τ, about 9·10⁴, lies near the end of the run).
const SPEC: &str = "tau=5%,alpha=0.02";

fn with(extra: &[&str]) -> Vec<String> {
    small_fractional(&[
        "--unit-size",
        "25",
        "--seed",
        "17",
        "--quiet",
        "--target-fit",
        SPEC,
    ])
    .into_iter()
    .chain(extra.iter().copied())
    .map(str::to_string)
    .collect()
}

fn run_ok(dir: &Path, args: &[String]) {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(dir, &a);
}

/// Per point of a file: the fit target's parameters (met, half-width) on the prefix of all its
/// units and on the prefix without the last one, rebuilt from the per-unit exact sums (batch
/// by batch), and the realizations of the whole prefix.
fn prefix_fits(
    dir: &Path,
    file: &str,
) -> Vec<(
    Vec<coordinator::runfile::records::ParamStop>,
    Vec<coordinator::runfile::records::ParamStop>,
    u64,
)> {
    let f = coordinator::runfile::reader::read_run(&dir.join(file)).unwrap();
    let plan = coordinator::runfile::config::StoredConfig::read(&f.meta.config)
        .unwrap()
        .plan;
    let target = parse_fit_target(SPEC).unwrap();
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
        let mut next = 0;
        for u in &units {
            assert_eq!(
                u.first_realization, next,
                "{file}: point {p}'s units have a gap"
            );
            next += u.realizations;
        }
        let state = |us: &[&coordinator::runfile::records::UnitSumsRecord]| {
            let bins = obs[o].axis.len();
            let mut all = BinSums::new(bins);
            let mut batches = vec![BinSums::new(bins); 16];
            for u in us {
                for (g, b) in u.sums[o].iter().enumerate() {
                    if let Some(b) = b {
                        all.merge(b);
                        batches[g].merge(b);
                    }
                }
            }
            fit_state(&obs[o], &all, &batches, &target)
        };
        out.push((state(&units), state(&units[..units.len() - 1]), next));
    }
    out
}

#[test]
fn a_fit_target_stops_at_the_same_prefix_for_any_worker_count_and_after_a_kill() {
    let dir = test_dir("target-fit");
    run_ok(&dir, &with(&["--workers", "1", "--out", "w1.mcap"]));
    run_ok(&dir, &with(&["--workers", "3", "--out", "w3.mcap"]));
    let one = inspect(&dir, "w1.mcap");
    let three = inspect(&dir, "w3.mcap");
    assert_eq!(one["points"], three["points"], "ensembles, W = 1 against 3");
    assert_eq!(
        one["target"], three["target"],
        "stop record, W = 1 against 3"
    );
    assert_eq!(digests(&dir.join("w1.mcap")), digests(&dir.join("w3.mcap")));
    let config = &one["config"]["target"];
    assert!(config["sem"].is_null(), "{config}");
    assert_eq!(config["fit"]["params"][0]["name"], "tau");
    assert_eq!(config["fit"]["params"][0]["relative"], true);

    let records = one["target"].as_array().expect("a stop record per point");
    let prefixes = prefix_fits(&dir, "w1.mcap");
    for (p, (record, (all, shorter, n))) in records.iter().zip(&prefixes).enumerate() {
        assert_eq!(record["realizations"].as_u64(), Some(*n), "point {p}");
        assert!(record["target_sem"].is_null());
        let fit = record["fit"]
            .as_array()
            .expect("a fit target's record has `fit`");
        // the record is the fit of the prefix it names
        for (r, q) in fit.iter().zip(all) {
            assert_eq!(r["name"], q.name.as_str(), "point {p}");
            assert_eq!(r["met"].as_bool(), Some(q.met), "point {p} {}", q.name);
            assert_eq!(
                r["half_width"].as_f64(),
                q.half_width,
                "point {p} {}",
                q.name
            );
            assert_eq!(r["value"].as_f64(), q.value, "point {p} {}", q.name);
        }
        let reached = record["reached"].as_bool().unwrap();
        assert_eq!(reached, all.iter().all(|q| q.met), "point {p}");
        if reached {
            for q in all {
                let (h, a) = (q.half_width.unwrap(), q.allowed.unwrap());
                assert!(h <= a, "point {p} {}: half-width {h} > allowed {a}", q.name);
            }
            assert!(
                !shorter.iter().all(|q| q.met),
                "point {p}: one unit fewer already met the target: {shorter:?}"
            );
        } else {
            assert_eq!(
                *n, 3000,
                "point {p}: stopped short of the target and of the cap"
            );
        }
    }
    let stop = |p: usize| {
        (
            records[p]["reached"].as_bool().unwrap(),
            records[p]["realizations"].as_u64().unwrap(),
        )
    };
    assert!(
        stop(1).0 && stop(1).1 < 3000,
        "γ = 3/2 meets the target: {records:?}"
    );
    assert_eq!(stop(0), (false, 3000), "γ = 2/3 stops at its cap");

    // killed after 20 units, resumed: the same file
    let base: Vec<String> = with(&["--workers", "2"]);
    let base: Vec<&str> = base.iter().map(String::as_str).collect();
    let at = kill_at(&dir, &base, "killed.mcap", 20).expect("the run ended before the kill");
    ok(&dir, &["resume", "killed.mcap", "--quiet"]);
    let r = inspect(&dir, "killed.mcap");
    assert_eq!(
        r["points"], one["points"],
        "killed after {at} units: ensembles"
    );
    assert_eq!(
        r["target"], one["target"],
        "killed after {at} units: stop record"
    );
    assert_eq!(
        digests(&dir.join("killed.mcap")),
        digests(&dir.join("w1.mcap"))
    );
}

#[test]
fn a_bad_fit_target_is_refused_and_writes_nothing() {
    let dir = test_dir("target-fit-bad");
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
            (&["--target-fit", "beta=0.1"], "unknown name"),
            (&["--target-fit", "tau=0"], "must be > 0"),
            (&["--target-fit", "tau=x%"], "not a number"),
            (&["--target-fit", "from=10"], "at least one parameter"),
            (&["--target-fit", "tau=5%,from=10,to=1"], "window"),
            (
                &["--target-fit", "tau=5%", "--target-sem", "1e-3"],
                "two stopping rules",
            ),
            (&["--target-fit", "tau=5%", "--shard", "0/2"], "--shard"),
        ],
        "bad.mcap",
    );
    std::fs::write(
        dir.join("bad.toml"),
        "model = \"fractional\"\ntarget_fit = \"alpha=-1\"\n",
    )
    .unwrap();
    assert_refused(
        &dir,
        base,
        &[(&["--config", "bad.toml"], "must be > 0")],
        "bad.mcap",
    );
}
