//! `granular resume`: continues a run whose coordinator was killed.

use crate::ops::error::{OpError, io_err};
use crate::ops::execution::RunSettings;
use crate::ops::execution::{Executed, Restart, drive, run_id};
use crate::runtime::run_loop::Progress;
use runfile::config::StoredConfig;
use runfile::domain::input::InputError;
use runfile::lock::RunLock;
use runfile::reader::{RunFile, read_run};
use runfile::records::CheckpointRecord;
use runfile::records::RunMeta;
use runfile::records::UnitProgress;
use runfile::writer::RunWriter;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Name of the metadata record a resumed run carries: `kept_units` (units kept from the
/// killed run), `killed_run_id`.
pub const RESUME_METADATA: &str = "resume";

/// `granular resume RUN.mcap`: continues a run whose coordinator was killed. The committed
/// units (those whose `/unit_sums` and `/units` records are both in the file) are kept with
/// their exact sums, step records, snapshots and traces; the other units run again from their
/// seeds; the finished file replaces RUN.mcap (written beside it as `RUN.mcap.resuming`, then
/// renamed: a resume killed in turn leaves RUN.mcap as it was, and the next resume continues
/// from the killed resume's file when it holds more). The result is bit-identical to an
/// uninterrupted run. The run's lock ([`RunLock`]) is held throughout: a second resume, or a
/// resume of a run whose coordinator is alive, is refused. A file cut after its `/sums` records
/// (before the footer) is finished; a complete file with its sums is refused, and so is a file
/// of another program or protocol version.
pub fn resume(
    path: &Path,
    worker_exe: PathBuf,
    quiet: bool,
    stall: crate::runtime::watchdog::StallLimit,
    progress: &mut dyn Progress,
) -> Result<Executed, OpError> {
    if !path.exists() {
        return Err(InputError(format!("{} does not exist", path.display())).into());
    }
    // the resumed run is written beside the file, then renamed over it
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    runfile::domain::input::check_writable(
        &dir,
        &format!(
            "resume {} (it writes {}.resuming beside it)",
            path.display(),
            path.display()
        ),
    )?;
    // one resume at a time, and none of a run whose coordinator is alive
    let _lock = RunLock::acquire(path)?;
    let tmp = PathBuf::from(format!("{}.resuming", path.display()));
    let mut file = read_run(path).map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    check_version(path, &file.meta)?;
    if runfile::state::finished(&file) {
        return Err(InputError(format!(
            "{} is a finished run: nothing to resume",
            path.display()
        ))
        .into());
    }
    if tmp.exists() {
        // a killed resume's file: a superset of RUN.mcap written from a copy of it; kept when
        // it holds more
        match read_run(&tmp) {
            Ok(t) if t.meta.run_id == file.meta.run_id && held(&t) > held(&file) => {
                let (units, steps, realizations) = held(&t);
                tracing::info!(
                    "continuing from {} (a killed resume's file): {units} committed units, \
                     {steps} checkpointed steps, {realizations} realizations of units in progress",
                    tmp.display()
                );
                std::fs::rename(&tmp, path).map_err(io_err(format!(
                    "renaming {} to {}",
                    tmp.display(),
                    path.display()
                )))?;
                file = t;
            }
            _ => {
                std::fs::remove_file(&tmp).map_err(io_err(format!("removing {}", tmp.display())))?
            }
        }
    }
    let stored = StoredConfig::read(&file.meta.config).map_err(|source| OpError::Config {
        path: path.to_owned(),
        field: "config",
        source,
    })?;
    let settings = RunSettings {
        workers: stored.workers,
        unit_size: stored.unit_size,
        traces: stored.traces,
        plan: stored.plan,
        out: path.to_owned(),
        force: false,
        quiet,
        shard: stored.shard,
        target: stored.target,
        stall,
    };
    let id = run_id();
    let hub = crate::ops::execution::services(&id, worker_exe, settings.workers)?;
    let mut writer = RunWriter::create(&tmp, &file.meta)?;
    writer.write_observables(&settings.plan)?;
    let mut restored = Vec::new();
    for u in &file.units {
        let Some(s) = file.unit_sums.iter().find(|s| {
            s.point == u.point
                && s.first_realization == u.first_realization
                && s.realizations == u.realizations
        }) else {
            continue;
        };
        writer.write_unit_sums(s, 0)?;
        writer.write_unit(u, 0)?;
        restored.push(crate::runtime::run_loop::Restored {
            point: u.point,
            first_realization: u.first_realization,
            realizations: u.realizations,
            sums: s.sums.clone(),
        });
    }
    let committed = |point: u32, realization: u64| {
        restored.iter().any(|u| {
            u.point == point
                && (u.first_realization..u.first_realization + u.realizations)
                    .contains(&realization)
        })
    };
    // the records of committed units only: the others run again (or continue from their
    // progress) and write theirs again
    writer.copy_records(&file, &settings.plan, path, &committed)?;
    // the units in progress: the latest progress of each, written to the new file (a later
    // kill then resumes from there too)
    let mut latest: BTreeMap<(u32, u64), &UnitProgress> = BTreeMap::new();
    for u in &file.unit_progress {
        if !committed(u.point, u.first_realization) {
            let e = latest.entry((u.point, u.first_realization)).or_insert(u);
            if u.next_realization > e.next_realization {
                *e = u;
            }
        }
    }
    let mut restored_progress = Vec::new();
    for u in latest.values() {
        writer.write_unit_progress(u, 0)?;
        restored_progress.push((*u).clone());
    }
    // the realizations in progress: each one's checkpoints joined from step 0, written to
    // the new file as one record
    let mut chains: BTreeMap<(u32, u64), Vec<&CheckpointRecord>> = BTreeMap::new();
    for c in &file.checkpoints {
        if !committed(c.point, c.realization) {
            chains.entry((c.point, c.realization)).or_default().push(c);
        }
    }
    let mut restored_checkpoints = Vec::new();
    for chain in chains.values() {
        if let Some(joined) = CheckpointRecord::join(chain) {
            writer.write_checkpoint(&joined, 0)?;
            restored_checkpoints.push(joined);
        }
    }
    tracing::info!(
        kept = restored.len(),
        checkpoints = restored_checkpoints.len(),
        "resuming {}: {} committed units kept, {} realizations continue from checkpoints",
        path.display(),
        restored.len(),
        restored_checkpoints.len()
    );
    let mut md = BTreeMap::new();
    md.insert("kept_units".to_string(), restored.len().to_string());
    md.insert("killed_run_id".to_string(), file.meta.run_id.clone());
    md.insert(
        "checkpoints_continued".to_string(),
        restored_checkpoints.len().to_string(),
    );
    md.insert(
        "units_continued".to_string(),
        restored_progress.len().to_string(),
    );
    writer.write_metadata(RESUME_METADATA, md)?;
    let kept = restored.len();
    let continued = restored_checkpoints.len() + restored_progress.len();
    let restart = Restart {
        units: restored,
        checkpoints: restored_checkpoints,
        progress: restored_progress,
    };
    // what the file is now: the rename at the end replaces only this file
    let before = identity(path);
    let mut done = drive(&settings, writer, restart, hub, progress)?;
    if identity(path) != before {
        return Err(OpError::Replaced {
            path: path.to_owned(),
            resumed: tmp,
        });
    }
    std::fs::rename(&tmp, path).map_err(io_err(format!(
        "renaming {} to {}",
        tmp.display(),
        path.display()
    )))?;
    done.summary
        .push_str(&format!(
            "\nresumed: {kept} committed units kept, {continued} units or realizations continued from checkpoints\n"
        ));
    Ok(done)
}

/// A file's identity and state: device, inode, length and modification time (None if it
/// cannot be read). A resume's rename checks that its target still is what it read.
fn identity(path: &Path) -> Option<(u64, u64, u64, std::time::SystemTime)> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some((m.dev(), m.ino(), m.len(), m.modified().ok()?))
}

