//! A run end to end: the MCAP log as the run's [`ResultSink`], the iceoryx2 hub, the terminal
//! summary; `granular resume` of a killed run; and reading a run back for `inspect` and
//! `replay`.

use crate::accumulate::BinSums;
use crate::ledger::{CheckpointRecord, Committed, UnitProgress};
use crate::mcaplog::{
    EnsembleRow, McapLogError, PointRecord, RunFile, RunMeta, RunWriter, SeriesDocument,
    SnapshotRecord, StepRecord, SumsRecord, UnitRecord, UnitSumsRecord, finite, read_run,
};
use crate::report;
use crate::run::{Progress, ResultSink, RunError, RunOptions, SinkError};
use crate::settings::{InputError, RunSettings, StoredConfig};
use crate::transport::{IpcHub, TransportError};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use worker::models::{self, ModelError, SeriesVec};
use worker::models::{Plan, PointSpec};

/// Errors of running, resuming, inspecting and replaying a run.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Bad input (a missing file, a finished run to resume, a point or realization that does
    /// not exist): exit 2.
    #[error("{0}")]
    Input(#[from] InputError),
    /// Writing the run file failed.
    #[error(transparent)]
    Log(#[from] McapLogError),
    /// Reading a run file failed.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: McapLogError,
    },
    /// The run's services or workers could not be set up.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The run failed after it started; its file holds the committed units.
    #[error(
        "run failed; committed units are kept in {} (`granular resume` continues it): {source}",
        path.display()
    )]
    RunFailed {
        /// The run file.
        path: PathBuf,
        /// The cause.
        source: RunError,
    },
    /// A file operation failed (`what` names it and the file).
    #[error("{what}: {source}")]
    Io {
        /// What was done, e.g. `removing RUN.mcap`.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The run config in a file does not decode.
    #[error("{}: the run config holds no valid `{field}`: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The config field.
        field: &'static str,
        /// The cause.
        source: serde_json::Error,
    },
    /// The realization to replay is not among the file's committed units.
    #[error("realization {realization} of point {point} was not committed in this file")]
    NotCommitted {
        /// The point.
        point: u32,
        /// The realization.
        realization: u64,
    },
    /// The model failed while replaying.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl OutputError {
    /// Whether this is bad input (exit 2).
    pub fn is_input(&self) -> bool {
        matches!(self, OutputError::Input(_))
    }
}

fn io_err(what: String) -> impl FnOnce(std::io::Error) -> OutputError {
    move |source| OutputError::Io { what, source }
}

/// Name of the metadata record holding, per `p<point>/<observable>`, the JSON array of the
/// batch mean curves (batch b holds realizations r ≡ b mod 16; null where a batch has no value).
pub const BATCH_MEANS: &str = "batch_means";

/// The MCAP log of a run in progress.
struct McapSink {
    writer: RunWriter,
    started: Instant,
    traces: bool,
}

impl ResultSink for McapSink {
    fn unit(&mut self, plan: &Plan, c: &Committed) -> Result<(), SinkError> {
        let point = &plan.points[c.unit.point as usize];
        let t = self.started.elapsed().as_nanos() as u64;
        if point.model.step_records() {
            write_step_records(&mut self.writer, c.unit.point, point, c)?;
        } else if self.traces {
            let obs = models::observables(point);
            for (r, series) in &c.traces {
                for (o, values) in series {
                    let ob = &obs[*o as usize];
                    let phys = ob.physical(values);
                    self.writer.write_trace(
                        c.unit.point,
                        &point.label,
                        *r,
                        ob.axis_name,
                        &ob.axis,
                        &phys,
                    )?;
                }
            }
        }
        self.writer.write_unit_sums(
            &UnitSumsRecord {
                point: c.unit.point,
                first_realization: c.unit.first_realization,
                realizations: c.unit.realizations,
                sums: c.sums.clone(),
            },
            t,
        )?;
        self.writer.write_unit(
            &UnitRecord {
                unit: c.unit.id,
                point: c.unit.point,
                label: point.label.clone(),
                first_realization: c.unit.first_realization,
                realizations: c.unit.realizations,
                worker: c.worker,
                lease: c.lease,
                wall_ns: c.wall_ns,
                digests: c.digests.clone(),
            },
            t,
        )?;
        Ok(())
    }

