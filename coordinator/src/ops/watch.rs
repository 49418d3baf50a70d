//! `granular watch RUN.mcap`: a run followed while it is written. Each look reads the file up
//! to its last whole chunk (as `inspect` reads a file cut short) and builds, per point, the
//! realizations done of those planned, an ETA, and the ensemble curve of the main observable
//! from the exact per-unit sums already in the file (`/unit_sums` of the committed units): the
//! numbers `inspect` would print had the run stopped there. A finished file shows its own
//! ensembles (what `inspect` prints). With an HTML directory, the report's figures of that
//! partial run ([`crate::ops::report`]) and an `index.html` that reloads itself.
//!
//! Watching never takes the run's lock ([`runfile::lock`]): it reads the holder's pid
//! from the lock file, which tells a live run (its holder alive) from a killed one (the file
//! unfinished, its holder gone). While a `resume` runs, its `RUN.mcap.resuming` is followed.

use crate::ops::ensemble_table as table;
use crate::ops::report::ReportError;
use crate::runtime::ledger::shard_block;
use runfile::config::StoredConfig;
use runfile::domain::input::InputError;
use runfile::domain::target::TargetSem;
use runfile::error::McapLogError;
use runfile::lock::live_holder;
use runfile::reader::{RunFile, read_run};
use runfile::records::{EnsembleRow, TargetRecord, WorkerEvent, WorkerEventKind, finite};
use runfile::view::RunView;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `granular watch` follows.
#[derive(Debug, Clone)]
pub struct WatchOptions {
    /// The run file.
    pub run: PathBuf,
    /// Write the partial run's report figures and a self-reloading `index.html` here (an
    /// existing directory; its files are replaced at every look).
    pub html: Option<PathBuf>,
    /// Seconds between looks (the page reloads at this interval).
    pub every: f64,
    /// The models' reports, whose figures the page shows (`cli::models::REPORTS`).
    pub reports: &'static [crate::ops::report::ModelReport],
}

/// Why a look failed.
#[derive(Debug, thiserror::Error)]
pub enum WatchError {
    /// Bad input (no such file, no such directory): exit 2.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The file could not be read as a run file.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: McapLogError,
    },
    /// The run config in the file does not decode.
    #[error("{}: the run config does not decode: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// Building the report's figures failed.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// Writing the page or a figure failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}

impl WatchError {
    /// Whether this is bad input (exit 2): also a file that is not a readable run file (no
    /// run writes it: random bytes, an empty file, a directory, a damaged file), as `inspect`
    /// and `resume` say.
    pub fn is_input(&self) -> bool {
        match self {
            WatchError::Input(_) | WatchError::Read { .. } | WatchError::Config { .. } => true,
            WatchError::Report(e) => e.is_input(),
            _ => false,
        }
    }
}

pub use runfile::state::RunState;

/// One look at a run: `granular watch --json` prints one per line. Fields in alphabetical
/// order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WatchDocument {
    /// Realizations done, all points.
    pub done: u64,
    /// Seconds until the planned realizations are done at the rate seen so far (`null`
    /// while unknown; 0 once finished). For a `--target-sem` run, until its caps: an upper
    /// bound.
    pub eta_s: Option<f64>,
    /// The pid of the live coordinator (or resume), if any.
    pub holder: Option<u32>,
    /// Realizations' worth of work in progress not yet in `done`: each replica in progress by
    /// the part of its steps checkpointed, each unit in progress by its completed realizations
    /// (`--checkpoint-every`). The rate and the ETA count it.
    pub in_progress: f64,
    /// Realizations planned, all points (caps for a `--target-sem` run).
    pub planned: u64,
    /// Per point.
    pub points: Vec<WatchPoint>,
    /// Realizations per second, as seen.
    pub rate: Option<f64>,
    /// The file read (the run file, or the `.resuming` file of a resume in progress).
    pub source: String,
    /// Running, interrupted or finished ([`runfile::state`]).
    pub state: RunState,
    /// The target of a `--target-sem` run.
    pub target: Option<TargetSem>,
    /// Where a finished `--target-sem` run's points stopped.
    pub target_stops: Vec<TargetRecord>,
    /// Workers that stalled (killed and replaced) or died, in order.
    pub worker_events: Vec<WorkerEvent>,
}