/// What a run file holds of its run, for choosing between a killed run and a killed resume
/// of it: (committed units, steps of the realizations' checkpoint chains, completed
/// realizations of the units in progress), compared in that order.
fn held(f: &RunFile) -> (usize, u64, u64) {
    let committed = f
        .units
        .iter()
        .filter(|u| {
            f.unit_sums.iter().any(|s| {
                s.point == u.point
                    && s.first_realization == u.first_realization
                    && s.realizations == u.realizations
            })
        })
        .count();
    let mut steps: BTreeMap<(u32, u64), u64> = BTreeMap::new();
    for c in &f.checkpoints {
        let e = steps.entry((c.point, c.realization)).or_default();
        *e = (*e).max(c.step);
    }
    let mut done: BTreeMap<(u32, u64), u64> = BTreeMap::new();
    for u in &f.unit_progress {
        let e = done.entry((u.point, u.first_realization)).or_default();
        *e = (*e).max(u.next_realization - u.first_realization);
    }
    (committed, steps.values().sum(), done.values().sum())
}

/// Refuses a file written by another program or protocol version: bit-identity with the
/// uninterrupted run (and between shards) holds only within one version.
pub(crate) fn version_mismatch(meta: &RunMeta) -> Option<String> {
    (meta.program_version != proto::PROGRAM_VERSION
        || meta.protocol_version != proto::PROTOCOL_VERSION)
        .then(|| {
            format!(
                "was written by granular {} (protocol {}), this is granular {} (protocol {}): \
                 results are bit-identical only within one version; use the granular that wrote it",
                meta.program_version,
                meta.protocol_version,
                proto::PROGRAM_VERSION,
                proto::PROTOCOL_VERSION
            )
        })
}

fn check_version(path: &Path, meta: &RunMeta) -> Result<(), InputError> {
    match version_mismatch(meta) {
        Some(m) => Err(InputError(format!("{} {m}", path.display()))),
        None => Ok(()),
    }
}
