//! `granular-worker`: one process per core, started by the coordinator (`granular run`). It
//! opens the run's iceoryx2 services, pulls units and streams their samples back; it exits when
//! told "done", and on its own when its coordinator dies: a watchdog thread checks every
//! [`WATCHDOG_PERIOD`] whether the coordinator is still its parent, so an orphan outlives a
//! killed coordinator by at most that period even in the middle of a long realization (the
//! transport notices a dead coordinator only when it next sends or asks).
use std::process::ExitCode;
use std::time::Duration;

/// How often the watchdog checks that the coordinator is alive (one `getppid` per period).
const WATCHDOG_PERIOD: Duration = Duration::from_millis(100);

/// Exit code of a worker whose coordinator is gone.
const EXIT_ORPHANED: u8 = 3;

/// Ends the process as soon as `coordinator_pid` is no longer its parent. It exits without
/// unwinding: the unit in progress was never committed, so nothing is lost that a later run
/// would not redo, and the node's iceoryx2 files are removed by the next coordinator's
/// clean-up.
fn start_watchdog(coordinator_pid: u32) {
    std::thread::Builder::new()
        .name("coordinator-watchdog".into())
        .spawn(move || {
            loop {
                if !worker::service::parent_alive(coordinator_pid) {
                    std::process::exit(i32::from(EXIT_ORPHANED));
                }
                std::thread::sleep(WATCHDOG_PERIOD);
            }
        })
        .expect("spawning the watchdog thread");
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: granular-worker --run-id ID --worker N --coordinator-pid PID\n\
         (started by `granular run`; not meant to be run by hand)"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let (Some(run_id), Some(worker), Some(pid)) =
        (get("--run-id"), get("--worker"), get("--coordinator-pid"))
    else {
        return usage();
    };
    let (Ok(worker), Ok(pid)) = (worker.parse::<u32>(), pid.parse::<u32>()) else {
        return usage();
    };
    // colours only on a terminal and not under NO_COLOR (https://no-color.org), as the
    // coordinator's: a worker's stderr is the coordinator's, often a pipe or a log file
    let colours = std::io::IsTerminal::is_terminal(&std::io::stderr())
        && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .with_ansi(colours)
        .init();
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
    start_watchdog(pid);
    let mut link = match worker::service::IpcLink::open(run_id, pid, Duration::from_secs(30)) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("granular-worker {worker}: {e}");
            return ExitCode::from(1);
        }
    };
    match worker::service::work_loop(&mut link, worker) {
        Ok(s) => {
            tracing::debug!(
                worker,
                units = s.units,
                realizations = s.realizations,
                "done"
            );
            ExitCode::SUCCESS
        }
        Err(worker::service::WorkerError::CoordinatorGone) => ExitCode::from(EXIT_ORPHANED),
        Err(e @ worker::service::WorkerError::Model(_)) => {
            eprintln!("granular-worker {worker}: {e}");
            ExitCode::from(proto::EXIT_MODEL_FAILED)
        }
        Err(e) => {
            eprintln!("granular-worker {worker}: {e}");
            ExitCode::from(1)
        }
    }
}