    fn checkpoint(&mut self, _plan: &Plan, c: &CheckpointRecord) -> Result<(), SinkError> {
        let t = self.started.elapsed().as_nanos() as u64;
        self.writer.write_checkpoint(c, t)?;
        Ok(())
    }

    fn unit_progress(&mut self, _plan: &Plan, u: &UnitProgress) -> Result<(), SinkError> {
        let t = self.started.elapsed().as_nanos() as u64;
        self.writer.write_unit_progress(u, t)?;
        Ok(())
    }
}

/// A step-record model's realizations, one message per (realization, step) with every
/// observable by name, and its blobs.
fn write_step_records(
    writer: &mut RunWriter,
    p: u32,
    point: &PointSpec,
    c: &Committed,
) -> Result<(), SinkError> {
    let obs = models::observables(point);
    let name = point.model.name();
    for (r, series) in &c.traces {
        let phys: Vec<(&str, Vec<f64>)> = series
            .iter()
            .map(|(o, v)| (obs[*o as usize].name, obs[*o as usize].physical(v)))
            .collect();
        let steps = phys.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
        for k in 0..steps {
            let record = StepRecord {
                realization: *r,
                step: k as u64,
                observables: phys
                    .iter()
                    .map(|(n, v)| ((*n).to_string(), v.get(k).copied().and_then(finite)))
                    .collect(),
            };
            writer.write_record(name, p, &point.label, k as u64, &PointRecord::Step(record))?;
        }
    }
    for b in &c.blobs {
        let blob = |reason: String| SinkError::Blob {
            model: name,
            realization: b.realization,
            reason,
        };
        let body = match point.model.blob_json(&b.bytes) {
            Ok(serde_json::Value::Object(m)) => m,
            Ok(_) => return Err(blob("not a JSON object".into())),
            Err(e) => return Err(blob(e.to_string())),
        };
        let record = SnapshotRecord {
            realization: b.realization,
            body,
            body_schema: point.model.blob_schema(),
        };
        writer.write_record(
            name,
            p,
            &point.label,
            b.step,
            &PointRecord::Snapshot(record),
        )?;
    }
    Ok(())
}

/// What `granular run` prints at the end.
pub struct Executed {
    /// Tables and timing, for the terminal.
    pub summary: String,
}

fn run_id() -> String {
    let nanos = proto::wire::unix_ns();
    format!("{}-{:x}", std::process::id(), nanos)
}

/// Runs `settings` over worker processes and writes the MCAP file.
pub fn execute(
    settings: &RunSettings,
    worker_exe: PathBuf,
    progress: &mut dyn Progress,
) -> Result<Executed, OutputError> {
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
    };
    let writer = RunWriter::create(&settings.out, &meta)?;
    drive(
        settings,
        writer,
        Restart::default(),
        &id,
        worker_exe,
        progress,
    )
}

/// What a resumed run keeps of the killed one.
#[derive(Default)]
struct Restart {
    units: Vec<crate::run::Restored>,
    checkpoints: Vec<CheckpointRecord>,
    progress: Vec<UnitProgress>,
}

