//! The run loop: hand out units, take samples, commit, log; survive dying workers.
//!
//! Scaling with the worker count W: start-up spawns W processes and shutdown waits for them
//! (both O(W)); the loop polls for exited workers every [`EXIT_POLL`] rather than on every
//! iteration (a poll is one `waitpid` per worker); the ledger bounds the coordinator's memory
//! (see [`crate::runtime::ledger::MAX_LEASES_PER_WORKER`]). More workers than units would only idle, so
//! at most one per unit is started; `--workers` itself is bounded by [`max_workers`].

use crate::runtime::ledger::Committed;
use crate::runtime::ledger::Event;
use crate::runtime::ledger::Ledger;
use crate::runtime::ledger::LedgerError;
use crate::runtime::ledger::plan_shard_units;
use crate::runtime::target::Stopper;
use crate::runtime::transport::Handler;
use crate::runtime::transport::Hub;
use crate::runtime::transport::TransportError;
use crate::runtime::watchdog::{Stall, StallLimit, Watchdog};
use hdrhistogram::Histogram;
use proto::wire::{SampleBatch, WorkRequest, WorkResponse, request_kind, response_kind, unix_ns};
use runfile::domain::accumulate::BinSums;
use runfile::error::McapLogError;
use runfile::records::CheckpointRecord;
use runfile::records::UnitProgress;
use runfile::records::{WorkerEvent, WorkerEventKind};
use std::time::{Duration, Instant};
use worker::models::Plan;

/// How often the loop asks the hub for workers that exited.
pub const EXIT_POLL: Duration = Duration::from_millis(10);

/// The loop's first wait when a turn found nothing to do; each further idle turn doubles it, up
/// to [`IDLE_MAX`], and any message brings it back here. Waking every 100 µs through a long
/// quiet stretch (a tapping worker sends one batch per tap, every 0.1 s or so) cost the
/// coordinator 13-20 % of one worker's CPU; backing off to [`IDLE_MAX`] takes 7 turns.
pub const IDLE_MIN: Duration = Duration::from_micros(100);
/// The longest idle wait: the most a message that arrives after a quiet stretch waits for
/// the coordinator. At 2 ms the coordinator still used 2-3 % of a tapping worker's CPU (500
/// wake-ups a second); at 10 ms it wakes 100 times a second
/// (`figures/tapping/coordinator_overhead.md`). A worker's send buffer holds 64 batches, more
/// than it sends in 10 ms, and each worker holds its next unit's lease before it needs it, so
/// the wait delays no work.
pub const IDLE_MAX: Duration = Duration::from_millis(10);

/// Workers allowed per available core, and at least [`MIN_WORKER_LIMIT`] whatever the cores.
pub const WORKERS_PER_CORE_LIMIT: u32 = 4;
/// The worker limit on small machines: oversubscribing them is allowed (for tests and
/// measurements), up to this many.
pub const MIN_WORKER_LIMIT: u32 = 256;

/// The largest `--workers` accepted on a machine with `cores` available cores:
/// max([`MIN_WORKER_LIMIT`], [`WORKERS_PER_CORE_LIMIT`] × cores). Workers beyond the cores only
/// share them (the run gets no faster) while each costs a process, its iceoryx2 ports and
/// ~0.1–0.7 MB of coordinator memory; far beyond, a typo (`--workers 100000`) would exhaust
/// processes or memory, so it is refused rather than attempted.
pub fn max_workers(cores: usize) -> u32 {
    let cores = u32::try_from(cores).unwrap_or(u32::MAX);
    MIN_WORKER_LIMIT.max(WORKERS_PER_CORE_LIMIT.saturating_mul(cores))
}

/// The coordinator's peak resident set (VmHWM, kB), where `/proc` has it.
pub fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Where committed results go (the MCAP log; a vector in tests).
pub trait ResultSink {
    /// A unit was committed.
    fn unit(&mut self, plan: &Plan, committed: &Committed) -> Result<(), SinkError>;

