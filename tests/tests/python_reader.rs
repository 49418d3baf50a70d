//! `scripts/read_run.py` (the official `mcap` Python package) reads a fresh run to the same
//! numbers as `granular inspect --json`. The interpreter is `$GRANULAR_PYTHON`, else the
//! workspace's `.venv/bin/python3` (both set up by `scripts/ci/check.sh`), else `python3`.

mod util;

use std::path::PathBuf;
use std::process::Command;
use util::*;

/// The Python that has the `mcap` package.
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
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/read_run.py");
    let python = python();
    let out = Command::new(&python)
        .arg(&script)
        .arg(dir.join("py.mcap"))
        .arg("--json")
        .output()
        .unwrap_or_else(|e| panic!("{} does not run: {e}", python.display()));
    assert!(
        out.status.success(),
        "read_run.py under {} failed (run scripts/ci/check.sh to set up .venv with mcap):\n{}",
        python.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let py: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("read_run.py --json is JSON");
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