/// One point of a [`WatchDocument`]: progress, and the curve of the main observable in the
/// form of an `inspect --json` series (non-finite floats as `null`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WatchPoint {
    /// Bin positions.
    pub axis: Vec<Option<f64>>,
    /// The axis' name.
    pub axis_name: String,
    /// Realizations committed.
    pub done: u64,
    /// Seconds until the point's planned realizations are done (the points are run in order).
    pub eta_s: Option<f64>,
    /// The point's realizations' worth of work in progress (as [`WatchDocument::in_progress`]).
    pub in_progress: f64,
    /// The point's label.
    pub label: String,
    /// The largest standard error over the bins (`null` while a bin has fewer than two
    /// values).
    pub max_sem: Option<f64>,
    /// Ensemble mean per bin.
    pub mean: Vec<Option<f64>>,
    /// Values per bin.
    pub n: Vec<u64>,
    /// The observable shown: the target's, else the model's first relaxing one.
    pub observable: String,
    /// Realizations planned (the cap of a `--target-sem` run).
    pub planned: u64,
    /// The point.
    pub point: u32,
    /// Standard error of the mean per bin.
    pub sem: Vec<Option<f64>>,
}

/// Follows one run file: each [`Watcher::look`] reads it again; the rate (and so the ETA) is
/// measured between looks.
pub struct Watcher {
    options: WatchOptions,
    first: Option<(Instant, f64)>,
}

/// A look: the document and the run as a partial view (its ensembles from the unit sums).
pub struct Look {
    /// What to print.
    pub document: WatchDocument,
    /// The partial run, as `report` reads it (`None` while the file is not readable yet).
    pub view: Option<RunView>,
}

impl Watcher {
    /// A watcher of `options.run`; fails (bad input) when there is no such file and no live
    /// run about to write it, or no `--html` directory.
    pub fn new(options: WatchOptions) -> Result<Self, WatchError> {
        if !options.run.exists() && live_holder(&options.run).is_none() {
            return Err(InputError(format!("{} does not exist", options.run.display())).into());
        }
        if let Some(d) = &options.html
            && !d.is_dir()
        {
            return Err(InputError(format!(
                "--html {}: no such directory (create it first)",
                d.display()
            ))
            .into());
        }
        Ok(Self {
            options,
            first: None,
        })
    }

    /// Reads the file once more, and writes the page when asked to.
    pub fn look(&mut self) -> Result<Look, WatchError> {
        let run = &self.options.run;
        // the holder before the file: a file read unfinished after its holder was seen alive
        // is live (a run finishes its file before it lets go of the lock)
        let holder = live_holder(run);
        let resuming = PathBuf::from(format!("{}.resuming", run.display()));
        let source = if holder.is_some() && resuming.exists() {
            resuming
        } else {
            run.clone()
        };
        let file = match read_run(&source) {
            Ok(f) => f,
            // a run just starting: its lock is taken before its file is written
            Err(_) if holder.is_some() => {
                return Ok(Look {
                    document: self.empty(holder, &source),
                    view: None,
                });
            }
            Err(source_err) => {
                return Err(WatchError::Read {
                    path: source,
                    source: source_err,
                });
            }
        };
        let stored = StoredConfig::read(&file.meta.config).map_err(|e| WatchError::Config {
            path: source.clone(),
            source: e,
        })?;
        let view = RunView::new(file, stored.plan.clone(), holder);
        let state = view.state;
        let document = self.document(&view, &stored, state, holder, &source);
        if let Some(dir) = &self.options.html {
            write_page(&view, dir, &source, state, &self.options)?;
        }
        Ok(Look {
            document,
            view: Some(view),
        })
    }

    fn empty(&self, holder: Option<u32>, source: &Path) -> WatchDocument {
        WatchDocument {
            done: 0,
            eta_s: None,
            holder,
            in_progress: 0.0,
            planned: 0,
            points: Vec::new(),
            rate: None,
            source: source.display().to_string(),
            state: RunState::Running,
            target: None,
            target_stops: Vec::new(),
            worker_events: Vec::new(),
        }
    }

