//! The ledger: every unit is pending → leased(worker) → committed, and each realization is
//! counted exactly once.
//!
//! Samples of a lease go to its staging accumulators; only the unit's completion mark merges
//! them into the ensemble. A worker that dies loses its leases: staging is dropped, the units go
//! back to the front of the queue, and any of its samples still in flight are ignored (they
//! carry the revoked lease id).
//!
//! A unit resumes where its dead worker left it: after its last completed realization, and,
//! when the realization in progress had sent a checkpoint (a model with
//! `PointSpec::checkpoint_every` > 0), from that checkpoint — with the samples it had sent
//! before the checkpoint kept, and those after dropped. Every checkpoint is also handed out as
//! [`Event::Checkpoint`] (the part of the realization since its previous checkpoint), for the
//! run file, so that `granular resume` can continue a killed coordinator's realizations too.
//!
//! Memory is linear in the worker count with a small constant: a worker holds at most
//! [`MAX_LEASES_PER_WORKER`] leases (the unit it computes and the one whose samples are still
//! on their way), and a lease stages one accumulator per batch its realizations touch, at most
//! min(realizations, [`BATCHES`]) per observable: 40 bytes per bin each. (Before, a lease staged
//! the full ensemble plus all [`BATCHES`] batches whatever its size, and a worker could hold as
//! many leases as its unread samples spanned: with 64 workers on 2 cores, ~10⁴ leases, 1–2 GB.)

use proto::digest::Digest;
use proto::wire::{SampleBatch, batch_kind};
use runfile::domain::accumulate::BinSums;
use runfile::records::{Blob, CheckpointRecord, UnitProgress};
use std::collections::{HashMap, VecDeque};
use worker::models::{SampleSink, SeriesVec};

mod restore;
mod units;

/// Independent sub-ensembles kept beside the full ensemble: realization r belongs to batch
/// r mod BATCHES. Their curves give honest standard errors of fitted parameters (bins of one
/// realization are correlated, so a weighted fit's own covariance understates them).
pub const BATCHES: usize = 16;

pub use units::{Unit, plan_shard_units, plan_units, shard_block};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum UnitState {
    Pending,
    Leased(u64),
    Committed,
    /// Past the stopping point of a `--target-sem` run: never merged (if leased, its samples
    /// are received and thrown away).
    Dropped,
}

/// Leases one worker may hold at once. A worker asks for its next unit right after sending the
/// last samples of the previous one, so two keep it busy; a third would mean the coordinator
/// is behind on that worker's samples, and the worker waits instead (backpressure that bounds
/// the coordinator's memory).
pub const MAX_LEASES_PER_WORKER: usize = 2;

/// A lease in progress.
#[derive(Debug)]
struct Lease {
    unit: u64,
    worker: u32,
    /// Per observable, per batch: sums of the lease's realizations of that batch, allocated
    /// when the first one arrives. Their sum over batches is the lease's ensemble part.
    staging: Vec<Vec<Option<BinSums>>>,
    /// Digest of the realization being received, and the next expected realization.
    digest: Digest,
    next_realization: u64,
    digests: Vec<u64>,
    compute_ns: u64,
    traces: Vec<(u64, Vec<(u32, Vec<i64>)>)>,
    current_trace: SeriesVec,
    blobs: Vec<Blob>,
    /// Values of the realization being received, (observable, first bin, values): added to
    /// `staging` once its digest is checked.
    current: Vec<(u32, u32, Vec<i64>)>,
    /// The latest checkpoint of the realization being received; when the lease starts, the
    /// one its first realization continues from (what its worker fetches before it sends
    /// anything).
    checkpoint: Option<Mark>,
    /// A checkpoint being received: its step, length, and the bytes so far.
    incoming: Option<(u64, usize, Vec<u8>)>,
    /// Realizations completed since the unit's last [`UnitProgress`].
    since_progress: u64,
    /// Bins of observable 0 the realization being received has sent (its steps so far, for a
    /// model of step records): the part of it done, for progress.
    bins_seen: u32,
}

/// A checkpoint of the realization being received, and how much of the lease's samples and
/// blobs it covers.
#[derive(Debug, Clone)]
struct Mark {
    step: u64,
    /// The digest of the samples before the checkpoint (the envelope's).
    digest: u64,
    envelope: Vec<u8>,
    /// Entries of `Lease::current` before the checkpoint.
    values: usize,
    /// Entries of `Lease::blobs` before the checkpoint.
    blobs: usize,
}

