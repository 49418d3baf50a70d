//! The Python package of the repository (`python/granular`, over the official `mcap` package),
//! as `python -m granular RUN --json`, reads a fresh run to the same numbers as
//! `granular inspect --json`. The package is taken from the checkout (`PYTHONPATH=python`). The interpreter is `$GRANULAR_PYTHON`, else the
//! workspace's `.venv/bin/python3` (both set up by `scripts/ci/check.sh`), else `python3`.

mod util;

use std::path::PathBuf;
use std::process::Command;
use util::*;

/// The Python that has the `mcap`, `numpy` and `pandas` packages.
fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("GRANULAR_PYTHON") {
        return p.into();
    }
    let venv = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python3");
    if venv.exists() {
        return venv;
    }
    "python3".into()
}

#[test]
fn python_reader_agrees_with_inspect_bit_for_bit() {
    let dir = test_dir("python");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "3/7,3/2",
            "--realizations",
            "300",
            "--bins",
            "40",
            "--estimator",
            "thesis",
            "--t-max",
            "1e5",
            "--out",
            "py.mcap",
            "--quiet",
        ],
    );
    let package = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../python");
    let python = python();
    let out = Command::new(&python)
        .env("PYTHONPATH", &package)
        .args(["-m", "granular"])
        .arg(dir.join("py.mcap"))
        .arg("--json")
        .output()
        .unwrap_or_else(|e| panic!("{} does not run: {e}", python.display()));
    assert!(
        out.status.success(),
        "python -m granular under {} failed (run scripts/ci/check.sh to set up .venv with mcap, numpy, pandas):\n{}",
        python.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let py: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("python -m granular --json is JSON");
    let rust = inspect(&dir, "py.mcap");
    assert_eq!(
        py["points"], rust["points"],
        "the Python reader and inspect disagree"
    );
    assert_eq!(py["config"], rust["config"]);
    let c = curves(&py["points"]);
    assert_eq!(c.len(), 2);
    assert!(
        c.iter()
            .all(|(t, m, _, n)| t.len() == 40 && m.iter().all(|x| x.is_finite()) && n[0] == 300)
    );
}
