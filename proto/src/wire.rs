//! iceoryx2 payloads and service names. Every payload is `#[repr(C)]`, [`ZeroCopySend`], has an
//! explicit type name, and holds no heap data or pointers.
//!
//! Two services per run, their names carrying the run id so that concurrent runs and stale
//! resources of crashed runs never meet:
//! - `granular/<run>/work`: request–response. A worker sends [`WorkRequest::hello`] once (the
//!   reply carries the plan or a refusal), then [`WorkRequest::next`] whenever it is idle; the
//!   reply is a lease on one unit or "done". A unit has exactly one owner at a time. A lease
//!   on a unit that continues from a checkpoint says how long it is, and the worker fetches
//!   it with [`WorkRequest::checkpoint`] in pieces of [`PLAN_CAPACITY`] bytes.
//! - `granular/<run>/samples`: publish–subscribe from all workers to the coordinator, lossless:
//!   no safe overflow, publishers retry until delivered, so a slow coordinator throttles the
//!   workers instead of losing data. Messages of one publisher arrive in order.
#![allow(unsafe_code)] // the ZeroCopySend derive emits `unsafe impl`

use iceoryx2::prelude::ZeroCopySend;

/// Capacity of [`WorkResponse::plan`]: the postcard-encoded plan must fit.
pub const PLAN_CAPACITY: usize = 16 * 1024;
/// Values carried by one [`SampleBatch`].
pub const BATCH_VALUES: usize = 512;
/// Capacity of a refusal message.
pub const MESSAGE_CAPACITY: usize = 256;
/// Sentinel for "no value" in a bin (e.g. a first-passage level a lattice never reached).
pub const ABSENT: i64 = i64::MIN;

/// Name of the work (request–response) service of a run.
pub fn work_service(run_id: &str) -> String {
    format!("granular/{run_id}/work")
}

/// Name of the samples (publish–subscribe) service of a run.
pub fn samples_service(run_id: &str) -> String {
    format!("granular/{run_id}/samples")
}

/// Kinds of [`WorkRequest`].
pub mod request_kind {
    /// First message of a worker: protocol version check, asks for the plan.
    pub const HELLO: u32 = 0;
    /// Asks for the next unit.
    pub const NEXT: u32 = 1;
    /// Asks for the bytes from `offset` of the checkpoint of lease `lease` (a unit whose lease
    /// said `checkpoint_len > 0`).
    pub const CHECKPOINT: u32 = 2;
}

/// Kinds of [`WorkResponse`].
pub mod response_kind {
    /// Hello accepted: `plan[..plan_len]` is the postcard-encoded plan.
    pub const PLAN: u32 = 0;
    /// A lease on a unit.
    pub const UNIT: u32 = 1;
    /// No more units: the worker should exit.
    pub const DONE: u32 = 2;
    /// Hello refused: `message[..message_len]` says why (UTF-8).
    pub const REFUSED: u32 = 3;
    /// Nothing to hand out right now (all remaining units are leased): ask again shortly.
    pub const WAIT: u32 = 4;
    /// Bytes of a checkpoint: `plan[..plan_len]` are its bytes from the requested offset,
    /// `checkpoint_len` its total length.
    pub const CHECKPOINT: u32 = 5;
}

/// A worker's request on the work service.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("granular::WorkRequest")]
#[repr(C)]
pub struct WorkRequest {
    /// One of [`request_kind`].
    pub kind: u32,
    /// The protocol version the worker speaks.
    pub protocol_version: u32,
    /// Worker index given on its command line.
    pub worker: u32,
    /// The worker's process id.
    pub pid: u32,
    /// Lease whose checkpoint is asked for (kind CHECKPOINT).
    pub lease: u64,
    /// Offset of the checkpoint bytes asked for (kind CHECKPOINT).
    pub offset: u64,
}

impl WorkRequest {
    /// The hello of worker `worker`.
    pub fn hello(worker: u32, protocol_version: u32) -> Self {
        Self {
            kind: request_kind::HELLO,
            protocol_version,
            worker,
            pid: std::process::id(),
            lease: 0,
            offset: 0,
        }
    }