/// Where a dead worker's realization in progress continues from.
#[derive(Debug)]
struct Resume {
    /// The envelope ([`proto::Checkpoint`] bytes).
    envelope: Vec<u8>,
    /// The digest of `current`.
    digest: u64,
    step: u64,
    /// The realization's samples before the checkpoint.
    current: Vec<(u32, u32, Vec<i64>)>,
}

/// What a dead worker's lease had completed of its unit: the next lease starts from here.
#[derive(Debug)]
struct Partial {
    staging: Vec<Vec<Option<BinSums>>>,
    next_realization: u64,
    digests: Vec<u64>,
    compute_ns: u64,
    traces: Vec<(u64, Vec<(u32, Vec<i64>)>)>,
    blobs: Vec<Blob>,
    /// The realization `next_realization` continues from a checkpoint.
    resume: Option<Resume>,
}

/// What a batch completed.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A unit: every sample is in.
    Committed(Committed),
    /// A checkpoint of a realization in progress.
    Checkpoint(CheckpointRecord),
    /// A checkpoint of a unit in progress.
    Progress(UnitProgress),
}

/// A unit whose samples are all in: ready to be logged.
#[derive(Debug, Clone, PartialEq)]
pub struct Committed {
    /// The unit.
    pub unit: Unit,
    /// Worker that computed it.
    pub worker: u32,
    /// Lease id.
    pub lease: u64,
    /// Per-realization digests in realization order.
    pub digests: Vec<u64>,
    /// Worker-side compute time of the unit (ns).
    pub wall_ns: u64,
    /// Sum of the realizations' compute times (ns): time spent in the model kernel.
    pub kernel_ns: u64,
    /// Per-realization series (only when traces are kept).
    pub traces: Vec<(u64, Vec<(u32, Vec<i64>)>)>,
    /// The unit's blobs, in the order they were sent.
    pub blobs: Vec<Blob>,
    /// The unit's exact sums, per observable and batch (`None`: no realization of the unit in
    /// that batch); logged so that `granular resume` can keep the unit.
    pub sums: Vec<Vec<Option<BinSums>>>,
}

/// Protocol violations and corruption detected by the ledger.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LedgerError {
    /// A realization's digest computed here differs from the worker's.
    #[error("digest mismatch in unit {unit}, realization {realization}")]
    DigestMismatch {
        /// Unit id.
        unit: u64,
        /// Realization index.
        realization: u64,
    },
    /// Samples out of order or of the wrong shape.
    #[error("malformed samples in unit {unit}: {reason}")]
    Malformed {
        /// Unit id.
        unit: u64,
        /// What was wrong.
        reason: String,
    },
}

/// The ledger of a run and its exact ensemble accumulators.
#[derive(Debug)]
pub struct Ledger {
    units: Vec<Unit>,
    state: Vec<UnitState>,
    pending: VecDeque<u64>,
    leases: HashMap<u64, Lease>,
    /// Leases held per worker.
    held: HashMap<u32, usize>,
    next_lease: u64,
    /// Bins per observable of each point.
    shapes: Vec<Vec<usize>>,
    /// Ensemble sums per point and observable.
    ensemble: Vec<Vec<BinSums>>,
    /// Batch sums per point, observable and batch.
    batches: Vec<Vec<Vec<BinSums>>>,
    committed: usize,
    /// Units dropped ([`Ledger::drop_from`]).
    dropped: usize,
    /// Whether a commit leaves the merge to the caller ([`Ledger::defer_merge`]).
    defer_merge: bool,
    keep_traces: bool,
    realizations_received: u64,
    /// Units of dead workers with completed realizations, by unit index.
    partial: HashMap<u64, Partial>,
    units_resumed: u64,
    realizations_kept: u64,
    checkpoints: u64,
    checkpoint_bytes: u64,
    resumed_from_checkpoint: u64,
    steps_kept: u64,
    /// Checkpoint interval of each point (`PointSpec::checkpoint_every`).
    every: Vec<u64>,
}

