//! `granular-worker`: one process per core, started by the coordinator (`granular run`). It
//! opens the run's iceoryx2 services, pulls units and streams their samples back; it exits when
//! told "done", and on its own when its coordinator dies.
use std::process::ExitCode;
use std::time::Duration;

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
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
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
        Err(worker::service::WorkerError::CoordinatorGone) => ExitCode::from(3),
        Err(e) => {
            eprintln!("granular-worker {worker}: {e}");
            ExitCode::from(1)
        }
    }
}
