//! What a user reads when something goes wrong, through the real binaries: the messages of
//! issue 19 item 9 (a damaged file, non-run files, `--out FILE`, config mistakes, …) say what
//! happened and what to do, and a full disk (a small tmpfs) says so and keeps the committed
//! units, which `resume` finishes once there is space. (Split from `edges.rs`.)

mod util;

use std::path::Path;
use std::process::Command;
use util::*;

#[test]
fn messages_say_what_happened_and_what_to_do() {
    let dir = test_dir("edge-messages");
    ok(&dir, &with_out(&small_fractional_run(), "f.mcap"));
    let code_and_err = |args: &[&str]| {
        let o = run(&dir, args);
        (o.status.code(), stderr(&o))
    };
    // a byte changed inside a finished file
    let mut bytes = std::fs::read(dir.join("f.mcap")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(dir.join("damaged.mcap"), bytes).unwrap();
    let (code, e) = code_and_err(&["inspect", "damaged.mcap"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("is damaged") && !e.contains("I/O error from writing"),
        "{e}"
    );
    // files that are not runs exit 2 everywhere
    std::fs::write(dir.join("notes.txt"), "not a run\n").unwrap();
    for args in [
        &["inspect", "notes.txt"][..],
        &["fit", "notes.txt"],
        &["replay", "notes.txt", "--point", "0", "--realization", "0"],
        &["resume", "notes.txt"],
        &["report", "notes.txt", "--out", "."],
    ] {
        let (code, e) = code_and_err(args);
        assert_eq!(code, Some(2), "{args:?}: {e}");
        assert!(e.contains("not a granular run file"), "{args:?}: {e}");
    }
    // --out FILE where a directory is wanted
    std::fs::write(
        dir.join("p.csv"),
        "x,y,d\n0,0,1\n2,0,1\n0,2,1\n2,2,1\n1,1,0.5\n",
    )
    .unwrap();
    for args in [
        &["analyze", "p.csv", "--out", "notes.txt"][..],
        &["report", "f.mcap", "--out", "notes.txt"],
    ] {
        let (code, e) = code_and_err(args);
        assert_eq!(code, Some(2), "{args:?}: {e}");
        assert!(e.contains("is a file, not a directory"), "{args:?}: {e}");
    }
    // coordinates beyond what the triangulation handles
    for (scale, name) in [(1e300, "big.csv"), (1e-300, "small.csv")] {
        let rows: String = [
            (0.0, 0.0, 1.0),
            (2.0, 0.0, 1.0),
            (0.0, 2.0, 1.0),
            (2.0, 2.0, 1.0),
        ]
        .iter()
        .map(|(x, y, d)| format!("{:e},{:e},{:e}\n", x * scale, y * scale, d * scale))
        .collect();
        std::fs::write(dir.join(name), format!("x,y,d\n{rows}")).unwrap();
        let (code, e) = code_and_err(&["analyze", name]);
        assert_eq!(code, Some(2), "{name}: {e}");
        assert!(
            e.contains("rescale the packing")
                && !e.contains("TooLarge")
                && !e.contains("same centre"),
            "{name}: {e}"
        );
    }
    // --disks: the help's lower bound is the one enforced
    let (code, e) = code_and_err(&["run", "tapping", "--disks", "20", "--out", "x.mcap"]);
    assert_eq!(code, Some(2), "{e}");
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "21",
            "--taps",
            "1",
            "--replicas",
            "1",
            "--workers",
            "1",
            "--out",
            "d21.mcap",
            "--quiet",
        ],
    );
    // a fixed alpha outside the law's range: the range, not an internal name
    let (code, e) = code_and_err(&["fit", "f.mcap", "--fix", "alpha=0"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("[0.02, 1]") && !e.contains("kww_alpha_max"),
        "{e}"
    );
    let (code, e) = code_and_err(&["fit", "f.mcap", "--law", "kww", "--fix", "alpha=2"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("[0.02, 1.5]") && !e.contains("kww_alpha_max"),
        "{e}"
    );
    // replay --steps beyond the realization's taps
    ok(
        &dir,
        &[
            "run",
            "tapping",
            "--disks",
            "150",
            "--taps",
            "20",
            "--replicas",
            "1",
            "--workers",
            "1",
            "--out",
            "t20.mcap",
            "--quiet",
        ],
    );
    let text = ok(
        &dir,
        &[
            "replay",
            "t20.mcap",
            "--point",
            "0",
            "--realization",
            "0",
            "--steps",
            "999",
        ],
    );
    assert!(
        text.contains("first 20 steps (all the realization has: --steps 999"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&ok(
        &dir,
        &[
            "replay",
            "t20.mcap",
            "--point",
            "0",
            "--realization",
            "0",
            "--steps",
            "999",
            "--json",
        ],
    ))
    .unwrap();
    assert_eq!(
        (v["steps"].as_u64(), v["steps_requested"].as_u64()),
        (Some(20), Some(999))
    );
    // logs to a pipe carry no colours
    let o = run(
        &dir,
        &[
            "-v",
            "run",
            "tapping",
            "--disks",
            "30",
            "--taps",
            "1",
            "--replicas",
            "1",
            "--out",
            "log.mcap",
            "--quiet",
        ],
    );
    assert!(
        o.status.success() && stderr(&o).contains("INFO"),
        "{}",
        stderr(&o)
    );
    assert!(
        !stderr(&o).contains('\u{1b}'),
        "ANSI escapes in a log to a pipe: {}",
        stderr(&o)
    );
    // model flags after --config: where they go
    std::fs::write(
        dir.join("t.toml"),
        "model = \"tapping\"\n[tapping]\ntaps = 2\nreplicas = 1\n",
    )
    .unwrap();
    let (code, e) = code_and_err(&["run", "--config", "t.toml", "--disks", "30"]);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("--disks is a flag of `granular run tapping`")
            && e.contains("granular run tapping --config FILE.toml --disks"),
        "{e}"
    );
    ok(
        &dir,
        &[
            "run", "tapping", "--config", "t.toml", "--disks", "30", "--out", "c.mcap", "--quiet",
        ],
    );
    let v = inspect(&dir, "c.mcap");
    let model = &v["config"]["plan"]["points"][0]["model"]["tapping"];
    assert_eq!(
        (model["disks"]["disks"].as_u64(), model["taps"].as_u64()),
        (Some(30), Some(2))
    );
}

/// A tmpfs mounted for one test, unmounted when dropped.
struct Tmpfs(std::path::PathBuf);

impl Tmpfs {
    /// Mounts a tmpfs of `size` (e.g. `400k`) at `at`, or says why it cannot.
    fn mount(at: &Path, size: &str) -> Result<Self, String> {
        std::fs::create_dir_all(at).unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if o.status.success() {
            Ok(Self(at.to_owned()))
        } else {
            Err(String::from_utf8_lossy(&o.stderr).trim().to_string())
        }
    }

    fn resize(&self, size: &str) {
        let o = Command::new("mount")
            .args(["-o", &format!("remount,size={size}")])
            .arg(&self.0)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_says_so_and_resume_finishes_the_run_once_there_is_space() {
    let dir = test_dir("edge-full-disk");
    let disk = match Tmpfs::mount(&dir.join("disk"), "400k") {
        Ok(d) => d,
        Err(why) => {
            eprintln!("skipped: cannot mount a small tmpfs here ({why}); the test needs root");
            return;
        }
    };
    let mut args = small_fractional_run();
    args.push("--traces"); // about 1 MB: more than the disk holds
    ok(&dir, &with_out(&args, "whole.mcap"));
    let o = run(&dir, &with_out(&args, "disk/run.mcap"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("No space left on device")
            && e.contains("free space")
            && e.contains("`granular resume disk/run.mcap` continues the run")
            && !e.contains("I/O error from writing"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    disk.resize("8m");
    ok(&dir, &["resume", "disk/run.mcap", "--quiet"]);
    let v = inspect(&dir, "disk/run.mcap");
    assert_eq!(v["complete"], true);
    assert_eq!(v["points"], points(&dir, "whole.mcap"));
    assert_eq!(
        digests(&dir.join("disk/run.mcap")),
        digests(&dir.join("whole.mcap"))
    );
}