impl Ledger {
    /// A ledger over `units`, with `shapes[point][observable]` bins.
    pub fn new(units: Vec<Unit>, shapes: Vec<Vec<usize>>, keep_traces: bool) -> Self {
        let ensemble = shapes
            .iter()
            .map(|s| s.iter().map(|&b| BinSums::new(b)).collect())
            .collect();
        let batches = shapes
            .iter()
            .map(|s| s.iter().map(|&b| vec![BinSums::new(b); BATCHES]).collect())
            .collect();
        Self {
            state: vec![UnitState::Pending; units.len()],
            pending: (0..units.len() as u64).collect(),
            units,
            leases: HashMap::new(),
            held: HashMap::new(),
            next_lease: 1,
            shapes,
            ensemble,
            batches,
            committed: 0,
            dropped: 0,
            defer_merge: false,
            keep_traces,
            realizations_received: 0,
            partial: HashMap::new(),
            units_resumed: 0,
            realizations_kept: 0,
            checkpoints: 0,
            checkpoint_bytes: 0,
            resumed_from_checkpoint: 0,
            steps_kept: 0,
            every: Vec::new(),
        }
    }

    /// Sets each point's checkpoint interval K (`PointSpec::checkpoint_every`): a unit not yet
    /// committed then reports its progress ([`Event::Progress`]) after every K completed
    /// realizations.
    pub fn set_checkpoint_intervals(&mut self, every: Vec<u64>) {
        self.every = every;
    }

    /// From now on a committed unit is not merged into the ensembles: the caller merges it
    /// with [`Ledger::merge_unit`] when it accepts it (a `--target-sem` run accepts units in
    /// realization order only, see [`crate::runtime::target`]). Restored units are merged.
    pub fn defer_merge(&mut self) {
        self.defer_merge = true;
    }

    /// Merges a committed unit's exact sums ([`Committed::sums`]) into point `point`'s
    /// ensembles and batches (with [`Ledger::defer_merge`]).
    pub fn merge_unit(&mut self, point: u32, sums: &[Vec<Option<BinSums>>]) {
        self.add_sums(point as usize, sums);
    }

    /// Drops every unit of `point` whose first realization is ≥ `first` and that is not
    /// committed: pending ones leave the queue, leased ones are thrown away when their samples
    /// are in (a dead worker's one is not run again). Returns how many were dropped.
    pub fn drop_from(&mut self, point: u32, first: u64) -> usize {
        let mut n = 0;
        for i in 0..self.units.len() {
            let u = self.units[i];
            if u.point != point || u.first_realization < first {
                continue;
            }
            if matches!(self.state[i], UnitState::Pending | UnitState::Leased(_)) {
                self.state[i] = UnitState::Dropped;
                self.partial.remove(&(i as u64));
                self.dropped += 1;
                n += 1;
            }
        }
        let state = &self.state;
        self.pending
            .retain(|&u| state[u as usize] != UnitState::Dropped);
        n
    }

    /// Leases the next pending unit to `worker`: (lease id, the realizations to compute), or
    /// None if nothing is pending or the worker already holds [`MAX_LEASES_PER_WORKER`]
    /// leases. For a unit a dead worker had begun, the realizations start at the first one it
    /// did not complete, and that one continues from its checkpoint if it sent one
    /// ([`Ledger::resume_checkpoint`]).
    pub fn lease(&mut self, worker: u32) -> Option<(u64, Unit)> {
        let held = self.held.entry(worker).or_default();
        if *held >= MAX_LEASES_PER_WORKER {
            return None;
        }
        let id = self.pending.pop_front()?;
        *held += 1;
        let unit = self.units[id as usize];
        let lease = self.next_lease;
        self.next_lease += 1;
        self.state[id as usize] = UnitState::Leased(lease);
        let observables = self.shapes[unit.point as usize].len();
        let p = self.partial.remove(&id).unwrap_or_else(|| Partial {
            staging: vec![vec![None; BATCHES]; observables],
            next_realization: unit.first_realization,
            digests: Vec::with_capacity(unit.realizations as usize),
            compute_ns: 0,
            traces: Vec::new(),
            blobs: Vec::new(),
            resume: None,
        });
        let todo = Unit {
            first_realization: p.next_realization,
            realizations: unit.first_realization + unit.realizations - p.next_realization,
            ..unit
        };
        let (digest, current, checkpoint) = match p.resume {
            None => (Digest::default(), Vec::new(), None),
            Some(r) => {
                let mark = Mark {
                    step: r.step,
                    digest: r.digest,
                    envelope: r.envelope,
                    values: r.current.len(),
                    blobs: p.blobs.len(),
                };
                (Digest::resume(r.digest), r.current, Some(mark))
            }
        };
        let mut current_trace = SeriesVec::default();
        if self.keep_traces {
            for (o, first, v) in &current {
                current_trace.samples(*o, *first, v);
            }
        }
        self.leases.insert(
            lease,
            Lease {
                unit: id,
                worker,
                staging: p.staging,
                digest,
                next_realization: p.next_realization,
                digests: p.digests,
                compute_ns: p.compute_ns,
                traces: p.traces,
                current_trace,
                blobs: p.blobs,
                current,
                checkpoint,
                incoming: None,
                since_progress: 0,
                bins_seen: 0,
            },
        );
        Some((lease, todo))
    }

