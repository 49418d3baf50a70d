//! `granular report` end to end: the report of a small run of each model builds; every figure
//! file decodes (PNG: signature and a full decode with tiny-skia, not blank; SVG: parsed as XML
//! by Python's standard library); the index page is opened in a real headless Chromium and
//! every image on it (the PNGs it shows and the SVGs it links) loads; the fractional report's
//! data agree with the exact law it draws; bad input exits 2 and writes nothing.
//!
//! The browser is `chromium-headless-shell` or `chromium` (Debian packages; `.ci/run` installs
//! the first). Without one the browser test fails, unless `GRANULAR_SKIP_BROWSER=1` is set.

mod util;

use std::path::Path;
use std::process::Command;
use util::*;

/// Files named in `index.html`: (PNG sources of `<img>`, SVG targets of links).
fn linked(index: &str) -> (Vec<String>, Vec<String>) {
    let grab = |attr: &str, ext: &str| -> Vec<String> {
        index
            .split(attr)
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .filter(|s| s.ends_with(ext))
            .map(str::to_string)
            .collect()
    };
    (grab("src=\"", ".png"), grab("href=\"", ".svg"))
}

fn check_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} has no PNG signature",
        path.display()
    );
    let pix = tiny_skia::Pixmap::decode_png(&bytes)
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    assert!(
        pix.width() >= 400 && pix.height() >= 100,
        "{}",
        path.display()
    );
    let ink = pix
        .pixels()
        .iter()
        .filter(|p| p.red() < 200 || p.green() < 200 || p.blue() < 200)
        .count();
    assert!(
        ink > 1000,
        "{} is nearly blank ({ink} dark pixels)",
        path.display()
    );
}

fn check_svgs(dir: &Path, svgs: &[String]) {
    let out = Command::new("python3")
        .arg("-c")
        .arg(
            "import sys, xml.etree.ElementTree as E\n\
             for f in sys.argv[1:]:\n    r = E.parse(f).getroot()\n    \
             assert r.tag.endswith('svg'), f\n    assert len(list(r.iter())) > 3, f\n\
             print(len(sys.argv) - 1)",
        )
        .args(svgs)
        .current_dir(dir)
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "an SVG does not parse: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Reports `run` into `dir/report` and checks every file; returns the index page.
fn report_and_check(dir: &Path, run: &str, expect: &[&str]) -> String {
    std::fs::create_dir(dir.join("report")).unwrap();
    let out = ok(dir, &["report", run, "--out", "report"]);
    assert!(out.contains("index.html"), "{out}");
    let rep = dir.join("report");
    let index = std::fs::read_to_string(rep.join("index.html")).unwrap();
    let (pngs, svgs) = linked(&index);
    for e in expect {
        assert!(
            pngs.contains(&format!("{e}.png")) && svgs.contains(&format!("{e}.svg")),
            "the report lacks {e}: {pngs:?}"
        );
    }
    assert_eq!(pngs.len(), svgs.len());
    // Exactly the linked files and the index are written.
    let mut files: Vec<String> = std::fs::read_dir(&rep)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut want: Vec<String> = pngs.iter().chain(&svgs).cloned().collect();
    want.push("index.html".into());
    want.sort();
    assert_eq!(files, want);
    for p in &pngs {
        check_png(&rep.join(p));
    }
    check_svgs(&rep, &svgs);
    check_in_browser(&rep, pngs.len(), svgs.len());
    index
}

/// The number in the table cell after `row` (its first number).
fn cell_number(index: &str, row: &str) -> f64 {
    let after = index
        .split(row)
        .nth(1)
        .unwrap_or_else(|| panic!("no row {row}"));
    let cell = after.split("<td>").nth(1).unwrap();
    cell.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+'))
        .find(|s| !s.is_empty() && s.parse::<f64>().is_ok())
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn fractional_report_builds_loads_and_matches_the_exact_law() {
    let dir = test_dir("report-fractional");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "3/7,1",
            "--realizations",
            "400",
            "--bins",
            "40",
            "--t-max",
            "1e6",
            "--switch",
            "3/2:3/7@1e3",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "f.mcap",
        ],
    );
    let index = report_and_check(
        &dir,
        "f.mcap",
        &["fractional_rho_t_point", "fractional_memory"],
    );
    // The point estimator's mean is the exact law drawn beside it: over 40 bins the largest
    // |z| stays below 4.5 (a wrong law, e.g. τ_r off by 10 %, gives tens).
    for g in ["3/7", "1"] {
        let z = cell_number(
            &index,
            &format!("largest |z| against the exact law, γ = {g}<"),
        );
        assert!(z < 4.5, "γ = {g}: largest |z| = {z}");
    }
    // The ML fit's α is the exact order γ/(1+γ) = 1/2 within 5 standard errors.
    let a = cell_number(&index, "α of the ML fit, γ = 1<");
    assert!((a - 0.5).abs() < 0.1, "α = {a}");
    assert!(index.contains("exact γ/(1+γ) = 0.5000; thesis: α = 0.5 at γ = 1"));
}

