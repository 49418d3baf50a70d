//! Helpers for end-to-end tests: locate the real binaries, run them in a per-test directory.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The small fractional run of the runtime tests: two points (γ = 2/3, 3/2), 40 bins up to
/// t = 10⁶, 3000 realizations each. A test adds its unit size, seed, workers, output and so on
/// ([`small_fractional`]; a flag given twice is refused).
pub const SMALL_FRACTIONAL: [&str; 10] = [
    "run",
    "fractional",
    "--gamma",
    "2/3,3/2",
    "--bins",
    "40",
    "--t-max",
    "1e6",
    "--realizations",
    "3000",
];

/// [`SMALL_FRACTIONAL`] followed by `extra`.
pub fn small_fractional<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    SMALL_FRACTIONAL
        .iter()
        .copied()
        .chain(extra.iter().copied())
        .collect()
}

/// [`SMALL_FRACTIONAL`] in 120 units of 25 on 2 workers, seed 17, quiet.
pub fn small_fractional_run() -> Vec<&'static str> {
    small_fractional(&[
        "--unit-size",
        "25",
        "--seed",
        "17",
        "--workers",
        "2",
        "--quiet",
    ])
}

/// The directory holding the built binaries (the profile directory of this test executable).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>")
        .to_path_buf();
    for b in ["granular", "granular-worker"] {
        assert!(
            dir.join(b).exists(),
            "{} is missing: build the binaries first (`cargo build --release --workspace --bins`)",
            dir.join(b).display()
        );
    }
    dir
}

/// The `granular` binary.
pub fn granular() -> PathBuf {
    bin_dir().join("granular")
}

/// A fresh directory for one test.
pub fn test_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granular-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `granular ARGS` in `dir`.
pub fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(granular())
        .args(args)
        .current_dir(dir)
        .output()
        .expect("granular runs")
}

/// Runs and asserts success, returning stdout.
pub fn ok(dir: &Path, args: &[&str]) -> String {
    let out = run(dir, args);
    assert!(
        out.status.success(),
        "granular {args:?} failed ({}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `granular inspect FILE --json`, parsed.
pub fn inspect(dir: &Path, file: &str) -> serde_json::Value {
    serde_json::from_str(&ok(dir, &["inspect", file, "--json"])).expect("inspect --json is JSON")
}

/// The ensemble part of `inspect --json` (points), for bit-for-bit comparisons.
pub fn points(dir: &Path, file: &str) -> serde_json::Value {
    inspect(dir, file)["points"].clone()
}

/// Per point index: (axis, mean, sem, n) arrays.
pub fn curves(v: &serde_json::Value) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<u64>)> {
    let f = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect()
    };
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                f(&p["axis"]),
                f(&p["mean"]),
                f(&p["sem"]),
                p["n"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| n.as_u64().unwrap())
                    .collect(),
            )
        })
        .collect()
}

/// Child processes of `pid` (from /proc).
pub fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir("/proc") {
        for e in rd.flatten() {
            let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            if let Some((ppid, _)) = stat(p)
                && ppid == pid
            {
                out.push(p);
            }
        }
    }
    out
}

/// (parent pid, state) of a process, None if gone.
pub fn stat(pid: u32) -> Option<(u32, char)> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let mut it = rest.split_whitespace();
    let state = it.next()?.chars().next()?;
    let ppid = it.next()?.parse().ok()?;
    Some((ppid, state))
}

/// Whether a process is alive (exists and is not a zombie).
pub fn alive(pid: u32) -> bool {
    matches!(stat(pid), Some((_, s)) if s != 'Z' && s != 'X')
}

/// Sends SIGKILL.
pub fn kill9(pid: u32) {
    let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
}

/// Starts `granular ARGS` in `dir` in the background, output captured.
pub fn spawn(dir: &Path, args: &[&str]) -> std::process::Child {
    Command::new(granular())
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("granular starts")
}