    fn document(
        &mut self,
        view: &RunView,
        stored: &StoredConfig,
        state: RunState,
        holder: Option<u32>,
        source: &Path,
    ) -> WatchDocument {
        let plan = &view.plan;
        let file = &view.file;
        let done = committed_per_point(file, plan.points.len());
        let planned: Vec<u64> = plan
            .points
            .iter()
            .map(|p| match stored.shard {
                Some(s) => {
                    let b = shard_block(p.realizations, s.index, s.count);
                    b.end - b.start
                }
                None => p.realizations,
            })
            .collect();
        let total_done: u64 = done.iter().sum();
        let total_planned: u64 = planned.iter().sum();
        // the work of realizations and units in progress, from their checkpoints
        let partial = in_progress(file, plan);
        let progress = total_done as f64 + partial.iter().sum::<f64>();
        let now = Instant::now();
        let finished = state == RunState::Finished;
        let wall = file
            .metadata
            .get("timing")
            .and_then(|t| t.get("wall_s"))
            .and_then(|w| w.parse::<f64>().ok());
        let rate = match self.first {
            // a finished run's own rate (its timing)
            _ if finished => wall.filter(|w| *w > 0.0).map(|w| total_done as f64 / w),
            None => {
                self.first = Some((now, progress));
                rate_since_start(&file.meta.started, progress)
            }
            Some((t0, d0)) => {
                let dt = now.duration_since(t0).as_secs_f64();
                if dt > 0.5 && progress > d0 {
                    Some((progress - d0) / dt)
                } else {
                    rate_since_start(&file.meta.started, progress)
                }
            }
        };
        let finished = state == RunState::Finished;
        // a target run's stopped points plan no more
        let stopped: Vec<bool> = (0..plan.points.len())
            .map(|p| file.target.iter().any(|t| t.point as usize == p))
            .collect();
        // nothing runs an interrupted run: no rate, no ETA
        let rate = rate.filter(|_| state != RunState::Interrupted);
        let eta = |remaining: f64| -> Option<f64> {
            if finished || remaining <= 0.0 {
                Some(0.0)
            } else if state == RunState::Interrupted {
                None
            } else {
                rate.filter(|r| *r > 0.0).map(|r| remaining / r)
            }
        };
        let mut before = 0.0f64;
        let mut points = Vec::new();
        for (p, point) in plan.points.iter().enumerate() {
            let name = main_observable(point, stored.target.as_ref());
            let series = view.series(p, &name);
            let rows = series.map(|s| s.rows.as_slice()).unwrap_or(&[]);
            let obs = worker::models::observables(point);
            let max_sem = obs
                .iter()
                .position(|o| o.name == name)
                .and_then(|_| largest_sem(rows));
            // a target run's point needs what its error says, within its cap
            let remaining = match &stored.target {
                _ if stopped[p] => 0,
                Some(t) => t.remaining(done[p], planned[p], max_sem),
                None => planned[p].saturating_sub(done[p]),
            };
            before += (remaining as f64 - partial[p]).max(0.0);
            points.push(WatchPoint {
                axis: rows.iter().map(|r| finite(r.axis)).collect(),
                axis_name: series.map(|s| s.axis_name.clone()).unwrap_or_default(),
                done: done[p],
                eta_s: eta(before),
                in_progress: partial[p],
                label: point.label.clone(),
                max_sem,
                mean: rows.iter().map(|r| finite(r.mean)).collect(),
                n: rows.iter().map(|r| r.n).collect(),
                observable: name,
                planned: planned[p],
                point: p as u32,
                sem: rows.iter().map(|r| finite(r.sem)).collect(),
            });
        }
        WatchDocument {
            done: total_done,
            eta_s: eta(before),
            holder,
            in_progress: partial.iter().sum(),
            planned: total_planned,
            points,
            rate,
            source: source.display().to_string(),
            state,
            target: stored.target.clone(),
            target_stops: file.target.clone(),
            worker_events: file.worker_events.clone(),
        }
    }
}

/// The largest finite sem of a curve's rows that hold values; `None` if a bin holds a single
/// value (as [`crate::runtime::target::max_sem`] decides).
fn largest_sem(rows: &[EnsembleRow]) -> Option<f64> {
    let mut max: Option<f64> = None;
    for r in rows.iter().filter(|r| r.n > 0) {
        if r.n < 2 || !r.sem.is_finite() {
            return None;
        }
        max = Some(max.map_or(r.sem, |m: f64| m.max(r.sem)));
    }
    max
}

/// Realizations per second since the run's start (its `run` metadata, unix ns).
fn rate_since_start(started: &str, done: f64) -> Option<f64> {
    let started: u64 = started.parse().ok()?;
    let dt = proto::wire::unix_ns().checked_sub(started)? as f64 * 1e-9;
    (dt > 0.0 && done > 0.0).then(|| done / dt)
}