    /// The worker holding lease `lease` (None: revoked or committed).
    pub fn worker_of(&self, lease: u64) -> Option<u32> {
        self.leases.get(&lease).map(|l| l.worker)
    }

    /// Drops every lease of `worker` (it died): its units go back to the front of the queue.
    /// Returns how many units were returned.
    pub fn worker_lost(&mut self, worker: u32) -> usize {
        let lost: Vec<u64> = self
            .leases
            .iter()
            .filter(|(_, l)| l.worker == worker)
            .map(|(&k, _)| k)
            .collect();
        self.held.remove(&worker);
        for lease in &lost {
            let mut l = self.leases.remove(lease).expect("listed above");
            if self.state[l.unit as usize] == UnitState::Dropped {
                continue;
            }
            self.state[l.unit as usize] = UnitState::Pending;
            self.pending.push_front(l.unit);
            if !l.digests.is_empty() || l.checkpoint.is_some() {
                // keep the completed realizations, and what the current one had sent before
                // its checkpoint; drop the rest
                let next = l.next_realization;
                let resume = l.checkpoint.take().map(|m| {
                    l.current.truncate(m.values);
                    l.blobs.truncate(m.blobs);
                    Resume {
                        envelope: m.envelope,
                        digest: m.digest,
                        step: m.step,
                        current: std::mem::take(&mut l.current),
                    }
                });
                if resume.is_none() {
                    l.blobs.retain(|b| b.realization < next);
                }
                let step = resume.as_ref().map_or(0, |r| r.step);
                tracing::warn!(
                    unit = self.units[l.unit as usize].id,
                    completed = l.digests.len(),
                    resume_at = next,
                    from_step = step,
                    "unit of a dead worker resumes from its last completed realization{}",
                    if resume.is_some() {
                        " and its checkpoint"
                    } else {
                        ""
                    }
                );
                self.units_resumed += 1;
                self.realizations_kept += l.digests.len() as u64;
                if resume.is_some() {
                    self.resumed_from_checkpoint += 1;
                    self.steps_kept += step;
                }
                self.partial.insert(
                    l.unit,
                    Partial {
                        staging: l.staging,
                        next_realization: next,
                        digests: l.digests,
                        compute_ns: l.compute_ns,
                        traces: l.traces,
                        blobs: l.blobs,
                        resume,
                    },
                );
            }
        }
        lost.len()
    }

    /// The checkpoint (a [`proto::Checkpoint`]'s bytes) that lease `lease`'s first
    /// realization continues from, if any: asked when the lease is handed out and by its
    /// worker before it sends anything (later, it is the lease's latest checkpoint).
    pub fn resume_checkpoint(&self, lease: u64) -> Option<&[u8]> {
        Some(&self.leases.get(&lease)?.checkpoint.as_ref()?.envelope)
    }