    /// A realization in progress sent a checkpoint (kept durably by sinks that can).
    fn checkpoint(
        &mut self,
        _plan: &Plan,
        _checkpoint: &CheckpointRecord,
    ) -> Result<(), SinkError> {
        Ok(())
    }

    /// A unit not yet committed completed another `checkpoint_every` realizations.
    fn unit_progress(&mut self, _plan: &Plan, _progress: &UnitProgress) -> Result<(), SinkError> {
        Ok(())
    }

    /// A worker stalled or died (and was replaced).
    fn worker_event(&mut self, _event: &WorkerEvent) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Why a [`ResultSink`] failed.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// Writing the run file failed.
    #[error(transparent)]
    Log(#[from] McapLogError),
    /// A model's blob (a packing snapshot) does not decode to a JSON object for the file.
    #[error("the {model} blob of realization {realization}: {reason}")]
    Blob {
        /// The model.
        model: &'static str,
        /// The realization.
        realization: u64,
        /// What is wrong.
        reason: String,
    },
}

/// A sink that keeps nothing.
pub struct NullSink;

impl ResultSink for NullSink {
    fn unit(&mut self, _: &Plan, _: &Committed) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Progress of a run, for a bar or a log line.
pub trait Progress {
    /// `done` of `total` realizations are in (fractional: a realization in progress counts by
    /// the part of it done).
    fn update(&mut self, done: f64, total: u64);
    /// The run ended.
    fn finish(&mut self);
}

/// No progress display.
pub struct NoProgress;

impl Progress for NoProgress {
    fn update(&mut self, _: f64, _: u64) {}
    fn finish(&mut self) {}
}

/// How a run is executed.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker count (≥ 1).
    pub workers: u32,
    /// Realizations per unit (≥ 1).
    pub unit_size: u64,
    /// Keep per-realization series (for `/trace/...`).
    pub traces: bool,
    /// Replacements allowed for workers that die (in all).
    pub max_respawns: u32,
    /// Run only shard `(index, count)` of the realizations (see
    /// [`crate::runtime::ledger::shard_block`]); `None` runs them all.
    pub shard: Option<(u32, u32)>,
    /// Units committed by an earlier, killed run of the same plan (`granular resume`): kept,
    /// not run again.
    pub restored: Vec<Restored>,
    /// Checkpoints of that run's realizations in progress, each joined from step 0
    /// ([`CheckpointRecord::join`]): their units continue from them.
    pub restored_checkpoints: Vec<CheckpointRecord>,
    /// The latest progress of that run's units in progress: they continue after it.
    pub restored_progress: Vec<UnitProgress>,
    /// Stop each point at a target standard error ([`crate::runtime::target`]); `None`
    /// runs every realization.
    pub target: Option<runfile::domain::target::TargetSem>,
    /// When a silent worker that holds work is killed and replaced ([`crate::runtime::watchdog`]).
    pub stall: StallLimit,
}

/// A unit committed by an earlier run, with its exact sums.
#[derive(Debug, Clone)]
pub struct Restored {
    /// Parameter point.
    pub point: u32,
    /// First realization index.
    pub first_realization: u64,
    /// Number of realizations.
    pub realizations: u64,
    /// Exact sums per observable and batch (see [`Committed::sums`]).
    pub sums: Vec<Vec<Option<BinSums>>>,
}

/// Timing of a finished run.
#[derive(Debug, Clone)]
pub struct Timing {
    /// Wall time of the run loop.
    pub wall: Duration,
    /// Σ of realization compute times over all workers (time in the model kernel).
    pub kernel: Duration,
    /// Per-unit worker wall time, µs.
    pub unit_us: Histogram<u64>,
    /// Delivery latency of sample batches (send → ingest), µs.
    pub latency_us: Histogram<u64>,
    /// Bin values ingested.
    pub values: u64,
    /// Batches ingested.
    pub batches: u64,
    /// Time the coordinator spent ingesting (in `Handler::batch`).
    pub ingest: Duration,
    /// Workers that died and were replaced (the stalled ones included).
    pub worker_failures: u32,
    /// Workers found stalled, killed and replaced.
    pub workers_stalled: u32,
    /// Units of dead workers resumed from their last completed realization.
    pub units_resumed: u64,
    /// Realizations those units kept (not computed again).
    pub realizations_kept: u64,
    /// Checkpoints received.
    pub checkpoints: u64,
    /// Their total size (bytes).
    pub checkpoint_bytes: u64,
    /// Realizations continued from a checkpoint (of a dead worker or of a killed run).
    pub resumed_from_checkpoint: u64,
    /// Steps those realizations kept (not computed again).
    pub steps_kept: u64,
    /// Worker count (started at once: `--workers`, or the unit count if smaller).
    pub workers: u32,
    /// From the start of the run until every first-started worker has said hello (spawned,
    /// connected, got the plan).
    pub startup: Duration,
    /// From the last unit's commit until every worker has exited.
    pub shutdown: Duration,
    /// The coordinator's peak resident set at the end of the run, kB (None without `/proc`).
    pub peak_rss_kb: Option<u64>,
}

impl Timing {
    /// Fraction of the workers' wall time not spent in the model kernel.
    pub fn overhead(&self) -> f64 {
        let avail = self.wall.as_secs_f64() * f64::from(self.workers);
        if avail <= 0.0 {
            0.0
        } else {
            (1.0 - self.kernel.as_secs_f64() / avail).max(0.0)
        }
    }

