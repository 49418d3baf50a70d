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

use crate::domain::accumulate::BinSums;
use crate::runfile::records::{Blob, CheckpointRecord, UnitProgress};
use proto::digest::Digest;
use proto::wire::{SampleBatch, batch_kind};
use std::collections::{HashMap, VecDeque};
use worker::models::{SampleSink, SeriesVec};

/// Independent sub-ensembles kept beside the full ensemble: realization r belongs to batch
/// r mod BATCHES. Their curves give honest standard errors of fitted parameters (bins of one
/// realization are correlated, so a weighted fit's own covariance understates them).
pub const BATCHES: usize = 16;

/// A work unit: a range of realizations of one parameter point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Unit id (index in the ledger).
    pub id: u64,
    /// Parameter point.
    pub point: u32,
    /// First realization index.
    pub first_realization: u64,
    /// Number of realizations.
    pub realizations: u64,
}

/// Splits each point's realizations into units of at most `unit_size`, point by point.
pub fn plan_units(realizations_per_point: &[u64], unit_size: u64) -> Vec<Unit> {
    plan_shard_units(realizations_per_point, unit_size, 0, 1)
}

/// The realizations of a point with `realizations` of them that shard `index` of `count`
/// owns: the `index`-th of `count` contiguous blocks, `[⌊R·i/n⌋, ⌊R·(i+1)/n⌋)`. The blocks of
/// all shards cover every realization exactly once, and do not depend on the unit size or
/// the worker count.
pub fn shard_block(realizations: u64, index: u32, count: u32) -> std::ops::Range<u64> {
    let at = |i: u32| (u128::from(realizations) * u128::from(i) / u128::from(count)) as u64;
    at(index)..at(index + 1)
}

