//! The runtime at workstation scale, through the real binaries: 64 workers oversubscribed on
//! whatever cores CI has; the coordinator's peak memory; orphans of a killed coordinator; the
//! start-up clean-up of iceoryx2 nodes left by crashed processes; the `--workers` limits.
//!
//! Each test gets its own iceoryx2 directory (`GRANULAR_IPC_ROOT`), so the node counts it
//! checks are its own; the tests run one at a time (they measure time and memory).

mod util;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use util::*;

static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A `granular` command in `dir` whose iceoryx2 files live under `dir/ipc`.
fn command(dir: &Path, args: &[&str]) -> Command {
    command_in(dir, "ipc", args)
}

/// A `granular` command in `dir` whose iceoryx2 files live under `dir/ipc_dir`.
fn command_in(dir: &Path, ipc_dir: &str, args: &[&str]) -> Command {
    let mut c = Command::new(granular());
    c.args(args)
        .current_dir(dir)
        .env("GRANULAR_IPC_ROOT", dir.join(ipc_dir));
    c
}

fn run_ok(dir: &Path, args: &[&str]) -> Output {
    run_ok_in(dir, "ipc", args)
}

fn run_ok_in(dir: &Path, ipc_dir: &str, args: &[&str]) -> Output {
    let out = command_in(dir, ipc_dir, args)
        .output()
        .expect("granular runs");
    assert!(
        out.status.success(),
        "granular {args:?} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A field of the run's `timing` metadata, as a number.
fn timing(dir: &Path, file: &str, key: &str) -> f64 {
    let v = inspect(dir, file);
    v["metadata"]["timing"][key]
        .as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("timing.{key} missing in {}", v["metadata"]))
}

/// Node ids with files in the iceoryx2 node directory (details directories, monitor files).
fn node_entries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir.join("ipc/nodes"))
        .map(|rd| rd.flatten().map(|e| e.path()).collect())
        .unwrap_or_default()
}

fn wait_until_gone(pids: &[u32], timeout: Duration) -> Duration {
    let start = Instant::now();
    while pids.iter().any(|&p| alive(p)) && start.elapsed() < timeout {
        std::thread::sleep(Duration::from_millis(20));
    }
    start.elapsed()
}

/// The coordinator's memory is linear in the worker count with a small constant: the bound is
/// 16 MB (binary, MCAP writer, ensemble accumulators: ~11 MB measured at W = 1) plus 0.75 MB
/// per worker (at most 2 leases × 16 batch accumulators × 500 bins × 40 B = 0.64 MB, and the
/// pages of the worker's sample queue). Before the fix this run peaked at 0.27–2 GB (a lease
/// per unit whose samples were still queued, each staging 17 full accumulators).
const WORKERS: u32 = 64;
const PEAK_RSS_BOUND_KB: f64 = 16.0 * 1024.0 + WORKERS as f64 * 768.0;

#[test]
fn sixty_four_workers_stay_within_the_memory_bound_and_die_with_their_coordinator() {
    let _serial = serial();
    let dir = test_dir("scale-memory");
    let w = WORKERS.to_string();
    // the measurement: 4 points × 2000 fractional realizations, units of 1
    run_ok(
        &dir,
        &[
            "run",
            "fractional",
            "--realizations",
            "2000",
            "--workers",
            &w,
            "--out",
            "mem.mcap",
            "--quiet",
        ],
    );
    let v = inspect(&dir, "mem.mcap");
    assert_eq!(v["complete"], true);
    for p in v["points"].as_array().unwrap() {
        assert!(p["n"].as_array().unwrap().iter().all(|n| n == 2000));
    }
    assert_eq!(timing(&dir, "mem.mcap", "workers"), f64::from(WORKERS));
    let peak = timing(&dir, "mem.mcap", "coordinator_peak_rss_kb");
    assert!(
        peak < PEAK_RSS_BOUND_KB,
        "coordinator peak RSS {peak} kB with {WORKERS} workers exceeds {PEAK_RSS_BOUND_KB} kB"
    );

    // Long realizations (an RSA lattice of 10^5 sites to t = 10^5 takes seconds alone, minutes
    // with 64 workers sharing the cores): the workers are inside the model kernel, where the
    // transport never looks at the coordinator, when it is killed.
    let mut child = command(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "100000",
            "--lattices",
            &w,
            "--t-max",
            "1e5",
            "--workers",
            &w,
            "--out",
            "orphans.mcap",
            "--quiet",
        ],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("granular starts");
    let workers = wait_for_children(child.id(), WORKERS as usize, Duration::from_secs(60));
    assert_eq!(workers.len(), WORKERS as usize, "workers did not all start");
    std::thread::sleep(Duration::from_secs(2));
    kill9(child.id());
    let _ = child.wait();
    let took = wait_until_gone(&workers, Duration::from_secs(30));
    let survivors: Vec<u32> = workers.iter().copied().filter(|&p| alive(p)).collect();
    for &p in &survivors {
        kill9(p);
    }
    assert!(
        survivors.is_empty() && took < Duration::from_secs(3),
        "{} of {WORKERS} workers outlived their killed coordinator by {took:?}",
        survivors.len()
    );
    // the next run removes the nodes (and shared memory) of the killed coordinator and its
    // workers
    std::thread::sleep(Duration::from_millis(200));
    run_ok(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "100",
            "--lattices",
            "1",
            "--t-max",
            "10",
            "--out",
            "next.mcap",
            "--quiet",
        ],
    );
    let left = node_entries(&dir);
    assert!(left.is_empty(), "{} node entries survived", left.len());
}

