//! `granular merge`: the shard files of one run (`granular run … --shard I/N`) combined into
//! the run's file.
//!
//! A shard file carries the run's full config (with `shard = {index, count}`) and, on its
//! `/sums` channel, the exact integer sums of its ensembles and of their 16 batches. The merge
//! checks that the files belong to one run (same plan — model, points, master seed, traces —
//! and the same shard count), that no shard appears twice and that none is missing (unless
//! `--allow-partial`), then adds the sums up (integer addition: exact and order-free) and
//! derives means and errors from them exactly as a run does: the merged file is bit-identical
//! in ensembles and digests to the unsharded run. Units, step records, snapshots and traces
//! are copied; unit ids are renumbered in (point, first realization) order.
//!
//! Memory: one shard file at a time plus the summed accumulators; files with step records or
//! traces are read a second time to copy them.

use crate::runtime::ledger::BATCHES;
use crate::runtime::ledger::shard_block;
use runfile::config::StoredConfig;
use runfile::domain::accumulate::BinSums;
use runfile::domain::input::InputError;
use runfile::domain::input::check_output;
use runfile::domain::shard::Shard;
use runfile::error::McapLogError;
use runfile::reader::read_run;
use runfile::records::RunMeta;
use runfile::records::UnitRecord;
use runfile::writer::RunWriter;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use worker::models::{self, Plan};

