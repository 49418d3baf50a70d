//! What `granular run`, `resume` and `merge` share: a run's settings ([`RunSettings`]), its
//! iceoryx2 services, the run loop driven with the MCAP file as its result sink ([`drive`]),
//! the results written when it ends ([`write_results`]), and what is printed of them
//! ([`Executed`], [`RunDone`], [`target_summary`]). A leaf of `ops`: it uses no operation.

use crate::ops::ensemble_table as report;
use crate::ops::error::OpError;
use crate::runtime::ledger::Committed;
use crate::runtime::run_loop::Progress;
use crate::runtime::run_loop::ResultSink;
use crate::runtime::run_loop::RunOptions;
use crate::runtime::run_loop::SinkError;
use crate::runtime::transport::IpcHub;
use runfile::config::StoredConfig;
use runfile::domain::accumulate::BinSums;
use runfile::domain::input::InputError;
use runfile::error::McapLogError;
use runfile::records::CheckpointRecord;
use runfile::records::EnsembleRow;
use runfile::records::PointRecord;
use runfile::records::SnapshotRecord;
use runfile::records::StepRecord;
use runfile::records::SumsRecord;
use runfile::records::UnitProgress;
use runfile::records::UnitRecord;
use runfile::records::UnitSumsRecord;
use runfile::records::finite;
use runfile::writer::RunWriter;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;
use worker::models::{self};
use worker::models::{Plan, PointSpec};

/// A validated run.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// What every worker needs.
    pub plan: Plan,
    /// Worker processes.
    pub workers: u32,
    /// Realizations per unit.
    pub unit_size: u64,
    /// Output file.
    pub out: PathBuf,
    /// Overwrite an existing output.
    pub force: bool,
    /// Store traces.
    pub traces: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Run only this shard of the run's realizations.
    pub shard: Option<runfile::domain::shard::Shard>,
    /// Stop each point at this standard error (`--target-sem`); the points' realizations
    /// are then caps.
    pub target: Option<runfile::domain::target::TargetSem>,
    /// When a silent worker that holds work is killed and replaced (`--stall-timeout`; not
    /// stored: it does not change the results).
    pub stall: crate::runtime::watchdog::StallLimit,
}

impl RunSettings {
    /// What the run's file stores of these settings.
    pub fn stored(&self) -> StoredConfig {
        StoredConfig {
            plan: self.plan.clone(),
            shard: self.shard,
            target: self.target.clone(),
            traces: self.traces,
            unit_size: self.unit_size,
            workers: self.workers,
        }
    }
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

    fn worker_event(&mut self, e: &runfile::records::WorkerEvent) -> Result<(), SinkError> {
        let t = self.started.elapsed().as_nanos() as u64;
        self.writer.write_worker_event(e, t)?;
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
    /// Tables, for the terminal.
    pub summary: String,
    /// The timing report (`granular run --timing` prints it; the file's `timing` metadata).
    pub timing: Vec<(String, String)>,
    /// What `--json` prints.
    pub document: RunDone,
}

/// `granular run --json` and `granular resume --json`: what was written, where, how long.
/// Fields in alphabetical order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunDone {
    /// The run file written (finished).
    pub file: PathBuf,
    /// Parameter points.
    pub points: usize,
    /// Realizations in the file, all points (for a `--target-sem` run, those it kept).
    pub realizations: u64,
    /// The run file's state: `finished`.
    pub state: runfile::state::RunState,
    /// The timing report (the file's `timing` metadata), by field.
    pub timing: BTreeMap<String, String>,
    /// Wall time of the run loop, seconds.
    pub wall_s: f64,
}

impl Executed {
    /// The timing report as the terminal shows it (`--timing`).
    pub fn timing_text(&self) -> String {
        let mut s = String::from("\ntiming:\n");
        for (k, v) in &self.timing {
            s.push_str(&format!("  {k:<22} {v}\n"));
        }
        s
    }
}

pub(crate) fn run_id() -> String {
    let nanos = proto::wire::unix_ns();
    format!("{}-{:x}", std::process::id(), nanos)
}

/// The run's iceoryx2 services (for `workers` workers and their replacements), in the IPC
/// directory (`GRANULAR_IPC_ROOT`, else iceoryx2's): one that cannot be created or written is
/// bad input, named with the OS's reason.
pub(crate) fn services(id: &str, worker_exe: PathBuf, workers: u32) -> Result<IpcHub, OpError> {
    let config = worker::service::ipc_config().map_err(|e| InputError(e.to_string()))?;
    let root = PathBuf::from(config.global.root_path().to_string());
    let what = format!(
        "the shared-memory directory {} (set {} to move it)",
        root.display(),
        worker::service::IPC_ROOT_ENV
    );
    std::fs::create_dir_all(&root)
        .map_err(|e| InputError(format!("{what}: cannot create it ({e})")))?;
    runfile::domain::input::check_writable(&root, &what)?;
    IpcHub::create(id, worker_exe, workers as usize * 2 + 2).map_err(|e| match e {
        crate::runtime::transport::TransportError::Ipc(cause) => InputError(format!(
            "{what}: iceoryx2 cannot create the run's services ({cause})"
        ))
        .into(),
        e => e.into(),
    })
}

