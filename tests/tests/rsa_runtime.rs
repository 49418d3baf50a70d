//! RSA of dimers through the real runtime, in both conventions: bit-identical results for any
//! worker count, replay of a lattice, the convention in the stored plan, the irreversible limit
//! in the file, and bad input.

mod util;

use util::*;

fn rsa<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        "rsa",
        "--lattice",
        "3000",
        "--lattices",
        "24",
        "--t-max",
        "300",
        "--bins",
        "40",
        "--protocol",
        "const:0",
        "--protocol",
        "const:0.02",
        "--protocol",
        "linear:0.05..0.01@12+100",
        "--seed",
        "99",
        "--quiet",
    ];
    v.extend_from_slice(extra);
    v
}

/// Runs of `convention` with 1, 2 and 3 workers (and unit sizes 1, 5) are bit-identical,
/// replays match, and the late coverage of point 0 (P_des = 0) is the convention's exact jamming
/// coverage within 4 standard errors.
fn bit_identical_and_jammed(convention: &str, jam: f64) {
    let dir = test_dir(&format!("rsa-determinism-{convention}"));
    let with = |extra: &[&'static str]| {
        let mut v = rsa(&["--convention"]);
        v.push(if convention == "text" {
            "text"
        } else {
            "thesis"
        });
        v.extend_from_slice(extra);
        v
    };
    ok(&dir, &with(&["--workers", "1", "--out", "w1.mcap"]));
    let reference = points(&dir, "w1.mcap");
    // 3 points × (coverage, t_theta)
    assert_eq!(reference.as_array().unwrap().len(), 6);
    for (w, u, f) in [("2", "1", "w2.mcap"), ("3", "5", "w3.mcap")] {
        ok(&dir, &with(&["--workers", w, "--unit-size", u, "--out", f]));
        assert_eq!(
            points(&dir, f),
            reference,
            "{convention}: workers {w}, unit size {u}"
        );
    }
    for (p, r) in [("0", "3"), ("2", "23")] {
        let v: serde_json::Value = serde_json::from_str(&ok(
            &dir,
            &[
                "replay",
                "w2.mcap",
                "--point",
                p,
                "--realization",
                r,
                "--json",
            ],
        ))
        .unwrap();
        assert_eq!(
            v["matches"], true,
            "{convention}: replay of point {p} lattice {r}: {v}"
        );
    }
    // the convention is in the stored plan (inspect shows it)
    let inspect = ok(&dir, &["inspect", "w1.mcap"]);
    assert!(
        inspect.contains(&format!("\"convention\":\"{convention}\"")),
        "{inspect}"
    );
    let c = curves(&reference);
    let (_, mean, sem, _) = &c[0];
    let (m, s) = (*mean.last().unwrap(), *sem.last().unwrap());
    assert!(
        (m - jam).abs() < 4.0 * s,
        "{convention}: jamming coverage {m} ± {s}, exact {jam}"
    );
}

#[test]
fn rsa_results_are_bit_identical_for_any_worker_count_and_replay_matches() {
    // the default convention, thesis: the exact jamming coverage of its ring of 3000 sites,
    // 1 − E_2998/3000 from the gap recursion (t = 300 is far past jamming; the infinite
    // lattice's 2 − √(2πe)·[erf(√2) − erf(1/√2)] differs from it by O(1/L))
    let empty =
        worker::models::rsa::jamming_empty_sites(worker::models::rsa::Convention::Thesis, 2998);
    bit_identical_and_jammed("thesis", 1.0 - empty[2998] / 3000.0);
}

#[test]
fn rsa_text_convention_results_are_bit_identical_and_jam_at_flory_coverage() {
    bit_identical_and_jammed("text", 1.0 - (-2.0f64).exp());
}

#[test]
fn the_default_convention_is_thesis_and_the_two_differ() {
    let dir = test_dir("rsa-conventions");
    let base = [
        "run",
        "rsa",
        "--lattice",
        "1000",
        "--lattices",
        "2",
        "--t-max",
        "20",
        "--bins",
        "5",
        "--protocol",
        "const:0.02",
        "--quiet",
    ];
    let run = |extra: &[&str], out: &str| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        v.extend(["--out", out]);
        ok(&dir, &v);
        points(&dir, out)
    };
    let default = run(&[], "d.mcap");
    assert_eq!(default, run(&["--convention", "thesis"], "thesis.mcap"));
    assert_ne!(default, run(&["--convention", "text"], "text.mcap"));
    // the config file's [rsa] table takes it too
    std::fs::write(
        dir.join("c.toml"),
        "model = \"rsa\"\n[rsa]\nlattice = 1000\nlattices = 2\nt_max = 20\nbins = 5\n\
         protocol = [\"const:0.02\"]\nconvention = \"text\"\n",
    )
    .unwrap();
    ok(
        &dir,
        &["run", "--config", "c.toml", "--quiet", "--out", "file.mcap"],
    );
    assert_eq!(points(&dir, "file.mcap"), points(&dir, "text.mcap"));
}

#[test]
fn bad_rsa_input_is_refused_with_exit_code_2_and_no_file() {
    let dir = test_dir("rsa-bad");
    let cases: &[(&[&str], &str)] = &[
        (&["--protocol", "const:1.5"], "const:1.5"),
        (&["--protocol", "const:-0.1"], "const:-0.1"),
        (&["--protocol", "linear:0.05..0.01"], "linear"),
        (&["--protocol", "step:0.01..0.05/0.007@10"], "step"),
        (&["--protocol", "wobble:3"], "wobble"),
        (&["--lattice", "2"], "lattice"),
        (&["--t-max", "0"], "--t-max"),
        (&["--t-max", "-5"], "--t-max"),
        (&["--lattices", "0"], "--lattices"),
        (&["--convention", "paper"], "convention"),
    ];
    assert_refused(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "1000",
            "--lattices",
            "2",
            "--t-max",
            "10",
            "--out",
            "x.mcap",
        ],
        cases,
        "x.mcap",
    );
}