    /// "Give me the next unit."
    pub fn next(worker: u32) -> Self {
        Self {
            kind: request_kind::NEXT,
            protocol_version: crate::PROTOCOL_VERSION,
            worker,
            pid: std::process::id(),
            lease: 0,
            offset: 0,
        }
    }

    /// "Send me the checkpoint of `lease` from byte `offset` on."
    pub fn checkpoint(worker: u32, lease: u64, offset: u64) -> Self {
        Self {
            kind: request_kind::CHECKPOINT,
            lease,
            offset,
            ..Self::next(worker)
        }
    }
}

/// The coordinator's reply on the work service.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("granular::WorkResponse")]
#[repr(C)]
pub struct WorkResponse {
    /// One of [`response_kind`].
    pub kind: u32,
    /// Parameter point of the unit.
    pub point: u32,
    /// Lease id (unique within the run); every sample of the unit carries it.
    pub lease: u64,
    /// Unit id.
    pub unit: u64,
    /// First realization index of the unit.
    pub first_realization: u64,
    /// Number of realizations in the unit.
    pub realizations: u64,
    /// Kind UNIT: length of the checkpoint the unit's first realization continues from (0:
    /// it starts afresh); kind CHECKPOINT: the checkpoint's total length.
    pub checkpoint_len: u64,
    /// Valid bytes of `plan`.
    pub plan_len: u32,
    /// Valid bytes of `message`.
    pub message_len: u32,
    /// Postcard-encoded [`crate::Plan`] (kind PLAN), or checkpoint bytes (kind CHECKPOINT).
    pub plan: [u8; PLAN_CAPACITY],
    /// Refusal reason (kind REFUSED).
    pub message: [u8; MESSAGE_CAPACITY],
}

impl WorkResponse {
    /// An empty response of `kind`.
    pub fn of_kind(kind: u32) -> Self {
        Self {
            kind,
            point: 0,
            lease: 0,
            unit: 0,
            first_realization: 0,
            realizations: 0,
            checkpoint_len: 0,
            plan_len: 0,
            message_len: 0,
            plan: [0; PLAN_CAPACITY],
            message: [0; MESSAGE_CAPACITY],
        }
    }

    /// A refusal with a reason (truncated to [`MESSAGE_CAPACITY`] bytes).
    pub fn refused(reason: &str) -> Self {
        let mut r = Self::of_kind(response_kind::REFUSED);
        let n = reason.len().min(MESSAGE_CAPACITY);
        r.message[..n].copy_from_slice(&reason.as_bytes()[..n]);
        r.message_len = n as u32;
        r
    }

    /// The refusal reason.
    pub fn message(&self) -> String {
        String::from_utf8_lossy(&self.message[..self.message_len as usize]).into_owned()
    }
}

/// Kinds of [`SampleBatch`].
pub mod batch_kind {
    /// `values[..len]` are quantised values of `observable` for bins `first_bin..`.
    pub const VALUES: u32 = 0;
    /// Realization `realization` is complete; `values[0]` is its digest (as i64 bits),
    /// `values[1]` its compute time in nanoseconds.
    pub const REALIZATION_DONE: u32 = 1;
    /// The unit of `lease` is complete; `values[0]` is its compute time in nanoseconds.
    pub const UNIT_DONE: u32 = 2;
    /// Chunk `first_bin` of an opaque record (a packing snapshot) of realization
    /// `realization`: `values[0]` is the model's step index, `values[1]` the record's total
    /// length in bytes, `values[2..len]` its bytes packed little-endian, [`BLOB_CHUNK_BYTES`]
    /// per chunk (the last chunk may be shorter). Chunks arrive in order.
    pub const BLOB: u32 = 3;
    /// Chunk `first_bin` of a checkpoint of realization `realization` (a postcard-encoded
    /// [`crate::Checkpoint`]), chunked as [`BLOB`]: `values[0]` is the checkpoint's step,
    /// `values[1]` its length in bytes, `values[2..len]` its bytes. Everything the realization
    /// sent before it is part of the checkpoint; everything after, not.
    pub const CHECKPOINT: u32 = 4;
}