/// Waits (up to `timeout`) until `pid` has `n` child processes; returns those found.
pub fn wait_for_children(pid: u32, n: usize, timeout: std::time::Duration) -> Vec<u32> {
    let start = std::time::Instant::now();
    loop {
        let kids = children(pid);
        if kids.len() >= n || start.elapsed() > timeout {
            return kids;
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
}

/// Runs `granular BASE CASE` for every case and asserts each is refused: exit code 2, a
/// message on stderr containing the case's needle, and no `out` file written.
pub fn assert_refused(dir: &Path, base: &[&str], cases: &[(&[&str], &str)], out: &str) {
    for (extra, needle) in cases {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let o = run(dir, &args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{extra:?}: {}\n{stderr}",
            o.status
        );
        assert!(
            stderr.contains(needle),
            "{extra:?}: message lacks {needle:?}: {stderr}"
        );
        assert!(!dir.join(out).exists(), "{extra:?} wrote a file");
    }
}

/// Per (point, realization): the digest committed in a run file (panics on a realization
/// committed twice).
pub fn digests(path: &Path) -> std::collections::BTreeMap<(u32, u64), u64> {
    let f = coordinator::runfile::reader::read_run(path).unwrap();
    let mut m = std::collections::BTreeMap::new();
    for u in &f.units {
        for (k, d) in u.digests.iter().enumerate() {
            assert!(
                m.insert((u.point, u.first_realization + k as u64), *d)
                    .is_none(),
                "{}: a realization committed twice",
                path.display()
            );
        }
    }
    m
}

/// Units committed in a (possibly growing) file, 0 if it cannot be read yet.
pub fn committed(path: &Path) -> usize {
    coordinator::runfile::reader::read_run(path).map_or(0, |f| f.units.len())
}

/// Checkpoints in a (possibly growing) file, 0 if it cannot be read yet.
pub fn checkpoints(path: &Path) -> usize {
    coordinator::runfile::reader::read_run(path).map_or(0, |f| f.checkpoints.len())
}

/// Starts `granular ARGS` in `dir` in the background, output discarded.
pub fn start(dir: &Path, args: &[&str]) -> std::process::Child {
    Command::new(granular())
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("granular starts")
}

/// SIGKILLs a child and reaps it.
pub fn sigkill(mut child: std::process::Child) {
    child.kill().unwrap();
    child.wait().unwrap();
}

/// Starts `args --out file`, kills the coordinator with SIGKILL once `after_units` units are
/// committed (0: 150 ms after the start), and returns the units committed at the kill, or None
/// if the run finished first.
pub fn kill_at(dir: &Path, args: &[&str], file: &str, after_units: usize) -> Option<usize> {
    let mut child = start(dir, &[args, &["--out", file]].concat());
    let path = dir.join(file);
    let started = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return None;
        }
        let ready = if after_units == 0 {
            started.elapsed() > Duration::from_millis(150)
        } else {
            committed(&path) >= after_units
        };
        if ready {
            sigkill(child);
            return Some(committed(&path));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The headless Chromium on PATH (`chromium-headless-shell`, `chromium`, `chromium-browser`).
pub fn browser() -> Option<PathBuf> {
    for b in ["chromium-headless-shell", "chromium", "chromium-browser"] {
        for d in std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()) {
            if d.join(b).is_file() {
                return Some(d.join(b));
            }
        }
    }
    None
}

/// Opens a copy of `index.html` with a probe script in headless Chromium; the probe waits for
/// the page's images and for every linked SVG loaded as an image, and writes the counts into
/// the DOM, which Chromium dumps.
pub fn check_in_browser(dir: &Path, n_png: usize, n_svg: usize) {
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    check_page_in_browser(dir, &index, n_png, n_svg);
}

/// [`check_in_browser`] of the page `index` (HTML text) placed in `dir`.
pub fn check_page_in_browser(dir: &Path, index: &str, n_png: usize, n_svg: usize) {
    let Some(chrome) = browser() else {
        if std::env::var_os("GRANULAR_SKIP_BROWSER").is_some() {
            eprintln!("no headless Chromium: browser check skipped (GRANULAR_SKIP_BROWSER)");
            return;
        }
        panic!(
            "no headless Chromium (apt-get install chromium-headless-shell); set \
             GRANULAR_SKIP_BROWSER=1 to skip this check"
        );
    };
    let probe = r#"<script>
window.addEventListener('load', async () => {
  const ok = i => i.complete && i.naturalWidth > 0;
  const imgs = [...document.images];
  const svgs = [...document.querySelectorAll('a[href$=".svg"]')].map(a => a.getAttribute('href'));
  const loaded = await Promise.all(svgs.map(s => new Promise(r => {
    const i = new Image(); i.onload = () => r(i.naturalWidth > 0 ? '' : s); i.onerror = () => r(s); i.src = s; })));
  const d = document.createElement('pre'); d.id = 'probe';
  d.textContent = 'png ' + imgs.filter(ok).length + '/' + imgs.length + ' svg ' +
    loaded.filter(x => x === '').length + '/' + svgs.length + ' bad [' +
    imgs.filter(i => !ok(i)).map(i => i.getAttribute('src')).concat(loaded.filter(x => x)).join(',') + ']';
  document.body.appendChild(d);
});
</script>
</body>"#;
    std::fs::write(dir.join("probe.html"), index.replace("</body>", probe)).unwrap();
    let out = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--allow-file-access-from-files",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("file://{}", dir.join("probe.html").display()))
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let line = dom
        .split("<pre id=\"probe\">")
        .nth(1)
        .and_then(|s| s.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!(
                "the probe did not run ({}): {}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            )
        });
    assert_eq!(
        line,
        format!("png {n_png}/{n_png} svg {n_svg}/{n_svg} bad []"),
        "images that did not load in the browser"
    );
    std::fs::remove_file(dir.join("probe.html")).unwrap();
}

/// `args` followed by `--out out`.
pub fn with_out<'a>(args: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut v = args.to_vec();
    v.extend(["--out", out]);
    v
}

/// A process's standard error, as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