/// Per point, the realizations' worth of work in progress that the file records but no
/// committed unit holds: each realization's latest checkpoint (its steps over the point's, a
/// tapping replica at tap 40 of 400 counting 0.1) and each unit's latest progress record (its
/// completed realizations).
fn in_progress(file: &RunFile, plan: &worker::models::Plan) -> Vec<f64> {
    let committed = |point: u32, r: u64| {
        file.units.iter().any(|u| {
            u.point == point
                && (u.first_realization..u.first_realization + u.realizations).contains(&r)
        })
    };
    let mut steps: std::collections::BTreeMap<(u32, u64), u64> = Default::default();
    for c in &file.checkpoints {
        if !committed(c.point, c.realization) {
            let s = steps.entry((c.point, c.realization)).or_default();
            *s = (*s).max(c.step);
        }
    }
    let mut units: std::collections::BTreeMap<(u32, u64), u64> = Default::default();
    for u in &file.unit_progress {
        if !committed(u.point, u.first_realization) {
            let n = units.entry((u.point, u.first_realization)).or_default();
            *n = (*n).max(u.next_realization - u.first_realization);
        }
    }
    let mut out = vec![0.0; plan.points.len()];
    for ((p, _), step) in steps {
        let Some(point) = plan.points.get(p as usize) else {
            continue;
        };
        // the steps of a realization: its first observable's bins, step 0 included
        let bins = worker::models::observables(point)
            .first()
            .map_or(0, |o| o.axis.len().saturating_sub(1));
        if bins > 0 {
            out[p as usize] += (step as f64 / bins as f64).min(1.0);
        }
    }
    for ((p, _), n) in units {
        if let Some(o) = out.get_mut(p as usize) {
            *o += n as f64;
        }
    }
    out
}

/// The observable `watch` shows of a point: the target's, else the first relaxing one.
fn main_observable(point: &worker::models::PointSpec, target: Option<&TargetSem>) -> String {
    match target {
        Some(t) => t.observable.clone(),
        None => {
            let obs = worker::models::observables(point);
            crate::runtime::target::default_observable(&obs)
                .unwrap_or_default()
                .to_string()
        }
    }
}

fn committed_per_point(file: &RunFile, points: usize) -> Vec<u64> {
    if file.complete {
        return units_per_point(file, points);
    }
    let mut done = vec![0u64; points];
    for s in runfile::state::committed_units(file) {
        if let Some(d) = done.get_mut(s.point as usize) {
            *d += s.realizations;
        }
    }
    done
}

fn units_per_point(file: &RunFile, points: usize) -> Vec<u64> {
    let mut done = vec![0u64; points];
    for u in &file.units {
        if let Some(d) = done.get_mut(u.point as usize) {
            *d += u.realizations;
        }
    }
    done
}

/// Writes the report's figures of the partial run and an `index.html` into `dir`; the page
/// reloads itself every `every` seconds while the run is live.
fn write_page(
    view: &RunView,
    dir: &Path,
    source: &Path,
    state: RunState,
    options: &WatchOptions,
) -> Result<(), WatchError> {
    let every = options.every;
    let name = source
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let status = match state {
        RunState::Running => "running: the page reloads itself; partial",
        RunState::Interrupted => {
            "interrupted: nothing is writing it; `granular resume` continues it; partial"
        }
        RunState::Finished => "finished",
        RunState::Damaged => "damaged",
    };
    let refresh = match state {
        RunState::Running => format!(
            "<meta http-equiv=\"refresh\" content=\"{}\">\n",
            every.ceil().max(1.0)
        ),
        _ => String::new(),
    };
    let html = if view.file.ensembles.is_empty() {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n{refresh}\
             <title>granular watch {name}</title>\n</head>\n<body>\n<h1>granular watch {name}</h1>\n\
             <p>{status}; no unit committed yet.</p>\n</body>\n</html>\n"
        )
    } else {
        let mut report = crate::ops::report::build(view, &name, options.reports)?;
        report.title = format!("granular watch: {name} ({status})");
        // each figure written beside, then renamed over the old one: a page loading while
        // the next look writes sees whole files
        let tmp = dir.join(".watch-figures");
        std::fs::create_dir_all(&tmp).map_err(|source| plot::PlotError::Io {
            path: tmp.clone(),
            source,
        })?;
        report.write_figures(&tmp)?;
        for f in report.files().iter().filter(|f| *f != "index.html") {
            std::fs::rename(tmp.join(f), dir.join(f)).map_err(|source| plot::PlotError::Io {
                path: dir.join(f),
                source,
            })?;
        }
        report
            .html()
            .replacen("<head>\n", &format!("<head>\n{refresh}"), 1)
    };
    // the page last, whole (written beside, then renamed): a reload never sees half of it
    let index = dir.join("index.html");
    let tmp = dir.join(".index.html.tmp");
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| plot::PlotError::Io { path, source }
    };
    std::fs::write(&tmp, html).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &index).map_err(io(&index))?;
    Ok(())
}