/// Units of shard `index` of `count` ([`shard_block`] of each point, split into units of at
/// most `unit_size`, point by point); ids count from 0 within the shard.
pub fn plan_shard_units(
    realizations_per_point: &[u64],
    unit_size: u64,
    index: u32,
    count: u32,
) -> Vec<Unit> {
    let mut units = Vec::new();
    for (p, &r) in realizations_per_point.iter().enumerate() {
        let block = shard_block(r, index, count);
        let (mut first, n) = (block.start, block.end);
        while first < n {
            let count = unit_size.min(n - first);
            units.push(Unit {
                id: units.len() as u64,
                point: p as u32,
                first_realization: first,
                realizations: count,
            });
            first += count;
        }
    }
    units
}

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

    /// Marks the pending unit of `point` with realizations `first..first + realizations`
    /// committed with the exact `sums` it committed before (per observable and batch, as in
    /// [`Committed::sums`]): a unit kept from a killed run's file.
    pub fn restore(
        &mut self,
        point: u32,
        first: u64,
        realizations: u64,
        sums: &[Vec<Option<BinSums>>],
    ) -> Result<(), LedgerError> {
        let bad = |reason: String| LedgerError::Malformed { unit: 0, reason };
        let i = self
            .units
            .iter()
            .position(|u| {
                u.point == point && u.first_realization == first && u.realizations == realizations
            })
            .ok_or_else(|| {
                bad(format!(
                    "no unit of point {point} with realizations {first}..{}",
                    first + realizations
                ))
            })?;
        if self.state[i] != UnitState::Pending {
            return Err(bad(format!("unit {i} restored twice")));
        }
        let shape = &self.shapes[point as usize];
        let fits = sums.len() == shape.len()
            && sums.iter().zip(shape).all(|(parts, &bins)| {
                parts.len() == BATCHES && parts.iter().flatten().all(|b| b.len() == bins)
            });
        if !fits {
            return Err(bad(format!("sums of unit {i} have the wrong shape")));
        }
        self.pending.retain(|&u| u != i as u64);
        self.add_sums(point as usize, sums);
        self.state[i] = UnitState::Committed;
        self.committed += 1;
        self.realizations_received += realizations;
        Ok(())
    }

    /// Continues realization `c.realization` of point `c.point` from a checkpoint a killed
    /// run's file kept (`c` joined from step 0, [`CheckpointRecord::join`]): the pending unit
    /// that holds it will resume from it, if the realization is the unit's first or the one
    /// after the unit's restored progress ([`Ledger::restore_progress`], called first).
    /// Returns false (and changes nothing) otherwise: the unit's earlier realizations would be
    /// missing.
    pub fn restore_checkpoint(&mut self, c: &CheckpointRecord) -> bool {
        let Some(i) = self.units.iter().position(|u| {
            u.point == c.point
                && (u.first_realization..u.first_realization + u.realizations)
                    .contains(&c.realization)
        }) else {
            return false;
        };
        if self.state[i] != UnitState::Pending || c.from_step != 0 {
            return false;
        }
        let resume = Resume {
            envelope: c.envelope().to_bytes(),
            digest: c.digest,
            step: c.step,
            current: c.values.clone(),
        };
        match self.partial.get_mut(&(i as u64)) {
            // the unit's earlier realizations are restored ([`Ledger::restore_progress`]),
            // and this is the one after them
            Some(p) if p.next_realization == c.realization && p.resume.is_none() => {
                p.blobs.extend(c.blobs.iter().cloned());
                p.resume = Some(resume);
            }
            None if self.units[i].first_realization == c.realization => {
                let observables = self.shapes[c.point as usize].len();
                self.partial.insert(
                    i as u64,
                    Partial {
                        staging: vec![vec![None; BATCHES]; observables],
                        next_realization: c.realization,
                        digests: Vec::new(),
                        compute_ns: 0,
                        traces: Vec::new(),
                        blobs: c.blobs.clone(),
                        resume: Some(resume),
                    },
                );
            }
            _ => return false,
        }
        self.resumed_from_checkpoint += 1;
        self.steps_kept += c.step;
        true
    }

    /// Continues a unit from the [`UnitProgress`] a killed run's file kept: its completed
    /// realizations count, and its lease starts at `next_realization`. Returns false (and
    /// changes nothing) if the unit is not pending or the record does not fit it.
    pub fn restore_progress(&mut self, u: &UnitProgress) -> bool {
        let Some(i) = self.units.iter().position(|x| {
            x.point == u.point
                && x.first_realization == u.first_realization
                && x.realizations == u.realizations
        }) else {
            return false;
        };
        let shape = &self.shapes[u.point as usize];
        let fits = u.sums.len() == shape.len()
            && u.sums.iter().zip(shape).all(|(parts, &bins)| {
                parts.len() == BATCHES && parts.iter().flatten().all(|b| b.len() == bins)
            })
            && u.next_realization == u.first_realization + u.digests.len() as u64
            && u.next_realization < u.first_realization + u.realizations;
        if self.state[i] != UnitState::Pending || self.partial.contains_key(&(i as u64)) || !fits {
            return false;
        }
        self.units_resumed += 1;
        self.realizations_kept += u.digests.len() as u64;
        self.partial.insert(
            i as u64,
            Partial {
                staging: u.sums.clone(),
                next_realization: u.next_realization,
                digests: u.digests.clone(),
                compute_ns: u.compute_ns,
                traces: u.traces.clone(),
                blobs: u.blobs.clone(),
                resume: None,
            },
        );
        true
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
mod tests {
    use super::*;
    use proto::wire::{SampleBatch, batch_kind};

    fn values(lease: u64, r: u64, v: &[i64]) -> SampleBatch {
        let mut b = SampleBatch::new(batch_kind::VALUES, lease, r);
        b.len = v.len() as u32;
        b.values[..v.len()].copy_from_slice(v);
        b
    }

    fn done(lease: u64, r: u64, v: &[i64]) -> SampleBatch {
        let mut d = Digest::default();
        d.bytes(&0u32.to_le_bytes());
        for &x in v {
            d.value(x);
        }
        let mut b = SampleBatch::new(batch_kind::REALIZATION_DONE, lease, r);
        b.values[0] = d.finish() as i64;
        b
    }

    fn run_unit(l: &mut Ledger, worker: u32, finish: bool) -> Option<Committed> {
        let (lease, unit) = l.lease(worker)?;
        for r in unit.first_realization..unit.first_realization + unit.realizations {
            let v = [r as i64, 2 * r as i64];
            assert!(l.on_batch(&values(lease, r, &v)).unwrap().is_none());
            assert!(l.on_batch(&done(lease, r, &v)).unwrap().is_none());
        }
        if !finish {
            return None;
        }
        match l
            .on_batch(&SampleBatch::new(batch_kind::UNIT_DONE, lease, 0))
            .unwrap()
        {
            Some(Event::Committed(c)) => Some(c),
            _ => None,
        }
    }

    #[test]
    fn a_realization_in_progress_counts_by_the_part_of_its_bins_sent() {
        // one unit of 2 realizations of 4 bins
        let mut l = Ledger::new(plan_units(&[2], 2), vec![vec![4]], false);
        let (lease, _) = l.lease(0).unwrap();
        assert_eq!(l.realizations_done(), 0.0);
        l.on_batch(&values(lease, 0, &[1])).unwrap();
        assert_eq!(l.realizations_done(), 0.25);
        let mut more = values(lease, 0, &[2, 3]);
        more.first_bin = 1;
        l.on_batch(&more).unwrap();
        assert_eq!(l.realizations_done(), 0.75);
        // the whole realization: one done, the next at 0
        l.on_batch(&done(lease, 0, &[1, 2, 3])).unwrap();
        assert_eq!(l.realizations_done(), 1.0);
    }

    #[test]
    fn restored_units_count_as_committed_with_their_sums() {
        let mut whole = Ledger::new(plan_units(&[9], 3), vec![vec![2]], false);
        let mut kept = Vec::new();
        while let Some(c) = run_unit(&mut whole, 0, true) {
            kept.push(c);
        }
        let mut l = Ledger::new(plan_units(&[9], 3), vec![vec![2]], false);
        let c = &kept[1];
        l.restore(0, c.unit.first_realization, 3, &c.sums).unwrap();
        assert!(l.restore(0, c.unit.first_realization, 3, &c.sums).is_err());
        assert!(l.restore(0, 1, 3, &c.sums).is_err(), "no such unit");
        // the others are run; the restored one is not handed out again
        while run_unit(&mut l, 0, true).is_some() {}
        assert!(l.is_complete());
        assert_eq!(l.ensembles(), whole.ensembles());
        assert_eq!(l.batches(), whole.batches());
    }

    #[test]
    fn units_cover_every_realization_once() {
        let u = plan_units(&[10, 3], 4);
        assert_eq!(
            u.iter().map(|u| u.realizations).collect::<Vec<_>>(),
            vec![4, 4, 2, 3]
        );
        assert_eq!(u[3].point, 1);
    }

    #[test]
    fn shards_cover_every_realization_once_whatever_the_unit_size() {
        for (r, n) in [(10u64, 3u32), (2, 3), (0, 2), (1_000_003, 7), (5, 1)] {
            let mut seen = vec![0u32; r as usize];
            for i in 0..n {
                for u in plan_shard_units(&[r], 4, i, n) {
                    assert!(shard_block(r, i, n).contains(&u.first_realization));
                    for k in u.first_realization..u.first_realization + u.realizations {
                        seen[k as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "R = {r}, n = {n}");
        }
        assert_eq!(shard_block(10, 1, 3), 3..6);
        assert_eq!(plan_shard_units(&[10, 3], 4, 0, 1), plan_units(&[10, 3], 4));
    }

    #[test]
    fn a_lost_worker_never_double_counts() {
        let mut l = Ledger::new(plan_units(&[9], 3), vec![vec![2]], false);
        run_unit(&mut l, 0, true).unwrap();
        // worker 1 takes unit 1, streams everything but dies before the completion mark
        run_unit(&mut l, 1, false);
        assert_eq!(l.worker_lost(1), 1);
        assert_eq!(l.resumed(), (1, 3), "its 3 completed realizations are kept");
        // a late mark of the revoked lease is ignored
        assert!(
            l.on_batch(&SampleBatch::new(batch_kind::UNIT_DONE, 2, 0))
                .unwrap()
                .is_none()
        );
        while run_unit(&mut l, 0, true).is_some() {}
        assert!(l.is_complete());
        let e = l.ensemble(0, 0);
        assert_eq!(e.n, vec![9, 9]);
        assert_eq!(e.sum, vec![36, 72]);
    }

    #[test]
    fn a_dead_workers_unit_resumes_after_its_last_completed_realization() {
        let reference = {
            let mut l = Ledger::new(plan_units(&[10], 10), vec![vec![2]], false);
            run_unit(&mut l, 0, true).unwrap();
            l.ensembles().to_vec()
        };
        let mut l = Ledger::new(plan_units(&[10], 10), vec![vec![2]], false);
        let (lease, unit) = l.lease(1).unwrap();
        assert_eq!((unit.first_realization, unit.realizations), (0, 10));
        for r in 0..4u64 {
            let v = [r as i64, 2 * r as i64];
            l.on_batch(&values(lease, r, &v)).unwrap();
            l.on_batch(&done(lease, r, &v)).unwrap();
        }
        // realization 4 is half sent when the worker dies
        l.on_batch(&values(lease, 4, &[4, 8])).unwrap();
        l.worker_lost(1);
        assert_eq!(l.resumed(), (1, 4));
        let (_, unit) = l.lease(0).unwrap();
        assert_eq!((unit.first_realization, unit.realizations), (4, 6));
        // the new lease's realizations 4..10 complete the unit, exactly once each
        l.worker_lost(0);
        let c = run_unit(&mut l, 2, true).unwrap();
        assert_eq!(c.digests.len(), 10);
        assert_eq!(l.ensembles(), &reference[..]);
    }

    fn record(from_step: u64, step: u64) -> CheckpointRecord {
        CheckpointRecord {
            point: 0,
            realization: 3,
            from_step,
            step,
            digest: step * 11,
            state: vec![step as u8],
            values: vec![(0, from_step as u32, vec![from_step as i64])],
            blobs: Vec::new(),
        }
    }

    #[test]
    fn checkpoint_records_join_along_their_steps() {
        let (a, b, c) = (record(0, 2), record(2, 4), record(4, 6));
        // any order, duplicates (a replica continued twice from step 2), a stray record
        let stray = record(5, 9);
        let joined = CheckpointRecord::join(&[&c, &a, &b, &b, &stray]).unwrap();
        assert_eq!((joined.from_step, joined.step), (0, 6));
        assert_eq!((joined.digest, joined.state.clone()), (66, vec![6]));
        assert_eq!(
            joined.values,
            vec![(0, 0, vec![0]), (0, 2, vec![2]), (0, 4, vec![4])]
        );
        // a gap ends the chain; no record from step 0: nothing to continue from
        assert_eq!(CheckpointRecord::join(&[&a, &c]).unwrap().step, 2);
        assert!(CheckpointRecord::join(&[&b, &c]).is_none());
    }

    #[test]
    fn a_unit_continues_from_its_latest_progress() {
        let reference = {
            let mut l = Ledger::new(plan_units(&[10], 10), vec![vec![2]], true);
            run_unit(&mut l, 0, true).unwrap()
        };
        // every 3 realizations: progress after 3, 6 and 9 (not after 10: the unit is done)
        let mut l = Ledger::new(plan_units(&[10], 10), vec![vec![2]], true);
        l.set_checkpoint_intervals(vec![3]);
        let (lease, _) = l.lease(0).unwrap();
        let mut progress = Vec::new();
        for r in 0..7u64 {
            let v = [r as i64, 2 * r as i64];
            l.on_batch(&values(lease, r, &v)).unwrap();
            if let Some(Event::Progress(p)) = l.on_batch(&done(lease, r, &v)).unwrap() {
                progress.push(p);
            }
        }
        assert_eq!(
            progress
                .iter()
                .map(|p| p.next_realization)
                .collect::<Vec<_>>(),
            vec![3, 6]
        );
        // a new coordinator continues the unit after the latest: realizations 6..10 only
        let mut resumed = Ledger::new(plan_units(&[10], 10), vec![vec![2]], true);
        assert!(resumed.restore_progress(&progress[1]));
        assert!(!resumed.restore_progress(&progress[0]), "restored once");
        assert_eq!(resumed.resumed(), (1, 6));
        let (_, unit) = resumed.lease(1).unwrap();
        assert_eq!((unit.first_realization, unit.realizations), (6, 4));
        resumed.worker_lost(1);
        let c = run_unit(&mut resumed, 2, true).unwrap();
        assert_eq!(c.digests, reference.digests);
        assert_eq!(c.sums, reference.sums);
        assert_eq!(c.traces, reference.traces);
    }

    #[test]
    fn corrupted_stream_is_detected() {
        let mut l = Ledger::new(plan_units(&[1], 1), vec![vec![2]], false);
        let (lease, _) = l.lease(0).unwrap();
        l.on_batch(&values(lease, 0, &[1, 2])).unwrap();
        let err = l.on_batch(&done(lease, 0, &[1, 3])).unwrap_err();
        assert!(matches!(err, LedgerError::DigestMismatch { .. }), "{err}");
    }

    #[test]
    fn a_worker_holds_at_most_two_leases_until_its_samples_are_in() {
        let mut l = Ledger::new(plan_units(&[10], 1), vec![vec![2]], false);
        let (first, _) = l.lease(0).unwrap();
        let (second, _) = l.lease(0).unwrap();
        // the coordinator has not read worker 0's samples yet: it waits, others do not
        assert!(l.lease(0).is_none());
        assert!(l.lease(1).is_some());
        for (lease, r) in [(first, 0), (second, 1)] {
            l.on_batch(&values(lease, r, &[1, 1])).unwrap();
            l.on_batch(&done(lease, r, &[1, 1])).unwrap();
        }
        l.on_batch(&SampleBatch::new(batch_kind::UNIT_DONE, first, 0))
            .unwrap()
            .unwrap();
        assert!(l.lease(0).is_some(), "a committed lease frees a slot");
        assert!(l.lease(0).is_none());
        // a lost worker's slots are freed with its leases
        assert_eq!(l.worker_lost(0), 2);
        assert!(l.lease(0).is_some());
    }

    #[test]
    fn ensembles_do_not_depend_on_unit_size() {
        let run = |unit: u64| {
            let mut l = Ledger::new(plan_units(&[40], unit), vec![vec![2]], false);
            while run_unit(&mut l, 0, true).is_some() {}
            assert!(l.is_complete());
            (l.ensembles().to_vec(), l.batches().to_vec())
        };
        let reference = run(1);
        assert_eq!(reference.0[0][0].n, vec![40, 40]);
        // realization r is in batch r mod 16: batch 3 holds r = 3, 19, 35
        assert_eq!(reference.1[0][0][3].sum, vec![57, 114]);
        for unit in [3, 16, 17, 40] {
            assert_eq!(run(unit), reference, "unit size {unit}");
        }
    }
}