/// Kills a 64-worker run while its workers start (and a few of them while they create their
/// iceoryx2 node), three times; the nodes they leave behind — dead ones, and ones that died
/// before their monitor existed, which iceoryx2 itself never lists — must be gone after the
/// next run, and neither that run's start nor later runs may be slower than on a clean machine.
#[test]
fn workers_killed_during_start_up_do_not_slow_later_runs() {
    let _serial = serial();
    let dir = test_dir("scale-stale");
    let small = [
        "run",
        "fractional",
        "--gamma",
        "1",
        "--realizations",
        "40",
        "--bins",
        "50",
        "--workers",
        "2",
        "--out",
        "small.mcap",
        "--force",
        "--quiet",
    ];
    // (startup of the run loop, whole process wall) of the small run, with the iceoryx2
    // directory `ipc` (the one the crashes will litter) or `clean` (never littered)
    let measure = |ipc_dir: &str| {
        let start = Instant::now();
        run_ok_in(&dir, ipc_dir, &small);
        let wall = start.elapsed().as_secs_f64();
        (timing(&dir, "small.mcap", "startup_s"), wall)
    };
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let clean: Vec<(f64, f64)> = (0..3).map(|_| measure("clean")).collect();
    let clean_startup = min(&clean.iter().map(|c| c.0).collect::<Vec<_>>());
    measure("ipc");
    assert!(node_entries(&dir).is_empty(), "a clean run leaves nothing");

    let w = WORKERS.to_string();
    for delay_ms in [0u64, 150, 400] {
        crash_run(&dir, "2000", &w, 8, || {
            std::thread::sleep(Duration::from_millis(delay_ms))
        });
    }
    let stale = node_entries(&dir);
    assert!(
        !stale.is_empty(),
        "the crashes left no iceoryx2 nodes behind"
    );
    // make sure one node has the shape iceoryx2 never lists: details, no monitor
    let dirs: Vec<&PathBuf> = stale.iter().filter(|p| p.is_dir()).collect();
    assert!(
        !dirs.is_empty(),
        "no node details directory left: {stale:?}"
    );
    // A node dies before its monitor exists only while it is being created, before it opens
    // any service: take a worker node that holds no service yet (no `.service_tag`) and remove
    // its monitor. (Removing the monitor of a node that already owns services makes a state no
    // crash produces, whose services the clean-up does not remove: see the session note.)
    let holds_services = |d: &PathBuf| {
        std::fs::read_dir(d).is_ok_and(|rd| {
            rd.flatten()
                .any(|e| e.file_name().to_string_lossy().ends_with(".service_tag"))
        })
    };
    if let Some(d) = dirs.iter().find(|d| !holds_services(d)) {
        let id = d.file_name().unwrap().to_string_lossy().into_owned();
        for p in &stale {
            let name = p.file_name().unwrap().to_string_lossy();
            if !p.is_dir() && name.contains(&id) {
                std::fs::remove_file(p).unwrap();
            }
        }
    }
    // nodes this young could still be in creation; the clean-up waits until they are 2 s old
    std::thread::sleep(Duration::from_millis(2500));

    let (startup, _) = measure("ipc");
    let left = node_entries(&dir);
    assert!(
        left.is_empty(),
        "{} stale iceoryx2 node entries survived the next run, e.g. {:?}",
        left.len(),
        &left[..left.len().min(5)]
    );
    let survivors: Vec<String> = std::fs::read_dir(dir.join("ipc/services"))
        .map(|rd| {
            rd.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    assert!(
        survivors.is_empty(),
        "services of the crashed runs survived: {survivors:?}"
    );
    // Generous tolerances, and later runs compared with clean ones taken in turn (minimum
    // of three each): the machine is shared and timings are noisy. The failure they catch is
    // the 60 ms → 900 ms. (The first run after the crashes removes the stale nodes
    // beside its own start, competing with it for the cores; at a load of 8–9 that once took
    // 0.38 s against a clean 0.01 s, so the bound leaves room to 0.45 s + 4× and still fails
    // at 0.9 s.)
    assert!(
        startup <= 4.0 * clean_startup + 0.45,
        "the run after the crashes started in {startup:.3} s, a clean one in {clean_startup:.3} s"
    );
    let (mut later, mut clean) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        later.push(measure("ipc").1);
        clean.push(measure("clean").1);
    }
    let (later, clean) = (min(&later), min(&clean));
    assert!(
        later <= 1.5 * clean + 0.1,
        "later runs took {later:.3} s, clean ones {clean:.3} s"
    );
}

/// Starts `granular run fractional` on `workers` workers writing `crash.mcap` in `dir`
/// (output discarded), waits until `started` of its workers run, calls `ready`, then kills the
/// coordinator and its workers with SIGKILL and waits until they are gone.
fn crash_run(dir: &Path, realizations: &str, workers: &str, started: usize, ready: impl FnOnce()) {
    let mut child = command(
        dir,
        &[
            "run",
            "fractional",
            "--realizations",
            realizations,
            "--workers",
            workers,
            "--out",
            "crash.mcap",
            "--force",
            "--quiet",
        ],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .expect("granular starts");
    wait_for_children(child.id(), started, Duration::from_secs(30));
    ready();
    let mut victims = children(child.id());
    kill9(child.id());
    for &p in &victims {
        kill9(p);
    }
    let _ = child.wait();
    victims.extend(children(child.id()));
    wait_until_gone(&victims, Duration::from_secs(10));
}

/// The iceoryx2 connection segments (`*.connection` in the shared-memory directory).
fn connection_segments() -> std::collections::BTreeSet<PathBuf> {
    std::fs::read_dir("/dev/shm")
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "connection"))
                .collect()
        })
        .unwrap_or_default()
}