    /// Bin values ingested per second of ingest time.
    pub fn ingest_rate(&self) -> f64 {
        self.values as f64 / self.ingest.as_secs_f64().max(1e-12)
    }

    /// Key–value summary (for the MCAP `timing` metadata and the terminal).
    pub fn fields(&self) -> Vec<(String, String)> {
        let q = |h: &Histogram<u64>, p: f64| h.value_at_quantile(p).to_string();
        vec![
            ("wall_s".into(), format!("{:.6}", self.wall.as_secs_f64())),
            (
                "kernel_s".into(),
                format!("{:.6}", self.kernel.as_secs_f64()),
            ),
            ("workers".into(), self.workers.to_string()),
            (
                "overhead_fraction".into(),
                format!("{:.6}", self.overhead()),
            ),
            ("units".into(), self.unit_us.len().to_string()),
            ("unit_us_p50".into(), q(&self.unit_us, 0.5)),
            ("unit_us_p99".into(), q(&self.unit_us, 0.99)),
            ("unit_us_max".into(), self.unit_us.max().to_string()),
            ("latency_us_p50".into(), q(&self.latency_us, 0.5)),
            ("latency_us_p99".into(), q(&self.latency_us, 0.99)),
            ("latency_us_max".into(), self.latency_us.max().to_string()),
            ("values_ingested".into(), self.values.to_string()),
            ("batches_ingested".into(), self.batches.to_string()),
            (
                "ingest_s".into(),
                format!("{:.6}", self.ingest.as_secs_f64()),
            ),
            (
                "ingest_values_per_s".into(),
                format!("{:.3e}", self.ingest_rate()),
            ),
            ("worker_failures".into(), self.worker_failures.to_string()),
            ("workers_stalled".into(), self.workers_stalled.to_string()),
            ("units_resumed".into(), self.units_resumed.to_string()),
            ("checkpoints".into(), self.checkpoints.to_string()),
            ("checkpoint_bytes".into(), self.checkpoint_bytes.to_string()),
            (
                "resumed_from_checkpoint".into(),
                self.resumed_from_checkpoint.to_string(),
            ),
            ("steps_kept".into(), self.steps_kept.to_string()),
            (
                "realizations_kept".into(),
                self.realizations_kept.to_string(),
            ),
            (
                "startup_s".into(),
                format!("{:.6}", self.startup.as_secs_f64()),
            ),
            (
                "shutdown_s".into(),
                format!("{:.6}", self.shutdown.as_secs_f64()),
            ),
            (
                "coordinator_peak_rss_kb".into(),
                self.peak_rss_kb
                    .map_or_else(|| "unknown".into(), |k| k.to_string()),
            ),
        ]
    }
}

/// Run failures.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The ledger found corrupted or malformed samples.
    #[error(transparent)]
    Ledger(#[from] LedgerError),
    /// A worker's model failed on its parameters or state: deterministic, so the run stops
    /// rather than give the unit to another worker that would fail the same way.
    #[error(
        "worker {worker}'s model failed ({status}; its message is above): the same unit would fail on any worker"
    )]
    ModelFailed {
        /// The worker.
        worker: u32,
        /// Its exit status.
        status: String,
    },
    /// Workers kept dying.
    #[error("workers keep failing ({failures} failures; last: {last})")]
    WorkersFailing {
        /// Failures so far.
        failures: u32,
        /// The last failure.
        last: String,
    },
    /// The result sink failed.
    #[error("writing results: {0}")]
    Sink(#[source] SinkError),
    /// The target standard error names an observable a point lacks.
    #[error(transparent)]
    Target(#[from] crate::runtime::target::UnknownObservable),
}

/// The finished run: ensemble sums and timing.
pub struct RunOutcome {
    /// Ensemble sums per point and observable.
    pub ensembles: Vec<Vec<BinSums>>,
    /// Batch sums per point, observable and batch.
    pub batches: Vec<Vec<Vec<BinSums>>>,
    /// Timing report.
    pub timing: Timing,
    /// Where each point stopped, for a run with a target standard error (else empty).
    pub target: Vec<runfile::records::TargetRecord>,
}

struct Core<'a> {
    plan: &'a Plan,
    plan_bytes: Vec<u8>,
    ledger: Ledger,
    sink: &'a mut dyn ResultSink,
    /// The stopping rule of a run with a target standard error.
    stopper: Option<Stopper>,
    error: Option<RunError>,
    unit_us: Histogram<u64>,
    latency_us: Histogram<u64>,
    kernel_ns: u64,
    values: u64,
    batches: u64,
    ingest: Duration,
    /// Hellos answered.
    hellos: u32,
    /// Bumped whenever a held request might now get an answer.
    generation: u64,
    /// Who owes the run a message.
    watchdog: Watchdog,
}