/// The terminal text of a look: a status line, per point the progress and ETA, and the curve
/// of the main observable at ten sampled bins.
pub fn describe(d: &WatchDocument) -> String {
    let state = match (d.state, d.holder) {
        (RunState::Running, Some(pid)) => format!("running (process {pid}); curves partial"),
        (RunState::Running, None) => "running; curves partial".to_string(),
        (RunState::Interrupted, _) => "INTERRUPTED: nothing is writing it and it is unfinished; \
             `granular resume` continues it; curves partial (its committed units)"
            .to_string(),
        (RunState::Finished, _) => "finished".to_string(),
        (RunState::Damaged, _) => "DAMAGED".to_string(),
    };
    let mut s = format!("{} — {state}\n", d.source);
    let pct = |a: u64, b: u64| {
        if b == 0 {
            0.0
        } else {
            100.0 * a as f64 / b as f64
        }
    };
    let cap = if d.target.is_some() { " (caps)" } else { "" };
    s.push_str(&format!(
        "realizations {} of {}{cap} ({:.1} %){}, {}, ETA {}\n",
        d.done,
        d.planned,
        pct(d.done, d.planned),
        if d.in_progress > 0.0 {
            format!(", and {:.1} realizations' worth in progress", d.in_progress)
        } else {
            String::new()
        },
        d.rate
            .map_or_else(|| "rate unknown".to_string(), |r| format!("{r:.1}/s")),
        eta_text(d.eta_s)
    ));
    if let Some(t) = &d.target {
        s.push_str(&format!("target: {} at every point\n", t.describe()));
    }
    for e in &d.worker_events {
        let what = match e.event {
            WorkerEventKind::Stalled => format!(
                "STALLED: no progress for {:.1} s (limit {:.1} s), killed and replaced",
                e.silent_s.unwrap_or(f64::NAN),
                e.limit_s.unwrap_or(f64::NAN)
            ),
            WorkerEventKind::Died => format!("died ({}), replaced", e.description),
        };
        s.push_str(&format!(
            "worker {} {what}; {} unit(s) went back to the queue\n",
            e.worker, e.units_returned
        ));
    }
    for p in &d.points {
        let stop = d.target_stops.iter().find(|t| t.point == p.point);
        s.push_str(&format!(
            "\npoint {}: {} — {} of {} realizations ({:.1} %), ETA {}, {} largest sem {}{}\n",
            p.point,
            p.label,
            p.done,
            p.planned,
            pct(p.done, p.planned),
            eta_text(p.eta_s),
            p.observable,
            p.max_sem
                .map_or_else(|| "unknown".to_string(), |v| format!("{v:.4e}")),
            match stop {
                Some(t) if t.reached => " — stopped: target reached".to_string(),
                Some(_) => " — stopped at the cap, target not reached".to_string(),
                None => String::new(),
            }
        ));
        if p.mean.is_empty() {
            s.push_str("  no unit committed yet\n");
            continue;
        }
        let rows: Vec<table::Row> = (0..p.mean.len())
            .map(|i| table::Row {
                axis: p.axis[i].unwrap_or(f64::NAN),
                mean: p.mean[i].unwrap_or(f64::NAN),
                sem: p.sem[i].unwrap_or(f64::NAN),
                n: p.n[i],
            })
            .collect();
        s.push_str(&table::table(&p.axis_name, &rows, Some(10), None));
    }
    s
}

fn eta_text(eta: Option<f64>) -> String {
    match eta {
        None => "unknown".to_string(),
        Some(e) if e <= 0.0 => "0 s".to_string(),
        Some(e) => {
            let e = e.round() as u64;
            match (e / 3600, e / 60 % 60, e % 60) {
                (0, 0, s) => format!("{s} s"),
                (0, m, s) => format!("{m} min {s:02} s"),
                (h, m, _) => format!("{h} h {m:02} min"),
            }
        }
    }
}