    /// Handles one batch. Samples of unknown (revoked) leases are ignored. Returns the
    /// committed unit when the batch completes one, the checkpoint when it completes one.
    pub fn on_batch(&mut self, b: &SampleBatch) -> Result<Option<Event>, LedgerError> {
        let Some(l) = self.leases.get_mut(&b.lease) else {
            return Ok(None);
        };
        let unit = self.units[l.unit as usize];
        let bad = |reason: String| LedgerError::Malformed {
            unit: unit.id,
            reason,
        };
        // a realization's samples, blobs and checkpoints come in order, realization by
        // realization
        let part = match b.kind {
            batch_kind::VALUES => Some("values"),
            batch_kind::BLOB => Some("blob"),
            batch_kind::CHECKPOINT => Some("checkpoint"),
            _ => None,
        };
        if let Some(part) = part
            && b.realization != l.next_realization
        {
            return Err(bad(format!(
                "{part} of realization {} while expecting {}",
                b.realization, l.next_realization
            )));
        }
        match b.kind {
            batch_kind::VALUES => {
                let obs = b.observable as usize;
                let len = (b.len as usize).min(b.values.len());
                let values = &b.values[..len];
                let bins = *self.shapes[unit.point as usize]
                    .get(obs)
                    .ok_or_else(|| bad(format!("no observable {obs}")))?;
                if b.first_bin as usize + len > bins {
                    return Err(bad(format!(
                        "values for bins {}..{} of observable {obs}, which has {bins}",
                        b.first_bin,
                        b.first_bin as usize + len
                    )));
                }
                if obs == 0 {
                    l.bins_seen = l.bins_seen.max(b.first_bin + len as u32);
                }
                l.current.push((b.observable, b.first_bin, values.to_vec()));
                worker::models::digest_samples(&mut l.digest, b.observable, b.first_bin, values);
                if self.keep_traces {
                    l.current_trace.samples(b.observable, b.first_bin, values);
                }
                Ok(None)
            }
            batch_kind::BLOB => {
                let (step, total) = (b.values[0] as u64, b.values[1] as usize);
                if b.first_bin == 0 {
                    l.blobs.push(Blob {
                        realization: b.realization,
                        step,
                        bytes: Vec::with_capacity(total),
                    });
                }
                let blob = l
                    .blobs
                    .last_mut()
                    .filter(|x| x.step == step && x.realization == b.realization)
                    .ok_or_else(|| bad("blob chunk without its start".into()))?;
                proto::wire::append_chunk(&mut blob.bytes, total, b);
                Ok(None)
            }
            batch_kind::CHECKPOINT => {
                let (step, total) = (b.values[0] as u64, b.values[1] as usize);
                if b.first_bin == 0 {
                    l.incoming = Some((step, total, Vec::with_capacity(total)));
                }
                let Some((_, _, bytes)) = l.incoming.as_mut().filter(|x| x.0 == step) else {
                    return Err(bad("checkpoint chunk without its start".into()));
                };
                proto::wire::append_chunk(bytes, total, b);
                if bytes.len() < total {
                    return Ok(None);
                }
                let (_, _, envelope) = l.incoming.take().expect("matched above");
                let c = proto::Checkpoint::from_bytes(&envelope)
                    .map_err(|e| bad(format!("undecodable checkpoint: {e}")))?;
                if c.digest != l.digest.finish() || c.step != step {
                    return Err(LedgerError::DigestMismatch {
                        unit: unit.id,
                        realization: b.realization,
                    });
                }
                let (from_step, from_values, from_blobs) = match &l.checkpoint {
                    Some(m) => (m.step, m.values, m.blobs),
                    None => (
                        0,
                        0,
                        l.blobs
                            .iter()
                            .position(|x| x.realization == b.realization)
                            .unwrap_or(l.blobs.len()),
                    ),
                };
                let record = CheckpointRecord {
                    point: unit.point,
                    realization: b.realization,
                    from_step,
                    step,
                    digest: c.digest,
                    state: c.state,
                    values: l.current[from_values..].to_vec(),
                    blobs: l.blobs[from_blobs..].to_vec(),
                };
                l.checkpoint = Some(Mark {
                    step,
                    digest: c.digest,
                    envelope,
                    values: l.current.len(),
                    blobs: l.blobs.len(),
                });
                self.checkpoints += 1;
                self.checkpoint_bytes += total as u64;
                Ok(Some(Event::Checkpoint(record)))
            }
            batch_kind::REALIZATION_DONE => {
                let digest = l.digest.finish();
                if b.realization != l.next_realization || b.values[0] as u64 != digest {
                    return Err(LedgerError::DigestMismatch {
                        unit: unit.id,
                        realization: b.realization,
                    });
                }
                let batch = (b.realization % BATCHES as u64) as usize;
                let shape = &self.shapes[unit.point as usize];
                for (obs, first, values) in std::mem::take(&mut l.current) {
                    l.staging[obs as usize][batch]
                        .get_or_insert_with(|| BinSums::new(shape[obs as usize]))
                        .add(first as usize, &values)
                        .map_err(|e| bad(e.to_string()))?;
                }
                l.digests.push(digest);
                l.compute_ns += b.values[1].max(0) as u64;
                l.digest = Digest::default();
                l.checkpoint = None;
                l.bins_seen = 0;
                l.next_realization += 1;
                if self.keep_traces {
                    l.traces
                        .push((b.realization, std::mem::take(&mut l.current_trace).0));
                }
                self.realizations_received += 1;
                l.since_progress += 1;
                let every = self.every.get(unit.point as usize).copied().unwrap_or(0);
                let end = unit.first_realization + unit.realizations;
                let dropped = self.state[l.unit as usize] == UnitState::Dropped;
                if every > 0 && l.since_progress >= every && l.next_realization < end && !dropped {
                    l.since_progress = 0;
                    return Ok(Some(Event::Progress(UnitProgress {
                        point: unit.point,
                        first_realization: unit.first_realization,
                        realizations: unit.realizations,
                        next_realization: l.next_realization,
                        digests: l.digests.clone(),
                        compute_ns: l.compute_ns,
                        sums: l.staging.clone(),
                        traces: l.traces.clone(),
                        blobs: l.blobs.clone(),
                    })));
                }
                Ok(None)
            }
            batch_kind::UNIT_DONE => {
                if l.digests.len() as u64 != unit.realizations {
                    return Err(bad(format!(
                        "unit done after {} of {} realizations",
                        l.digests.len(),
                        unit.realizations
                    )));
                }
                let l = self.leases.remove(&b.lease).expect("looked up above");
                if let Some(h) = self.held.get_mut(&l.worker) {
                    *h = h.saturating_sub(1);
                }
                if self.state[l.unit as usize] == UnitState::Dropped {
                    return Ok(None);
                }
                if !self.defer_merge {
                    self.add_sums(unit.point as usize, &l.staging);
                }
                self.state[l.unit as usize] = UnitState::Committed;
                self.committed += 1;
                Ok(Some(Event::Committed(Committed {
                    unit,
                    worker: l.worker,
                    lease: b.lease,
                    digests: l.digests,
                    wall_ns: b.values[0].max(0) as u64,
                    kernel_ns: l.compute_ns,
                    traces: l.traces,
                    blobs: l.blobs,
                    sums: l.staging,
                })))
            }
            k => Err(bad(format!("unknown batch kind {k}"))),
        }
    }