impl Handler for Core<'_> {
    fn request(&mut self, r: &WorkRequest) -> Option<Box<WorkResponse>> {
        match r.kind {
            request_kind::HELLO => {
                if r.protocol_version != proto::PROTOCOL_VERSION {
                    return Some(Box::new(WorkResponse::refused(&format!(
                        "protocol version mismatch: worker speaks {}, coordinator {}; \
                         use the granular-worker built with this granular",
                        r.protocol_version,
                        proto::PROTOCOL_VERSION
                    ))));
                }
                self.hellos += 1;
                self.watchdog.heard(r.worker, Instant::now());
                let mut resp = Box::new(WorkResponse::of_kind(response_kind::PLAN));
                resp.plan[..self.plan_bytes.len()].copy_from_slice(&self.plan_bytes);
                resp.plan_len = self.plan_bytes.len() as u32;
                Some(resp)
            }
            request_kind::CHECKPOINT => {
                self.watchdog.heard(r.worker, Instant::now());
                let mut resp = Box::new(WorkResponse::of_kind(response_kind::CHECKPOINT));
                if let Some(bytes) = self.ledger.resume_checkpoint(r.lease) {
                    let from = (r.offset as usize).min(bytes.len());
                    let n = (bytes.len() - from).min(proto::wire::PLAN_CAPACITY);
                    resp.plan[..n].copy_from_slice(&bytes[from..from + n]);
                    resp.plan_len = n as u32;
                    resp.checkpoint_len = bytes.len() as u64;
                }
                Some(resp)
            }
            _ => {
                // a worker asks for work only once it has sent everything of its units: while
                // it asks (and while its request is held), it owes nothing
                self.watchdog.released(r.worker);
                if self.error.is_some() || self.ledger.is_complete() {
                    return Some(Box::new(WorkResponse::of_kind(response_kind::DONE)));
                }
                match self.ledger.lease(r.worker) {
                    Some((lease, unit)) => {
                        self.watchdog.leased(r.worker, Instant::now());
                        let mut resp = Box::new(WorkResponse::of_kind(response_kind::UNIT));
                        resp.lease = lease;
                        resp.unit = unit.id;
                        resp.point = unit.point;
                        resp.first_realization = unit.first_realization;
                        resp.realizations = unit.realizations;
                        resp.checkpoint_len = self
                            .ledger
                            .resume_checkpoint(lease)
                            .map_or(0, |c| c.len() as u64);
                        tracing::trace!(worker = r.worker, unit = unit.id, lease, "leased");
                        Some(resp)
                    }
                    // every unit is leased, or this worker's samples are behind: answer
                    // once a unit is committed or returned
                    None => None,
                }
            }
        }
    }

    fn batch(&mut self, b: &SampleBatch) {
        let start = Instant::now();
        self.batches += 1;
        self.values += u64::from(b.len);
        if let Some(w) = self.ledger.worker_of(b.lease) {
            self.watchdog.sampled(w, start);
        }
        let now = unix_ns();
        let _ = self
            .latency_us
            .record(now.saturating_sub(b.sent_unix_ns) / 1000);
        match self.ledger.on_batch(b) {
            Ok(Some(Event::Committed(c))) => {
                self.generation += 1;
                let _ = self.unit_us.record((c.wall_ns / 1000).max(1));
                self.kernel_ns += c.kernel_ns;
                let accepted = match &mut self.stopper {
                    Some(s) => s.offer(&mut self.ledger, c),
                    None => vec![c],
                };
                for c in &accepted {
                    if let Err(e) = self.sink.unit(self.plan, c) {
                        self.error.get_or_insert(RunError::Sink(e));
                    }
                }
            }
            Ok(Some(Event::Checkpoint(c))) => {
                if let Err(e) = self.sink.checkpoint(self.plan, &c) {
                    self.error.get_or_insert(RunError::Sink(e));
                }
            }
            Ok(Some(Event::Progress(u))) => {
                if let Err(e) = self.sink.unit_progress(self.plan, &u) {
                    self.error.get_or_insert(RunError::Sink(e));
                }
            }
            Ok(None) => {}
            Err(e) => {
                self.generation += 1;
                self.error.get_or_insert(RunError::Ledger(e));
            }
        }
        self.ingest += start.elapsed();
    }

    fn generation(&self) -> u64 {
        self.generation
    }
}