/// Errors of a merge.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// The output path is bad (`--out`): exit 2.
    #[error("{0}")]
    Input(#[from] InputError),
    /// The shard files do not form one run (missing, not shards, cut short, of different
    /// runs, duplicated, an incomplete set without `--allow-partial`, malformed sums): exit 2,
    /// nothing written.
    #[error("{0}")]
    Invalid(String),
    /// Reading a shard again or writing the merged file failed.
    #[error(transparent)]
    Log(#[from] McapLogError),
    /// Replacing the output file (`--force`) failed.
    #[error("removing {}: {source}", path.display())]
    Remove {
        /// The output file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl MergeError {
    /// Whether this is bad input (exit 2): a bad `--out` or shards that do not form one run.
    pub fn is_input(&self) -> bool {
        matches!(self, MergeError::Input(_) | MergeError::Invalid(_))
    }
}

/// Name of the metadata record a merged file carries: `shards` (the merged ones, `I/N`
/// comma-separated), `missing` (likewise), `partial` (`true`/`false`), `sources` (file names).
pub const MERGE_METADATA: &str = "merge";

/// What a merge did.
#[derive(Debug)]
pub struct Merged {
    /// Shards merged.
    pub shards: Vec<Shard>,
    /// Shards missing (only with `--allow-partial`).
    pub missing: Vec<Shard>,
    /// The terminal summary (ten sampled bins per curve).
    pub summary: String,
}

/// `granular merge --json`: what was written. Fields in alphabetical order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MergeDone {
    /// The merged run file.
    pub file: PathBuf,
    /// Shards missing, as `I/N` (only with `--allow-partial`).
    pub missing: Vec<String>,
    /// Whether some shards are missing (the file is marked partial).
    pub partial: bool,
    /// Shards merged, as `I/N`.
    pub shards: Vec<String>,
    /// Wall time of the merge, seconds.
    pub wall_s: f64,
}

impl Merged {
    /// The `--json` document of this merge into `file`, which took `wall_s`.
    pub fn document(&self, file: &Path, wall_s: f64) -> MergeDone {
        let names = |v: &[Shard]| {
            v.iter()
                .map(|s| format!("{}/{}", s.index, s.count))
                .collect()
        };
        MergeDone {
            file: file.to_owned(),
            missing: names(&self.missing),
            partial: !self.missing.is_empty(),
            shards: names(&self.shards),
            wall_s,
        }
    }
}

fn input(msg: String) -> MergeError {
    MergeError::Invalid(msg)
}

/// One shard file, as checked in the first pass.
struct ShardFile {
    path: PathBuf,
    shard: Shard,
    units: Vec<UnitRecord>,
    /// Whether it holds step records or traces (copied in the second pass).
    has_records: bool,
}

/// Merges the shard files `paths` into `out`.
pub fn merge(
    paths: &[PathBuf],
    out: &Path,
    force: bool,
    allow_partial: bool,
) -> Result<Merged, MergeError> {
    if let Ok(o) = out.canonicalize()
        && let Some(p) = paths
            .iter()
            .find(|p| p.canonicalize().is_ok_and(|p| p == o))
    {
        return Err(input(format!(
            "--out {} is the input {}: merge into a new file (the inputs are never overwritten)",
            out.display(),
            p.display()
        )));
    }
    check_output(out, force)?;
    // the output's lock, as a run holds it: a live run or resume of `out` is refused, and
    // neither can start on it while the merge writes
    let _lock = runfile::lock::RunLock::acquire(out).map_err(|e| match e {
        e @ runfile::lock::LockError::Held { .. } => {
            MergeError::Invalid(format!("--out: {e}; a merge never replaces a file in use"))
        }
        e => MergeError::Invalid(e.to_string()),
    })?;
    let mut reference: Option<(PathBuf, RunMeta, Plan)> = None;
    let mut files: Vec<ShardFile> = Vec::new();
    let mut sums: Vec<Vec<(BinSums, Vec<BinSums>)>> = Vec::new();
    for path in paths {
        if !path.exists() {
            return Err(input(format!("{} does not exist", path.display())));
        }
        let file = read_run(path).map_err(|e| input(format!("{}: {e}", path.display())))?;
        if let Some(m) = crate::ops::resume::version_mismatch(&file.meta) {
            return Err(input(format!("{} {m}", path.display())));
        }
        let stored = StoredConfig::read(&file.meta.config)
            .map_err(|e| input(format!("{}: malformed run config: {e}", path.display())))?;
        let Some(shard) = stored.shard else {
            return Err(input(format!(
                "{} is not a shard file (it was not run with --shard I/N)",
                path.display()
            )));
        };
        if !file.complete || file.sums.is_empty() {
            return Err(input(format!(
                "{} (shard {}/{}) is incomplete: its run was cut short; finish it with \
                 `granular resume {}`",
                path.display(),
                shard.index,
                shard.count,
                path.display()
            )));
        }
        let plan = stored.plan;
        match &reference {
            None => {
                sums = plan
                    .points
                    .iter()
                    .map(|p| {
                        models::observables(p)
                            .iter()
                            .map(|o| {
                                let b = o.axis.len();
                                (BinSums::new(b), vec![BinSums::new(b); BATCHES])
                            })
                            .collect()
                    })
                    .collect();
                reference = Some((path.clone(), file.meta.clone(), plan.clone()));
            }
            Some((rpath, rmeta, rplan)) => {
                let other = || format!("{} and {}", rpath.display(), path.display());
                let rshard = StoredConfig::read(&rmeta.config)
                    .ok()
                    .and_then(|c| c.shard)
                    .expect("checked when it was read");
                if rmeta.master_seed != file.meta.master_seed {
                    return Err(input(format!(
                        "{} belong to different runs: master seeds {} and {}",
                        other(),
                        rmeta.master_seed,
                        file.meta.master_seed
                    )));
                }
                if *rplan != plan {
                    return Err(input(format!(
                        "{} belong to different runs: their configs (model, points, bins, \
                         realizations or traces) differ",
                        other()
                    )));
                }
                if rshard.count != shard.count {
                    return Err(input(format!(
                        "{} split the run differently: into {} and {} shards",
                        other(),
                        rshard.count,
                        shard.count
                    )));
                }
            }
        }
        if let Some(dup) = files.iter().find(|f| f.shard.index == shard.index) {
            return Err(input(format!(
                "{} and {} are both shard {}/{} (a duplicate)",
                dup.path.display(),
                path.display(),
                shard.index,
                shard.count
            )));
        }
        let plan = &reference.as_ref().expect("set above").2;
        for u in &file.units {
            let block = shard_block(
                plan.points[u.point as usize].realizations,
                shard.index,
                shard.count,
            );
            if u.first_realization < block.start || u.first_realization + u.realizations > block.end
            {
                return Err(input(format!(
                    "{}: unit of point {} realizations {}..{} lies outside shard {}/{}",
                    path.display(),
                    u.point,
                    u.first_realization,
                    u.first_realization + u.realizations,
                    shard.index,
                    shard.count
                )));
            }
        }
        for s in &file.sums {
            let p = s.point as usize;
            let point = plan.points.get(p).ok_or_else(|| {
                input(format!("{}: sums of an unknown point {p}", path.display()))
            })?;
            let o = models::observables(point)
                .iter()
                .position(|o| o.name == s.observable)
                .ok_or_else(|| {
                    input(format!(
                        "{}: sums of an unknown observable {}",
                        path.display(),
                        s.observable
                    ))
                })?;
            let (ensemble, batches) = &mut sums[p][o];
            let fits = |b: &BinSums| b.n.len() == ensemble.len() && b.sum.len() == b.n.len();
            if !fits(&s.ensemble) || s.batches.len() != BATCHES || !s.batches.iter().all(fits) {
                return Err(input(format!(
                    "{}: sums of point {p} {} have the wrong shape",
                    path.display(),
                    s.observable
                )));
            }
            ensemble.merge(&s.ensemble);
            for (a, b) in batches.iter_mut().zip(&s.batches) {
                a.merge(b);
            }
        }
        files.push(ShardFile {
            path: path.clone(),
            shard,
            units: file.units,
            has_records: !file.records.is_empty() || !file.traces.is_empty(),
        });
    }
    let (_, rmeta, plan) = reference.expect("at least one shard (clap requires it)");
    let count = files[0].shard.count;
    let present: Vec<u32> = files.iter().map(|f| f.shard.index).collect();
    let missing: Vec<Shard> = (0..count)
        .filter(|i| !present.contains(i))
        .map(|index| Shard { index, count })
        .collect();
    let names = |v: &[Shard]| {
        v.iter()
            .map(|s| format!("{}/{}", s.index, s.count))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut shards: Vec<Shard> = files.iter().map(|f| f.shard).collect();
    shards.sort_by_key(|s| s.index);
    if !missing.is_empty() && !allow_partial {
        return Err(input(format!(
            "the set is incomplete: shard{} {} missing (given: {}); pass --allow-partial to \
             merge without {}",
            if missing.len() == 1 { "" } else { "s" },
            names(&missing),
            names(&shards),
            if missing.len() == 1 { "it" } else { "them" }
        )));
    }
    write_merged(out, force, &rmeta, &plan, &files, &sums, &shards, &missing).map(|summary| {
        Merged {
            shards,
            missing,
            summary,
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn write_merged(
    out: &Path,
    force: bool,
    rmeta: &RunMeta,
    plan: &Plan,
    files: &[ShardFile],
    sums: &[Vec<(BinSums, Vec<BinSums>)>],
    shards: &[Shard],
    missing: &[Shard],
) -> Result<String, MergeError> {
    if force && out.exists() {
        std::fs::remove_file(out).map_err(|source| MergeError::Remove {
            path: out.to_owned(),
            source,
        })?;
    }
    let whole = StoredConfig {
        shard: None,
        target: None,
        ..StoredConfig::read(&rmeta.config).expect("checked when it was read")
    };
    let meta = RunMeta {
        config: whole.to_value(),
        master_seed: rmeta.master_seed,
        program_version: proto::PROGRAM_VERSION.to_string(),
        protocol_version: proto::PROTOCOL_VERSION,
        run_id: format!("merge-{}-{:x}", std::process::id(), proto::wire::unix_ns()),
        started: rmeta.started.clone(),
        command_line: std::env::args().collect::<Vec<_>>().join(" "),
        source_revision: Some(super::SOURCE_REVISION.to_string()),
    };
    let mut writer = RunWriter::create(out, &meta)?;
    writer.write_observables(plan)?;
    // step records, snapshots and traces: copied from each shard file (read again)
    for f in files.iter().filter(|f| f.has_records) {
        let file = read_run(&f.path)?;
        writer.copy_records(&file, plan, &f.path, &|_, _| true)?;
    }
    let mut units: Vec<&UnitRecord> = files.iter().flat_map(|f| &f.units).collect();
    units.sort_by_key(|u| (u.point, u.first_realization));
    for (id, u) in units.into_iter().enumerate() {
        let mut u = u.clone();
        u.unit = id as u64;
        writer.write_unit(&u, id as u64)?;
    }
    let ensembles: Vec<Vec<BinSums>> = sums
        .iter()
        .map(|p| p.iter().map(|(e, _)| e.clone()).collect())
        .collect();
    let batches: Vec<Vec<Vec<BinSums>>> = sums
        .iter()
        .map(|p| p.iter().map(|(_, b)| b.clone()).collect())
        .collect();
    let summary = crate::ops::execution::write_results(&mut writer, plan, &ensembles, &batches)?;
    let list = |v: &[Shard]| {
        v.iter()
            .map(|s| format!("{}/{}", s.index, s.count))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut md = BTreeMap::new();
    md.insert("shards".to_string(), list(shards));
    md.insert("missing".to_string(), list(missing));
    md.insert("partial".to_string(), (!missing.is_empty()).to_string());
    md.insert(
        "sources".to_string(),
        files
            .iter()
            .map(|f| {
                f.path
                    .file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
            })
            .collect::<Vec<_>>()
            .join(","),
    );
    writer.write_metadata(MERGE_METADATA, md)?;
    writer.finish()?;
    Ok(summary)
}