#[test]
fn fractional_thesis_estimator_report_shows_its_bias() {
    let dir = test_dir("report-thesis-estimator");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "1",
            "--realizations",
            "400",
            "--bins",
            "40",
            "--t-max",
            "1e6",
            "--estimator",
            "thesis",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "f.mcap",
        ],
    );
    let index = report_and_check(
        &dir,
        "f.mcap",
        &["fractional_rho_t_thesis", "fractional_estimators"],
    );
    assert!(index.contains("mean z of the thesis estimator, γ = 1"));
}

#[test]
fn rsa_report_builds_and_loads() {
    let dir = test_dir("report-rsa");
    ok(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "2000",
            "--lattices",
            "4",
            "--t-max",
            "1000",
            "--protocol",
            "const:0.005",
            "--protocol",
            "const:0.01",
            "--protocol",
            "const:0.02",
            "--protocol",
            "linear:0.05..0.01@12+100",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "r.mcap",
        ],
    );
    let index = report_and_check(
        &dir,
        "r.mcap",
        &[
            "rsa_theta_t",
            "rsa_t_theta_vs_p",
            "rsa_p_min",
            "rsa_time_ratio",
        ],
    );
    // The default convention's numbers beside the thesis's, each labelled.
    assert!(index.contains("table 9.2.1: 0.9561 (z = "), "{index}");
    assert!(index.contains("exact 0.876681; thesis 0.8766"), "{index}");
}