/// Runs `plan` to completion over `hub`.
pub fn run(
    plan: &Plan,
    options: &RunOptions,
    hub: &mut dyn Hub,
    sink: &mut dyn ResultSink,
    progress: &mut dyn Progress,
) -> Result<RunOutcome, RunError> {
    let started = Instant::now();
    let shapes: Vec<Vec<usize>> = plan
        .points
        .iter()
        .map(|p| {
            worker::models::observables(p)
                .iter()
                .map(|o| o.axis.len())
                .collect()
        })
        .collect();
    let per_point: Vec<u64> = plan.points.iter().map(|p| p.realizations).collect();
    let (index, count) = options.shard.unwrap_or((0, 1));
    let units = plan_shard_units(&per_point, options.unit_size, index, count);
    let total: u64 = units.iter().map(|u| u.realizations).sum();
    let workers = options
        .workers
        .min(u32::try_from(units.len().saturating_sub(options.restored.len())).unwrap_or(u32::MAX));
    if workers < options.workers {
        tracing::info!(
            requested = options.workers,
            started = workers,
            "more workers than units: starting one per unit"
        );
    }
    let mut stopper = match &options.target {
        Some(t) => Some(Stopper::new(plan, t, &units)?),
        None => None,
    };
    let mut ledger = Ledger::new(units, shapes, options.traces);
    let mut restored: Vec<&Restored> = options.restored.iter().collect();
    if let Some(s) = &mut stopper {
        // accepted units only, fed back in order: the rule sees the prefixes it saw before
        ledger.defer_merge();
        restored.sort_by_key(|r| (r.point, r.first_realization));
        for r in restored {
            ledger.restore(r.point, r.first_realization, r.realizations, &r.sums)?;
            let unit = crate::runtime::ledger::Unit {
                id: 0,
                point: r.point,
                first_realization: r.first_realization,
                realizations: r.realizations,
            };
            s.restored(&mut ledger, &unit)?;
        }
    } else {
        for r in restored {
            ledger.restore(r.point, r.first_realization, r.realizations, &r.sums)?;
        }
    }
    ledger.set_checkpoint_intervals(plan.points.iter().map(|p| p.checkpoint_every).collect());
    for u in &options.restored_progress {
        if !ledger.restore_progress(u) {
            tracing::warn!(
                point = u.point,
                first_realization = u.first_realization,
                "a unit's progress in the killed run does not fit a pending unit: it runs again"
            );
        }
    }
    for c in &options.restored_checkpoints {
        if !ledger.restore_checkpoint(c) {
            tracing::warn!(
                point = c.point,
                realization = c.realization,
                "a checkpoint of the killed run is not at the start of a pending unit: its unit runs again from its first realization"
            );
        }
    }
    let mut core = Core {
        plan,
        plan_bytes: plan.to_bytes(),
        ledger,
        sink,
        stopper,
        error: None,
        unit_us: Histogram::new(3).expect("3 significant digits is valid"),
        latency_us: Histogram::new(3).expect("3 significant digits is valid"),
        kernel_ns: 0,
        values: 0,
        batches: 0,
        ingest: Duration::ZERO,
        hellos: 0,
        generation: 0,
        watchdog: Watchdog::new(options.stall),
    };
    let mut next_worker = 0u32;
    let mut spawn = |hub: &mut dyn Hub, core: &mut Core| -> Result<(), TransportError> {
        hub.spawn(next_worker)?;
        core.watchdog.started(next_worker, Instant::now());
        next_worker += 1;
        Ok(())
    };
    for _ in 0..workers {
        spawn(hub, &mut core)?;
    }
    // stalled workers killed, whose exits are still to come
    let mut stalled: Vec<Stall> = Vec::new();
    let mut stalls = 0u32;
    let mut failures = 0u32;
    let mut last_report = Instant::now();
    let mut last_exit_poll = Instant::now();
    let mut startup = None;
    let mut completed_at = None;
    let mut idle_wait = IDLE_MIN;
    loop {
        let n = match hub.pump(&mut core) {
            Ok(n) => n,
            Err(e) => {
                hub.shutdown();
                return Err(e.into());
            }
        };
        if let Some(e) = core.error.take() {
            hub.shutdown();
            return Err(e);
        }
        if startup.is_none() && core.hellos >= workers {
            startup = Some(started.elapsed());
        }
        let complete = core.ledger.is_complete();
        if complete && completed_at.is_none() {
            completed_at = Some(Instant::now());
        }
        // while work remains, look for dead workers every EXIT_POLL; at the end, every turn
        let exits = if complete || last_exit_poll.elapsed() >= EXIT_POLL {
            last_exit_poll = Instant::now();
            for s in core.watchdog.turn(last_exit_poll) {
                tracing::warn!(
                    worker = s.worker,
                    silent_s = s.silent.as_secs_f64(),
                    limit_s = s.limit.as_secs_f64(),
                    "worker stalled: it holds work and sent nothing past the stall limit \
                     (--stall-timeout); killing it, its unit continues from its last checkpoint"
                );
                hub.kill(s.worker);
                stalls += 1;
                stalled.push(s);
            }
            hub.exited()
        } else {
            Vec::new()
        };
        for exit in exits {
            core.watchdog.released(exit.worker);
            let stall = stalled
                .iter()
                .position(|s| s.worker == exit.worker)
                .map(|i| stalled.swap_remove(i));
            if exit.success {
                continue;
            }
            if exit.model_failed {
                hub.shutdown();
                return Err(RunError::ModelFailed {
                    worker: exit.worker,
                    status: exit.description,
                });
            }
            failures += 1;
            let lost = core.ledger.worker_lost(exit.worker);
            core.generation += 1;
            let event = match stall {
                Some(s) => WorkerEvent {
                    worker: exit.worker,
                    event: WorkerEventKind::Stalled,
                    silent_s: Some(s.silent.as_secs_f64()),
                    limit_s: Some(s.limit.as_secs_f64()),
                    units_returned: lost as u64,
                    description: format!(
                        "killed after {:.1} s without progress",
                        s.silent.as_secs_f64()
                    ),
                },
                None => {
                    tracing::warn!(
                        worker = exit.worker,
                        status = %exit.description,
                        units_returned = lost,
                        "worker died"
                    );
                    WorkerEvent {
                        worker: exit.worker,
                        event: WorkerEventKind::Died,
                        silent_s: None,
                        limit_s: None,
                        units_returned: lost as u64,
                        description: exit.description.clone(),
                    }
                }
            };
            if let Err(e) = core.sink.worker_event(&event) {
                hub.shutdown();
                return Err(RunError::Sink(e));
            }
            if failures > options.max_respawns {
                hub.shutdown();
                return Err(RunError::WorkersFailing {
                    failures,
                    last: exit.description,
                });
            }
            if !core.ledger.is_complete() {
                spawn(hub, &mut core)?;
            }
        }
        if core.ledger.is_complete() && hub.running() == 0 {
            break;
        }
        // a worker stopped while it waited for work never reads its "done": once every unit
        // is in, those still there after the stall limit are killed (nothing is lost)
        if let (Some(t), Some(limit)) = (completed_at, core.watchdog.limit())
            && t.elapsed() > limit
        {
            tracing::warn!(
                workers = hub.running(),
                limit_s = limit.as_secs_f64(),
                "workers did not exit after the run completed: killing them"
            );
            hub.shutdown();
            break;
        }
        if !core.ledger.is_complete() && hub.running() == 0 {
            // every worker exited "successfully" but work remains: start one more
            failures += 1;
            if failures > options.max_respawns {
                return Err(RunError::WorkersFailing {
                    failures,
                    last: "workers exited early".into(),
                });
            }
            spawn(hub, &mut core)?;
        }
        if last_report.elapsed() > Duration::from_millis(100) {
            progress.update(core.ledger.realizations_done(), total);
            last_report = Instant::now();
        }
        if n > 0 {
            idle_wait = IDLE_MIN;
        } else {
            if let Err(e) = hub.idle(idle_wait) {
                hub.shutdown();
                return Err(e.into());
            }
            idle_wait = (idle_wait * 2).min(IDLE_MAX);
        }
    }
    progress.update(total as f64, total);
    progress.finish();
    let timing = Timing {
        wall: started.elapsed(),
        kernel: Duration::from_nanos(core.kernel_ns),
        unit_us: core.unit_us,
        latency_us: core.latency_us,
        values: core.values,
        batches: core.batches,
        ingest: core.ingest,
        worker_failures: failures,
        workers_stalled: stalls,
        units_resumed: core.ledger.resumed().0,
        realizations_kept: core.ledger.resumed().1,
        checkpoints: core.ledger.checkpoints().0,
        checkpoint_bytes: core.ledger.checkpoints().1,
        resumed_from_checkpoint: core.ledger.resumed_from_checkpoints().0,
        steps_kept: core.ledger.resumed_from_checkpoints().1,
        workers,
        startup: startup.unwrap_or_else(|| started.elapsed()),
        shutdown: completed_at.map_or(Duration::ZERO, |t| t.elapsed()),
        peak_rss_kb: peak_rss_kb(),
    };
    Ok(RunOutcome {
        ensembles: core.ledger.ensembles().to_vec(),
        batches: core.ledger.batches().to_vec(),
        timing,
        target: core.stopper.map(|s| s.records()).unwrap_or_default(),
    })
}

#[cfg(test)]
mod tests;
