//! RSA of dimers through the real runtime: bit-identical results for any worker count, replay
//! of a lattice, the irreversible limit in the file, and bad input.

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

#[test]
fn rsa_results_are_bit_identical_for_any_worker_count_and_replay_matches() {
    let dir = test_dir("rsa-determinism");
    ok(&dir, &rsa(&["--workers", "1", "--out", "w1.mcap"]));
    let reference = points(&dir, "w1.mcap");
    // 3 points × (coverage, t_theta)
    assert_eq!(reference.as_array().unwrap().len(), 6);
    for (w, u, f) in [("2", "1", "w2.mcap"), ("3", "5", "w3.mcap")] {
        ok(&dir, &rsa(&["--workers", w, "--unit-size", u, "--out", f]));
        assert_eq!(points(&dir, f), reference, "workers {w}, unit size {u}");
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
        assert_eq!(v["matches"], true, "replay of point {p} lattice {r}: {v}");
    }
    // irreversible limit: the late coverage of point 0 (the default, `thesis` convention) is
    // the exact jamming coverage of its ring of 3000 sites, 1 − E_2998/3000 from the gap
    // recursion, within 4 standard errors (t = 300 is far past jamming)
    let c = curves(&reference);
    let (_, mean, sem, _) = &c[0];
    let (m, s) = (*mean.last().unwrap(), *sem.last().unwrap());
    let empty =
        worker::models::rsa::jamming_empty_sites(worker::models::rsa::Convention::Thesis, 2998);
    let jam = 1.0 - empty[2998] / 3000.0;
    assert!(
        (m - jam).abs() < 4.0 * s,
        "jamming coverage {m} ± {s}, exact {jam}"
    );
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