/// A process killed between creating a shared-memory segment and giving it its size leaves
/// a segment of size zero; iceoryx2 0.10, removing a dead node's ports, opens each of their
/// connections and retries such a segment without end. Here a run is killed with its workers
/// connected, one of its connections is cut to size zero as such a kill leaves it, and the
/// next run must remove that segment and every stale node, and end well within the 10 s the
/// coordinator grants its clean-up (before `remove_half_created_segments` it waited those
/// 10 s, warned, and left the nodes).
#[test]
fn half_created_segment_does_not_hold_up_the_clean_up() {
    let _serial = serial();
    let dir = test_dir("scale-half-created");
    let before = connection_segments();
    // killed once every worker is connected: the run has committed a unit
    crash_run(&dir, "4000", "4", 4, || {
        let file = dir.join("crash.mcap");
        let start = Instant::now();
        while (!file.exists() || committed(&file) == 0) && start.elapsed() < Duration::from_secs(30)
        {
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    let made: Vec<PathBuf> = connection_segments().difference(&before).cloned().collect();
    assert!(
        !made.is_empty(),
        "the killed run left no connection segment"
    );
    let cut = &made[0];
    std::fs::OpenOptions::new()
        .write(true)
        .open(cut)
        .and_then(|f| f.set_len(0))
        .expect("a connection segment of the killed run can be cut to size zero");
    assert!(!node_entries(&dir).is_empty(), "the kill left no node");
    // a segment of size zero this young could be in creation: the clean-up waits until 2 s
    std::thread::sleep(Duration::from_millis(2500));

    let start = Instant::now();
    run_ok(&dir, &small_fractional(&["--out", "next.mcap", "--quiet"]));
    let wall = start.elapsed().as_secs_f64();
    assert!(!cut.exists(), "the half-created segment {cut:?} survived");
    let left = node_entries(&dir);
    assert!(
        left.is_empty(),
        "{} stale node entries survived, e.g. {:?}",
        left.len(),
        &left[..left.len().min(5)]
    );
    assert!(wall < 8.0, "the run after the kill took {wall:.1} s");
}

#[test]
fn absurd_worker_counts_are_refused_and_extra_workers_are_not_started() {
    let _serial = serial();
    let dir = test_dir("scale-limits");
    let out = command(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "100",
            "--lattices",
            "3",
            "--workers",
            "100000",
            "--out",
            "x.mcap",
        ],
    )
    .output()
    .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(
        msg.contains("workers = 100000") && msg.contains("cores"),
        "{msg}"
    );
    assert!(!dir.join("x.mcap").exists(), "a refused run wrote a file");

    // 3 units (one lattice each): 3 workers, not 8
    run_ok(
        &dir,
        &[
            "run",
            "rsa",
            "--lattice",
            "100",
            "--lattices",
            "3",
            "--t-max",
            "10",
            "--workers",
            "8",
            "--out",
            "few.mcap",
            "--quiet",
        ],
    );
    assert_eq!(timing(&dir, "few.mcap", "workers"), 3.0);
}
