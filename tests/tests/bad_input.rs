//! Every bad input gets a message naming the parameter, exit code 2, and no output file.

mod util;

use util::*;

fn assert_refused(case: &str, extra: &[&str], needle: &str) {
    let dir = test_dir(&format!("bad-{case}"));
    // fixtures: an existing output that must survive, and a file where a directory is expected
    std::fs::write(dir.join("existing.mcap"), b"keep me").unwrap();
    std::fs::write(dir.join("not-a-dir"), b"a file").unwrap();
    let mut args = vec![
        "run",
        "fractional",
        "--realizations",
        "10",
        "--t-max",
        "1e3",
        "--quiet",
    ];
    let has_out = extra.contains(&"--out");
    args.extend_from_slice(extra);
    if !has_out {
        args.extend_from_slice(&["--out", "x.mcap"]);
    }
    let out = run(&dir, &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{case}: {args:?} gave {} with\n{stderr}",
        out.status
    );
    assert!(
        stderr.to_lowercase().contains(&needle.to_lowercase()),
        "{case}: message does not mention {needle:?}:\n{stderr}"
    );
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "existing.mcap" && n != "not-a-dir")
        .collect();
    assert!(files.is_empty(), "{case}: files were written: {files:?}");
    assert_eq!(
        std::fs::read(dir.join("existing.mcap")).unwrap(),
        b"keep me",
        "{case}: an existing file was clobbered"
    );
}

#[test]
fn every_bad_input_is_refused_with_exit_code_2_and_no_file() {
    let cases: &[(&str, &[&str], &str)] = &[
        ("gamma-zero", &["--gamma", "0"], "--gamma"),
        ("gamma-negative", &["--gamma", "1,-2"], "--gamma"),
        ("gamma-text", &["--gamma", "fast"], "--gamma"),
        ("gamma-nan", &["--gamma", "nan"], "--gamma"),
        ("objects-zero", &["--objects", "0"], "--objects"),
        ("ratio-one", &["--ratio", "1"], "--ratio"),
        ("ratio-zero", &["--ratio", "0"], "--ratio"),
        ("ratio-big", &["--ratio", "3/2"], "(0, 1)"),
        ("omega-zero", &["--omega", "0"], "--omega"),
        ("omega-negative", &["--omega", "-1e-2"], "--omega"),
        ("omega-inf", &["--omega", "inf"], "--omega"),
        ("tmin-above-tmax", &["--t-min", "1e4"], "--t-min"),
        ("tmax-nan", &["--t-max", "NaN"], "--t-max"),
        ("bins-zero", &["--bins", "0"], "--bins"),
        (
            "realizations-zero",
            &["--realizations", "0"],
            "--realizations",
        ),
        ("estimator", &["--estimator", "mean"], "--estimator"),
        ("stream-three", &["--stream", "3"], "--stream"),
        ("stream-text", &["--stream", "chacha"], "--stream"),
        ("switch-malformed", &["--switch", "3/2-3/7@1e4"], "--switch"),
        ("switch-no-time", &["--switch", "3/2:3/7"], "--switch"),
        ("switch-bad-gamma", &["--switch", "0:3/7@10"], "--switch"),
        ("workers-zero", &["--workers", "0"], "--workers"),
        ("unit-size-zero", &["--unit-size", "0"], "--unit-size"),
        (
            "out-missing-dir",
            &["--out", "no/such/dir/x.mcap"],
            "does not exist",
        ),
        (
            "out-not-a-dir",
            &["--out", "not-a-dir/x.mcap"],
            "does not exist",
        ),
        ("out-exists", &["--out", "existing.mcap"], "--force"),
        // a negative number is the flag's value, refused by the flag's own check
        (
            "realizations-negative",
            &["--realizations", "-1"],
            "--realizations",
        ),
        ("bins-negative", &["--bins", "-5"], "--bins"),
        ("workers-negative", &["--workers", "-2"], "--workers"),
        ("seed-negative", &["--seed", "-1"], "--seed"),
        ("objects-negative", &["--objects", "-100"], "--objects"),
    ];
    for (case, extra, needle) in cases {
        assert_refused(case, extra, needle);
    }
}

#[test]
fn bad_config_files_and_other_subcommands_are_input_errors() {
    let dir = test_dir("bad-config");
    std::fs::write(
        dir.join("typo.toml"),
        "model = \"fractional\"\n[fractional]\ngama = [1]\n",
    )
    .unwrap();
    let out = run(&dir, &["run", "--config", "typo.toml", "--out", "x.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("gama"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(
        dir.join("neg.toml"),
        "model = \"fractional\"\n[fractional]\nomega = -1\n",
    )
    .unwrap();
    let out = run(&dir, &["run", "--config", "neg.toml", "--out", "x.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("omega"));
    let out = run(
        &dir,
        &["run", "--config", "missing.toml", "--out", "x.mcap"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("x.mcap").exists());
    for args in [
        &["ml", "--alpha", "1.5", "--x", "1"][..],
        &["ml", "--alpha", "0.0009", "--x", "1"],
        &["ml", "--alpha", "0.5", "--x", "-1"],
        &["inspect", "nothing.mcap"],
        &["run"],
    ] {
        let out = run(&dir, args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn the_example_config_runs_and_flags_override_it() {
    let dir = test_dir("config");
    let example =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/fractional.toml");
    let out = ok(
        &dir,
        &[
            "run",
            "fractional",
            "--config",
            example.to_str().unwrap(),
            "--realizations",
            "50",
            "--gamma",
            "1",
            "--bins",
            "20",
            "--out",
            "c.mcap",
            "--quiet",
        ],
    );
    assert!(out.contains("c.mcap"), "{out}");
    let v = inspect(&dir, "c.mcap");
    assert_eq!(v["points"].as_array().unwrap().len(), 1);
    assert_eq!(v["points"][0]["n"][0], 50);
    assert_eq!(v["config"]["plan"]["points"][0]["bins"]["count"], 20);
}