#[test]
fn rsa_runs_of_both_conventions_pool_into_one_report() {
    let dir = test_dir("report-rsa-pooled");
    let sweep = |convention: &str, t_max: &str, protocols: &[&str], out: &str| {
        let mut args = vec![
            "run",
            "rsa",
            "--convention",
            convention,
            "--lattice",
            "2000",
            "--lattices",
            "4",
            "--t-max",
            t_max,
            "--t-min",
            "0.1",
            "--workers",
            "2",
            "--quiet",
            "--out",
            out,
        ];
        for p in protocols {
            args.extend(["--protocol", p]);
        }
        ok(&dir, &args);
    };
    sweep(
        "thesis",
        "1000",
        &["const:0", "const:0.01", "const:0.03"],
        "a.mcap",
    );
    sweep(
        "thesis",
        "100",
        &["const:0.05", "const:0.1", "const:0.2"],
        "b.mcap",
    );
    sweep(
        "text",
        "1000",
        &["const:0", "const:0.01", "const:0.03"],
        "c.mcap",
    );
    std::fs::create_dir(dir.join("report")).unwrap();
    let out = ok(
        &dir,
        &["report", "a.mcap", "b.mcap", "c.mcap", "--out", "report"],
    );
    assert!(out.contains("index.html"), "{out}");
    let index = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    for stem in [
        "rsa_theta_t.png",
        "rsa_theta_t_text.png",
        "rsa_conventions.png",
    ] {
        assert!(index.contains(stem), "the pooled report lacks {stem}");
    }
    // both conventions' jamming coverages, the thesis's table row at P_des = 0.01 against the
    // thesis convention and the text convention's exact θ_eq beside it
    assert!(index.contains("thesis convention: exact 0.876681; text convention: exact 0.864665"));
    assert!(index.contains("table 9.2.1: 0.9694"), "{index}");
    assert!(index.contains("exact θ_eq 0.9295"), "{index}");
    // every run file is named in the provenance
    for f in ["a.mcap", "b.mcap", "c.mcap"] {
        assert!(index.contains(f), "{f} is not named");
    }
    // a run of another model is not pooled: exit 2, nothing written
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--realizations",
            "20",
            "--quiet",
            "--out",
            "f.mcap",
        ],
    );
    std::fs::create_dir(dir.join("mixed")).unwrap();
    let o = run(&dir, &["report", "a.mcap", "f.mcap", "--out", "mixed"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("f.mcap: a fractional run among rsa runs"), "{e}");
    assert_eq!(std::fs::read_dir(dir.join("mixed")).unwrap().count(), 0);
    // runs of a model whose figures are per run are not pooled either
    let o = run(&dir, &["report", "f.mcap", "f.mcap", "--out", "mixed"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("fractional runs are not pooled") && e.contains("rsa runs are"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(dir.join("mixed")).unwrap().count(), 0);
}

#[test]
fn tapping_report_builds_and_loads() {
    let dir = test_dir("report-tapping");
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "100",
            "--taps",
            "20",
            "--replicas",
            "2",
            "--xi",
            "1,3",
            "--switch",
            "3:1@10",
            "--snapshot-every",
            "5",
            "--workers",
            "2",
            "--quiet",
            "--out",
            "t.mcap",
        ],
    );
    let index = report_and_check(
        &dir,
        "t.mcap",
        &[
            "tapping_density",
            "tapping_coordination",
            "tapping_connectivity",
            "tapping_tessellation",
            "tapping_shape_factor",
            "tapping_free_volume",
            "tapping_memory",
        ],
    );
    assert!(index.contains("thesis table 4.2, type A: τ_r = 26, α = 0.9"));
    // P(ζ) and P(v) at every stored tap: 0, 5, 10, 15, 20.
    for tap in [0, 5, 10, 15, 20] {
        assert!(
            index.contains(&format!("tap {tap} (point 0, 2 replicas pooled)")),
            "tap {tap}"
        );
    }
}

#[test]
fn bad_input_is_refused_with_exit_2_and_nothing_written() {
    let dir = test_dir("report-bad");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "1",
            "--realizations",
            "20",
            "--bins",
            "10",
            "--t-max",
            "1e4",
            "--quiet",
            "--out",
            "f.mcap",
        ],
    );
    std::fs::write(dir.join("not-a-run.mcap"), "x,y,d\n1,2,3\n").unwrap();
    std::fs::create_dir(dir.join("out")).unwrap();
    let refused = |args: &[&str], needle: &str| {
        let o = run(&dir, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    refused(
        &["report", "missing.mcap", "--out", "out"],
        "missing.mcap: no such file",
    );
    refused(
        &["report", "not-a-run.mcap", "--out", "out"],
        "not a granular run file",
    );
    // a missing --out directory is created for a good run, and not for a bad one
    refused(
        &["report", "missing.mcap", "--out", "nowhere"],
        "missing.mcap: no such file",
    );
    assert!(
        !dir.join("nowhere").exists(),
        "a refused report created its directory"
    );
    refused(
        &["report", "f.mcap", "--out", "f.mcap"],
        "is a file, not a directory",
    );
    refused(&["report", "f.mcap"], "--out");
    assert_eq!(
        std::fs::read_dir(dir.join("out")).unwrap().count(),
        0,
        "nothing written"
    );
    // An existing file is kept without --force, replaced with it.
    std::fs::write(dir.join("out/index.html"), "keep").unwrap();
    refused(
        &["report", "f.mcap", "--out", "out"],
        "index.html exists (use --force",
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("out/index.html")).unwrap(),
        "keep"
    );
    assert_eq!(std::fs::read_dir(dir.join("out")).unwrap().count(), 1);
    ok(&dir, &["report", "f.mcap", "--out", "out", "--force"]);
    assert!(
        std::fs::read_to_string(dir.join("out/index.html"))
            .unwrap()
            .contains("<html")
    );
    // --out into a directory that does not exist yet: created, parents too
    ok(&dir, &["report", "f.mcap", "--out", "new/sub"]);
    assert!(dir.join("new/sub/index.html").is_file());
}