    fn add_sums(&mut self, point: usize, sums: &[Vec<Option<BinSums>>]) {
        for (obs, parts) in sums.iter().enumerate() {
            for (batch, part) in parts.iter().enumerate() {
                if let Some(part) = part {
                    self.batches[point][obs][batch].merge(part);
                    self.ensemble[point][obs].merge(part);
                }
            }
        }
    }

    /// Checkpoints received, and their total size in bytes.
    pub fn checkpoints(&self) -> (u64, u64) {
        (self.checkpoints, self.checkpoint_bytes)
    }

    /// Realizations continued from a checkpoint (of a dead worker, or of a killed run's file),
    /// and the steps they kept so (not computed again).
    pub fn resumed_from_checkpoints(&self) -> (u64, u64) {
        (self.resumed_from_checkpoint, self.steps_kept)
    }

    /// Whether every unit is committed.
    pub fn is_complete(&self) -> bool {
        self.committed + self.dropped == self.units.len()
    }

    /// Whether some unit is pending (not leased, not committed).
    pub fn has_pending(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Units committed so far, and in all.
    pub fn progress(&self) -> (usize, usize) {
        (self.committed, self.units.len())
    }

    /// Units of dead workers that were resumed from their last completed realization, and the
    /// realizations that were kept so (not computed again).
    pub fn resumed(&self) -> (u64, u64) {
        (self.units_resumed, self.realizations_kept)
    }

    /// Realizations received (completed by workers) and not lost.
    pub fn realizations_received(&self) -> u64 {
        self.realizations_received
    }

    /// Realizations done, counting each one in progress by the part of its bins it has sent
    /// (a tapping replica at tap 40 of 400 counts 0.1): what a progress bar shows.
    pub fn realizations_done(&self) -> f64 {
        let partial: f64 = self
            .leases
            .values()
            .map(|l| {
                let point = self.units[l.unit as usize].point as usize;
                let bins = self.shapes[point].first().copied().unwrap_or(0);
                if bins == 0 {
                    0.0
                } else {
                    (f64::from(l.bins_seen) / bins as f64).min(1.0)
                }
            })
            .sum();
        self.realizations_received as f64 + partial
    }

    /// Ensemble sums of point `p`, observable `o`.
    pub fn ensemble(&self, p: usize, o: usize) -> &BinSums {
        &self.ensemble[p][o]
    }

    /// All ensemble sums, by point then observable.
    pub fn ensembles(&self) -> &[Vec<BinSums>] {
        &self.ensemble
    }

    /// Batch sums by point, observable, then batch (realization r is in batch r mod
    /// [`BATCHES`]).
    pub fn batches(&self) -> &[Vec<Vec<BinSums>>] {
        &self.batches
    }

    /// The units.
    pub fn units(&self) -> &[Unit] {
        &self.units
    }
}

#[cfg(test)]
mod tests;