/// Runs the units of `settings` not in `restored` over worker processes, logging to `writer`,
/// and finishes the file with the results.
fn drive(
    settings: &RunSettings,
    writer: RunWriter,
    restart: Restart,
    id: &str,
    worker_exe: PathBuf,
    progress: &mut dyn Progress,
) -> Result<Executed, OutputError> {
    let mut sink = McapSink {
        writer,
        started: Instant::now(),
        traces: settings.traces,
    };
    let mut hub = IpcHub::create(id, worker_exe, settings.workers as usize * 2 + 2)?;
    let options = RunOptions {
        workers: settings.workers,
        unit_size: settings.unit_size,
        traces: settings.traces,
        max_respawns: settings.workers * 2 + 2,
        shard: settings.shard.map(|s| (s.index, s.count)),
        restored: restart.units,
        restored_checkpoints: restart.checkpoints,
        restored_progress: restart.progress,
    };
    let result = crate::run::run(&settings.plan, &options, &mut hub, &mut sink, progress);
    drop(hub);
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            // keep what was committed readable
            let path = sink.writer.path().to_owned();
            let _ = sink.writer.finish();
            return Err(OutputError::RunFailed { path, source: e });
        }
    };
    let mut summary = write_results(
        &mut sink.writer,
        &settings.plan,
        &outcome.ensembles,
        &outcome.batches,
    )?;
    if let Some(s) = settings.shard {
        summary.push_str(&format!(
            "\nshard {} of {} (numbered from 0): merge the {} shard files with `granular merge`\n",
            s.index, s.count, s.count
        ));
    }
    let timing = outcome.timing.fields();
    sink.writer
        .write_metadata("timing", timing.iter().cloned().collect::<BTreeMap<_, _>>())?;
    sink.writer.finish()?;
    summary.push_str("\ntiming:\n");
    for (k, v) in &timing {
        summary.push_str(&format!("  {k:<22} {v}\n"));
    }
    Ok(Executed { summary })
}

/// Name of the metadata record a resumed run carries: `kept_units` (units kept from the
/// killed run), `killed_run_id`.
pub const RESUME_METADATA: &str = "resume";

