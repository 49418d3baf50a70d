//! `granular run`: a run end to end — the plan checked against the machine's memory, the
//! run file locked and created, the iceoryx2 services, then the run driven and its results
//! written by what `run`, `resume` and `merge` share ([`super::execution`]).

use super::execution::{Executed, Restart, RunSettings, drive, run_id, services};
use crate::ops::error::{OpError, io_err};
use crate::runtime::run_loop::Progress;
use runfile::lock::RunLock;
use runfile::records::RunMeta;
use runfile::writer::RunWriter;
use std::path::PathBuf;

/// Runs `settings` over worker processes and writes the MCAP file.
pub fn execute(
    settings: &RunSettings,
    worker_exe: PathBuf,
    progress: &mut dyn Progress,
) -> Result<Executed, OpError> {
    // sizes the machine cannot hold are refused before anything is written
    crate::runtime::memory::check_plan(
        &settings.plan,
        settings.workers,
        settings.unit_size,
        settings.shard.map_or(1, |s| s.count),
    )?;
    // held until the run ends: a resume of this file, or another run onto it, is refused
    let _lock = RunLock::acquire(&settings.out)?;
    if settings.force && settings.out.exists() {
        std::fs::remove_file(&settings.out)
            .map_err(io_err(format!("removing {}", settings.out.display())))?;
    }
    let id = run_id();
    let meta = RunMeta {
        config: settings.stored().to_value(),
        master_seed: settings.plan.master_seed,
        program_version: proto::PROGRAM_VERSION.to_string(),
        protocol_version: proto::PROTOCOL_VERSION,
        run_id: id.clone(),
        started: proto::wire::unix_ns().to_string(),
        command_line: std::env::args().collect::<Vec<_>>().join(" "),
        source_revision: Some(super::SOURCE_REVISION.to_string()),
    };
    // the services first: a run that cannot start leaves no file
    let hub = services(&id, worker_exe, settings.workers)?;
    let mut writer = RunWriter::create(&settings.out, &meta)?;
    writer.write_observables(&settings.plan)?;
    drive(settings, writer, Restart::default(), hub, progress)
}