/// Bytes of a blob or checkpoint carried by one [`SampleBatch`] (see [`chunked`]).
pub const BLOB_CHUNK_BYTES: usize = (BATCH_VALUES - 2) * 8;

/// A batch of binned values, or a completion mark, from a worker.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("granular::SampleBatch")]
#[repr(C)]
pub struct SampleBatch {
    /// One of [`batch_kind`].
    pub kind: u32,
    /// Observable index within the point's model.
    pub observable: u32,
    /// Lease the values belong to.
    pub lease: u64,
    /// Realization index.
    pub realization: u64,
    /// Index of the first bin of `values`.
    pub first_bin: u32,
    /// Valid entries of `values`.
    pub len: u32,
    /// Worker's wall clock when the batch was sent (ns since the Unix epoch): the coordinator
    /// measures delivery latency from it.
    pub sent_unix_ns: u64,
    /// Quantised values (see the model's observable quantum); [`ABSENT`] for none.
    pub values: [i64; BATCH_VALUES],
}

impl SampleBatch {
    /// An empty batch of `kind` for `lease` and `realization`.
    pub fn new(kind: u32, lease: u64, realization: u64) -> Self {
        Self {
            kind,
            observable: 0,
            lease,
            realization,
            first_bin: 0,
            len: 0,
            sent_unix_ns: 0,
            values: [0; BATCH_VALUES],
        }
    }
}

/// The batches of kind `kind` ([`batch_kind::BLOB`] or [`batch_kind::CHECKPOINT`]) that carry
/// `bytes` of step `step`: the step and the length in `values[0..2]`, then the bytes,
/// little-endian, [`BLOB_CHUNK_BYTES`] per batch, chunk index in `first_bin`.
pub fn chunked(
    kind: u32,
    lease: u64,
    realization: u64,
    step: u64,
    bytes: &[u8],
) -> impl Iterator<Item = SampleBatch> + '_ {
    let chunks = bytes.len().div_ceil(BLOB_CHUNK_BYTES).max(1);
    (0..chunks).map(move |i| {
        let chunk = &bytes[(i * BLOB_CHUNK_BYTES).min(bytes.len())
            ..((i + 1) * BLOB_CHUNK_BYTES).min(bytes.len())];
        let mut batch = SampleBatch::new(kind, lease, realization);
        batch.values[0] = step as i64;
        batch.values[1] = bytes.len() as i64;
        batch.first_bin = i as u32;
        for (w, word) in chunk.chunks(8).enumerate() {
            let mut le = [0u8; 8];
            le[..word.len()].copy_from_slice(word);
            batch.values[2 + w] = i64::from_le_bytes(le);
        }
        batch.len = 2 + chunk.len().div_ceil(8) as u32;
        batch
    })
}

/// Appends the bytes of one batch of [`chunked`] to `buffer`, which is to hold `total` bytes.
pub fn append_chunk(buffer: &mut Vec<u8>, total: usize, batch: &SampleBatch) {
    let len = (batch.len as usize).min(batch.values.len());
    let want = total.saturating_sub(buffer.len()).min(BLOB_CHUNK_BYTES);
    let words = batch.values[2.min(len)..len]
        .iter()
        .flat_map(|w| w.to_le_bytes());
    buffer.extend(words.take(want));
}

/// Nanoseconds since the Unix epoch (0 if the clock is before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_reassemble_for_every_length() {
        for n in [
            0,
            1,
            7,
            8,
            9,
            BLOB_CHUNK_BYTES - 1,
            BLOB_CHUNK_BYTES,
            3 * BLOB_CHUNK_BYTES + 5,
        ] {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 31 % 251) as u8).collect();
            let batches: Vec<SampleBatch> = chunked(batch_kind::BLOB, 1, 2, 3, &bytes).collect();
            assert_eq!(
                batches.len(),
                n.div_ceil(BLOB_CHUNK_BYTES).max(1),
                "n = {n}"
            );
            let mut back = Vec::new();
            for b in &batches {
                assert_eq!((b.values[0], b.values[1]), (3, n as i64));
                append_chunk(&mut back, n, b);
            }
            assert_eq!(back, bytes, "n = {n}");
        }
    }
}