/// `granular resume RUN.mcap`: continues a run whose coordinator was killed. The committed
/// units (those whose `/unit_sums` and `/units` records are both in the file) are kept with
/// their exact sums, step records, snapshots and traces; the other units run again from their
/// seeds; the finished file replaces RUN.mcap (written beside it as `RUN.mcap.resuming`, then
/// renamed: a resume killed in turn leaves RUN.mcap as it was). The result is bit-identical to
/// an uninterrupted run.
pub fn resume(
    path: &Path,
    worker_exe: PathBuf,
    quiet: bool,
    progress: &mut dyn Progress,
) -> Result<Executed, OutputError> {
    if !path.exists() {
        return Err(InputError(format!("{} does not exist", path.display())).into());
    }
    let file = read_run(path).map_err(|e| InputError(format!("{}: {e}", path.display())))?;
    if !file.sums.is_empty() {
        return Err(InputError(format!(
            "{} is a finished run: nothing to resume",
            path.display()
        ))
        .into());
    }
    let stored = StoredConfig::read(&file.meta.config).map_err(|source| OutputError::Config {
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
    };
    let tmp = PathBuf::from(format!("{}.resuming", path.display()));
    if tmp.exists() {
        std::fs::remove_file(&tmp).map_err(io_err(format!("removing {}", tmp.display())))?;
    }
    let id = run_id();
    let mut writer = RunWriter::create(&tmp, &file.meta)?;
    writer.copy_records(&file, &settings.plan, path)?;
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
        restored.push(crate::run::Restored {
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
    let mut done = drive(&settings, writer, restart, &id, worker_exe, progress)?;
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

/// Writes a finished run's results from its exact sums: per point and observable the
/// ensemble table, the exact sums ([`crate::mcaplog::SumsRecord`]) and the batch means.
/// Returns the terminal summary (ten sampled bins per curve).
pub fn write_results(
    writer: &mut RunWriter,
    plan: &Plan,
    ensembles: &[Vec<BinSums>],
    batches: &[Vec<Vec<BinSums>>],
) -> Result<String, McapLogError> {
    let mut summary = String::new();
    for (p, point) in plan.points.iter().enumerate() {
        for (o, obs) in models::observables(point).iter().enumerate() {
            let rows = report::rows(obs, &ensembles[p][o]);
            let mrows: Vec<EnsembleRow> = rows
                .iter()
                .map(|r| EnsembleRow {
                    axis: r.axis,
                    mean: r.mean,
                    sem: r.sem,
                    n: r.n,
                })
                .collect();
            writer.write_ensemble(p as u32, &point.label, obs.name, obs.axis_name, &mrows)?;
            writer.write_sums(&SumsRecord {
                point: p as u32,
                observable: obs.name.to_string(),
                ensemble: ensembles[p][o].clone(),
                batches: batches[p][o].clone(),
            })?;
            summary.push_str(&format!("\npoint {p}: {} — {}\n", point.label, obs.name));
            summary.push_str(&point_table(point, obs.axis_name, &rows));
        }
    }
    // batch means: independent sub-ensembles for honest fit uncertainties (`granular fit`)
    let mut batch_means = BTreeMap::new();
    for (p, point) in plan.points.iter().enumerate() {
        for (o, obs) in models::observables(point).iter().enumerate() {
            let curves: Vec<Vec<Option<f64>>> = batches[p][o]
                .iter()
                .map(|b| {
                    (0..b.len())
                        .map(|i| {
                            let m = obs.value(b.stats(i).mean);
                            m.is_finite().then_some(m)
                        })
                        .collect()
                })
                .collect();
            batch_means.insert(
                format!("p{p}/{}", obs.name),
                serde_json::to_string(&curves)?,
            );
        }
    }
    writer.write_metadata(BATCH_MEANS, batch_means)?;
    Ok(summary)
}

/// Ten sampled bins, with the z-score against the exact mean where the model knows one.
fn point_table(point: &PointSpec, axis_name: &str, rows: &[report::Row]) -> String {
    if point.model.exact_mean(0, 1.0).is_none() {
        return report::table(axis_name, rows, Some(10), None);
    }
    let exact = |r: &report::Row| match point.model.exact_mean(0, r.axis) {
        Some(e) => format!("{:+.2}", (r.mean - e) / r.sem),
        None => String::new(),
    };
    report::table(axis_name, rows, Some(10), Some(("z vs exact", &exact)))
}

/// `granular replay --json`: one replayed realization. Fields in alphabetical order (the
/// document's order since it was first printed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayDocument {
    /// The replay's digest, 16 lowercase hex digits; `null` when only `steps` steps were
    /// re-run.
    pub digest: Option<String>,
    /// The point's label.
    pub label: String,
    /// The digest logged in the file, 16 lowercase hex digits.
    pub logged_digest: String,
    /// Whether the replay reproduces the file (digest, or every re-run step's values).
    pub matches: bool,
    /// With `--steps`: each value that differs from the file's step records.
    pub mismatches: Vec<String>,
    /// The point index.
    pub point: u32,
    /// The realization index.
    pub realization: u64,
    /// The re-run series, one per observable.
    pub series: Vec<ReplaySeries>,
    /// Steps re-run (`--steps`), or `null` for the whole realization.
    pub steps: Option<u64>,
}

/// One observable's series of a [`ReplayDocument`] (non-finite values as `null`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplaySeries {
    /// The bin positions (or step indices).
    pub axis: Vec<Option<f64>>,
    /// The axis' name (`t`, `theta`, `tap`).
    pub axis_name: String,
    /// The observable's name.
    pub observable: String,
    /// The realization's values, in the observable's physical unit.
    pub values: Vec<Option<f64>>,
}

/// `granular inspect --json`: the [`crate::mcaplog::RunDocument`] of `scripts/read_run.py
/// --json` plus completeness, unit count and metadata. Fields in alphabetical order (the
/// document's order since it was first printed; the scripts read it by name).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectDocument {
    /// Checkpoints of realizations in progress in the file (`/checkpoint`).
    pub checkpoints: usize,
    /// Whether the file was finished (false: cut short by a kill).
    pub complete: bool,
    /// The run's validated config.
    pub config: serde_json::Value,
    /// Every metadata record by name (`timing`, `resume`, `merge`, `fits`, …), except `run`
    /// (its fields are `config` and the run's identity) and `batch_means`.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The ensemble series, sorted by (point, observable).
    pub points: Vec<SeriesDocument>,
    /// Units committed.
    pub units: usize,
}

/// A run file opened for `inspect` and `replay`.
pub struct RunView {
    /// What the file holds.
    pub file: RunFile,
    /// The plan it was run with.
    pub plan: Plan,
}

/// One replayed realization.
pub struct Replay {
    /// Point index.
    pub point: u32,
    /// Point label.
    pub label: String,
    /// Realization index.
    pub realization: u64,
    /// Digest logged in the file.
    pub logged: u64,
    /// Digest of the replay (`None` when only the first `steps` steps were re-run).
    pub digest: Option<u64>,
    /// Steps re-run, when not the whole realization.
    pub steps: Option<u64>,
    /// Values of the re-run steps that differ from the file's step records.
    pub mismatches: Vec<String>,
    /// Per observable: name, axis name, axis, values.
    pub series: Vec<(String, String, Vec<f64>, Vec<f64>)>,
}

impl Replay {
    /// Whether the replay reproduces the logged digest.
    pub fn matches(&self) -> bool {
        match self.digest {
            Some(d) => d == self.logged,
            None => self.mismatches.is_empty(),
        }
    }

    /// The `replay --json` document.
    pub fn document(&self) -> ReplayDocument {
        ReplayDocument {
            digest: self.digest.map(|d| format!("{d:016x}")),
            label: self.label.clone(),
            logged_digest: format!("{:016x}", self.logged),
            matches: self.matches(),
            mismatches: self.mismatches.clone(),
            point: self.point,
            realization: self.realization,
            series: self
                .series
                .iter()
                .map(|(name, axis_name, axis, values)| ReplaySeries {
                    axis: axis.iter().map(|&x| finite(x)).collect(),
                    axis_name: axis_name.clone(),
                    observable: name.clone(),
                    values: values.iter().map(|&x| finite(x)).collect(),
                })
                .collect(),
            steps: self.steps,
        }
    }

    /// Text form.
    pub fn describe(&self) -> String {
        let verdict = if self.matches() { "ok" } else { "MISMATCH" };
        let mut s = match (self.digest, self.steps) {
            (Some(d), _) => format!(
                "point {} ({}), realization {}\ndigest {d:016x} (file: {:016x}) {verdict}\n",
                self.point, self.label, self.realization, self.logged
            ),
            (None, k) => format!(
                "point {} ({}), realization {}\nfirst {} steps against the file's records: {verdict}\n",
                self.point,
                self.label,
                self.realization,
                k.unwrap_or(0)
            ),
        };
        for (name, axis_name, axis, values) in &self.series {
            s.push_str(&format!("\n{name}\n{axis_name:>14} {:>20}\n", "value"));
            for (a, v) in axis.iter().zip(values) {
                s.push_str(&format!("{a:>14.6e} {v:>20.15}\n"));
            }
        }
        s
    }
}

impl RunView {
    /// Reads a run file (also one cut short).
    pub fn open(path: &Path) -> Result<Self, OutputError> {
        if !path.exists() {
            return Err(InputError(format!("{} does not exist", path.display())).into());
        }
        let file = read_run(path).map_err(|source| OutputError::Read {
            path: path.to_owned(),
            source,
        })?;
        let plan = StoredConfig::read(&file.meta.config)
            .map_err(|source| OutputError::Config {
                path: path.to_owned(),
                field: "config",
                source,
            })?
            .plan;
        Ok(Self { file, plan })
    }

    /// The ensemble series of `observable` at `point`.
    pub fn series(
        &self,
        point: usize,
        observable: &str,
    ) -> Option<&crate::mcaplog::EnsembleSeries> {
        self.file
            .ensembles
            .iter()
            .find(|e| e.point as usize == point && e.observable == observable)
    }

    /// The `inspect --json` document.
    pub fn document(&self) -> InspectDocument {
        let run = self.file.inspect_json();
        InspectDocument {
            checkpoints: self.file.checkpoints.len(),
            complete: self.file.complete,
            config: run.config,
            metadata: self
                .file
                .metadata
                .iter()
                .filter(|(k, _)| *k != "run" && *k != BATCH_MEANS)
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
            points: run.points,
            units: self.file.units.len(),
        }
    }

    /// `inspect` text: config, points, full ensemble tables.
    pub fn describe(&self) -> String {
        let m = &self.file.meta;
        let mut s = format!(
            "run {} (granular {}, protocol {}), master seed {}\n{}\ncommand: {}\nunits committed: {}\n",
            m.run_id,
            m.program_version,
            m.protocol_version,
            m.master_seed,
            if self.file.complete {
                "complete"
            } else {
                "INCOMPLETE (file cut short)"
            },
            m.command_line,
            self.file.units.len()
        );
        if !self.file.checkpoints.is_empty() {
            s.push_str(&format!(
                "checkpoints of realizations in progress: {}\n",
                self.file.checkpoints.len()
            ));
        }
        s.push_str("\npoints:\n");
        for (i, p) in self.plan.points.iter().enumerate() {
            s.push_str(&format!(
                "  {i}: {} — {} realizations, {}\n      {}\n",
                p.label,
                p.realizations,
                match &p.bins {
                    Some(b) => format!("{} bins on [{}, {}]", b.count, b.t_min, b.t_max),
                    None => "one value per step".to_string(),
                },
                serde_json::to_string(&p.model).unwrap_or_default()
            ));
        }
        for e in &self.file.ensembles {
            let rows: Vec<report::Row> = e
                .rows
                .iter()
                .map(|r| report::Row {
                    axis: r.axis,
                    mean: r.mean,
                    sem: r.sem,
                    n: r.n,
                })
                .collect();
            s.push_str(&format!(
                "\npoint {}: {} — {}\n",
                e.point, e.label, e.observable
            ));
            s.push_str(&report::table(&e.axis_name, &rows, None, None));
        }
        if let Some(t) = self.file.metadata.get("timing") {
            s.push_str("\ntiming:\n");
            for (k, v) in t {
                s.push_str(&format!("  {k:<22} {v}\n"));
            }
        }
        s
    }

    /// Re-runs one realization and compares its digest with the file's; with `steps`, re-runs
    /// only its first `steps` steps (records 0..=steps) and compares them with the file's step
    /// records, value by value.
    pub fn replay(
        &self,
        point: u32,
        realization: u64,
        steps: Option<u64>,
    ) -> Result<Replay, OutputError> {
        let spec = self.plan.points.get(point as usize).ok_or_else(|| {
            InputError(format!(
                "--point {point} does not exist (the run has points 0..{})",
                self.plan.points.len()
            ))
        })?;
        if realization >= spec.realizations {
            return Err(InputError(format!(
                "--realization {realization} does not exist (point {point} has 0..{})",
                spec.realizations
            ))
            .into());
        }
        let logged = self
            .file
            .units
            .iter()
            .find(|u| {
                u.point == point
                    && (u.first_realization..u.first_realization + u.realizations)
                        .contains(&realization)
            })
            .map(|u| u.digests[(realization - u.first_realization) as usize])
            .ok_or(OutputError::NotCommitted { point, realization })?;
        let mut out = SeriesVec::default();
        let obs = models::observables(spec);
        let (digest, mismatches) = match steps {
            None => (
                Some(worker::service::run_with_digest(
                    &self.plan,
                    point as usize,
                    realization,
                    &mut out,
                )?),
                Vec::new(),
            ),
            Some(k) => {
                if !spec.model.step_records() {
                    return Err(InputError(format!(
                        "--steps: the {} model has no step records; replay the whole realization",
                        spec.model.name()
                    ))
                    .into());
                }
                let rng = models::realization_rng(&self.plan, spec, realization);
                spec.model
                    .run_steps(spec.bins.as_ref(), rng, k + 1, &mut out)?;
                (None, self.step_mismatches(point, realization, &obs, &out))
            }
        };
        let series = out
            .0
            .iter()
            .map(|(o, values)| {
                let ob = &obs[*o as usize];
                let phys = ob.physical(values);
                (
                    ob.name.to_string(),
                    ob.axis_name.to_string(),
                    ob.axis.clone(),
                    phys,
                )
            })
            .collect();
        Ok(Replay {
            point,
            label: spec.label.clone(),
            realization,
            logged,
            digest,
            steps,
            mismatches,
            series,
        })
    }

    /// Where a re-run's values differ from the file's step records of the same realization.
    fn step_mismatches(
        &self,
        point: u32,
        realization: u64,
        obs: &[models::Observable],
        out: &SeriesVec,
    ) -> Vec<String> {
        let mut bad = Vec::new();
        for (o, values) in &out.0 {
            let ob = &obs[*o as usize];
            for (k, x) in ob.physical(values).iter().enumerate() {
                let stored = self.file.records.iter().find(|r| {
                    r.point == point
                        && r.kind == "step"
                        && r.value["realization"] == realization
                        && r.value["step"] == k as u64
                });
                let y = stored.and_then(|r| r.value[ob.name].as_f64());
                if y.map(f64::to_bits) != Some(x.to_bits()) {
                    bad.push(format!("{} at step {k}: replay {x}, file {y:?}", ob.name));
                }
            }
        }
        bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(v: &serde_json::Value) -> Vec<&str> {
        v.as_object()
            .expect("an object")
            .keys()
            .map(String::as_str)
            .collect()
    }

    /// The `--json` documents the scripts read (`read_run.py`, `tapping_table.py`, the bench
    /// scripts): their field names, in their printed order.
    #[test]
    fn json_documents_keep_their_field_names_and_order() {
        let series = SeriesDocument {
            axis: vec![Some(1.0), None],
            axis_name: "t".into(),
            label: "gamma=1".into(),
            mean: vec![Some(0.5), Some(0.25)],
            n: vec![3, 3],
            observable: "density".into(),
            point: 0,
            sem: vec![None, Some(0.1)],
        };
        let inspect = InspectDocument {
            checkpoints: 1,
            complete: false,
            config: serde_json::json!({"plan": {}}),
            metadata: BTreeMap::from([("timing".to_string(), BTreeMap::new())]),
            points: vec![series],
            units: 2,
        };
        let text = serde_json::to_string(&inspect).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            keys(&v),
            [
                "checkpoints",
                "complete",
                "config",
                "metadata",
                "points",
                "units"
            ]
        );
        assert_eq!(
            keys(&v["points"][0]),
            [
                "axis",
                "axis_name",
                "label",
                "mean",
                "n",
                "observable",
                "point",
                "sem"
            ]
        );
        assert!(
            text.contains(r#""axis":[1.0,null]"#),
            "non-finite as null: {text}"
        );
        // a serde_json map sorts its keys: the typed document prints as the untyped one did
        assert_eq!(text, serde_json::to_string(&v).unwrap());

        let replay = Replay {
            point: 1,
            label: "p".into(),
            realization: 5,
            logged: 0xabc,
            digest: Some(0xabc),
            steps: None,
            mismatches: Vec::new(),
            series: vec![("density".into(), "t".into(), vec![1.0], vec![f64::NAN])],
        };
        let text = serde_json::to_string(&replay.document()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(text, serde_json::to_string(&v).unwrap());
        assert_eq!(v["digest"], "0000000000000abc");
        assert_eq!(v["matches"], true);
        assert_eq!(v["series"][0]["values"][0], serde_json::Value::Null);
        assert_eq!(
            keys(&v["series"][0]),
            ["axis", "axis_name", "observable", "values"]
        );
    }
}