/// What a resumed run keeps of the killed one.
#[derive(Default)]
pub(crate) struct Restart {
    pub(crate) units: Vec<crate::runtime::run_loop::Restored>,
    pub(crate) checkpoints: Vec<CheckpointRecord>,
    pub(crate) progress: Vec<UnitProgress>,
}

/// Runs the units of `settings` not in `restored` over worker processes, logging to `writer`,
/// and finishes the file with the results.
pub(crate) fn drive(
    settings: &RunSettings,
    writer: RunWriter,
    restart: Restart,
    mut hub: IpcHub,
    progress: &mut dyn Progress,
) -> Result<Executed, OpError> {
    let mut sink = McapSink {
        writer,
        started: Instant::now(),
        traces: settings.traces,
    };
    let options = RunOptions {
        workers: settings.workers,
        unit_size: settings.unit_size,
        traces: settings.traces,
        max_respawns: settings.workers * 2 + 2,
        shard: settings.shard.map(|s| (s.index, s.count)),
        restored: restart.units,
        restored_checkpoints: restart.checkpoints,
        restored_progress: restart.progress,
        target: settings.target.clone(),
        stall: settings.stall,
    };
    let result =
        crate::runtime::run_loop::run(&settings.plan, &options, &mut hub, &mut sink, progress);
    drop(hub);
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            // keep what was committed readable (a resume's `.resuming` file is picked up by
            // the next resume of the run's file, which the message names)
            let _ = sink.writer.finish();
            if let crate::runtime::run_loop::RunError::Transport(
                crate::runtime::transport::TransportError::Interrupted { signal },
            ) = e
            {
                return Err(OpError::Interrupted {
                    path: settings.out.clone(),
                    signal,
                });
            }
            return Err(OpError::RunFailed {
                path: settings.out.clone(),
                source: e,
            });
        }
    };
    let path = settings.out.clone();
    let finishing = |source| OpError::Finishing {
        path: path.clone(),
        source,
    };
    let mut summary = write_results(
        &mut sink.writer,
        &settings.plan,
        &outcome.ensembles,
        &outcome.batches,
    )
    .map_err(finishing)?;
    for t in &outcome.target {
        sink.writer.write_target(t).map_err(finishing)?;
    }
    if !outcome.target.is_empty() {
        summary.push_str(&target_summary(&outcome.target));
    }
    if let Some(s) = settings.shard {
        summary.push_str(&format!(
            "\nshard {} of {} (numbered from 0): merge the {} shard files with `granular merge`\n",
            s.index, s.count, s.count
        ));
    }
    let timing = outcome.timing.fields();
    sink.writer
        .write_metadata("timing", timing.iter().cloned().collect::<BTreeMap<_, _>>())
        .map_err(finishing)?;
    sink.writer.finish().map_err(finishing)?;
    let realizations = match outcome.target.is_empty() {
        true => outcome
            .ensembles
            .iter()
            .map(|p| {
                p.first()
                    .map_or(0, |s| s.n.iter().copied().max().unwrap_or(0))
            })
            .sum(),
        false => outcome.target.iter().map(|t| t.realizations).sum(),
    };
    let document = RunDone {
        file: settings.out.clone(),
        points: settings.plan.points.len(),
        realizations,
        state: runfile::state::RunState::Finished,
        timing: timing.iter().cloned().collect(),
        wall_s: outcome.timing.wall.as_secs_f64(),
    };
    Ok(Executed {
        summary,
        timing,
        document,
    })
}

/// Writes a finished run's results from its exact sums: per point and observable the
/// ensemble table, the exact sums ([`runfile::records::SumsRecord`]) and the batch means.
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
            let mrows: Vec<EnsembleRow> = rows.iter().copied().map(EnsembleRow::from).collect();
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

/// Where the points of a `--target-sem` run stopped, for the terminal (`run`, `inspect`).
pub fn target_summary(records: &[runfile::records::TargetRecord]) -> String {
    let mut s = String::new();
    if let Some(t) = records.first() {
        match (&t.fit, t.target_sem) {
            (Some(_), _) => s.push_str(&format!(
                "\ntarget: Mittag-Leffler fit of {} (68 % half-widths)\n",
                t.observable
            )),
            (None, sem) => s.push_str(&format!(
                "\ntarget: largest sem of {} over its bins ≤ {}\n",
                t.observable,
                sem.map_or_else(|| "?".into(), |v| format!("{v:e}"))
            )),
        }
    }
    for t in records {
        let reached = match &t.fit {
            Some(params) => params
                .iter()
                .map(|p| {
                    format!(
                        "{} {} ({}, ±{} of ±{}{})",
                        p.name,
                        p.value
                            .map_or_else(|| "?".to_string(), |v| format!("{v:.5}")),
                        p.status,
                        p.half_width
                            .map_or_else(|| "?".to_string(), |v| format!("{v:.4}")),
                        p.allowed
                            .map_or_else(|| "?".to_string(), |v| format!("{v:.4}")),
                        if p.met { ", met" } else { "" }
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            None => format!(
                "sem {}",
                t.sem
                    .map_or_else(|| "unknown".to_string(), |v| format!("{v:.4e}"))
            ),
        };
        s.push_str(&format!(
            "  point {}: {} — {} of {} realizations ({} units), {reached} {}\n",
            t.point,
            t.label,
            t.realizations,
            t.cap,
            t.units,
            if t.reached {
                "— target reached"
            } else {
                "— target NOT reached: the cap came first"
            }
        ));
    }
    s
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
