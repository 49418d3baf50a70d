//! The worker loop: hello, then pull units and stream their samples until told "done".
//!
//! The loop is written against [`WorkerLink`], so the same code runs over iceoryx2 (the
//! `granular-worker` process, [`IpcLink`]) and over in-process channels (the coordinator's
//! unit tests and `--workers 0`).

use crate::models::Plan;
use crate::models::{self, CheckpointSink, SampleSink};
use iceoryx2::port::BackpressureAction;
use iceoryx2::prelude::*;
use proto::wire::{
    BATCH_VALUES, SampleBatch, WorkRequest, WorkResponse, batch_kind, response_kind, unix_ns,
};
use std::time::{Duration, Instant};

/// Errors of the worker loop.
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    /// The coordinator refused the hello (e.g. protocol version mismatch).
    #[error("coordinator refused this worker: {0}")]
    Refused(String),
    /// The coordinator is gone (its process died or it closed the services).
    #[error("coordinator is gone")]
    CoordinatorGone,
    /// The plan in the hello reply could not be decoded.
    #[error("cannot decode the plan: {0}")]
    BadPlan(String),
    /// A model failed.
    #[error(transparent)]
    Model(#[from] models::ModelError),
    /// The transport failed.
    #[error("transport: {0}")]
    Transport(String),
}

/// A worker's side of the transport.
pub trait WorkerLink {
    /// Sends a request and waits for its reply.
    fn request(&mut self, request: WorkRequest) -> Result<Box<WorkResponse>, WorkerError>;
    /// Sends one batch; returns only once it is delivered (lossless).
    fn send(&mut self, batch: &SampleBatch) -> Result<(), WorkerError>;
}

/// Forwards a realization's series to the link in batches of [`BATCH_VALUES`], digesting
/// what it sends, and sends its checkpoints with that digest; keeps its first error.
struct BatchingSink<'a> {
    link: &'a mut dyn WorkerLink,
    lease: u64,
    realization: u64,
    digest: proto::digest::Digest,
    error: Option<WorkerError>,
}

impl SampleSink for BatchingSink<'_> {
    fn samples(&mut self, observable: u32, first_bin: u32, values: &[i64]) {
        models::digest_samples(&mut self.digest, observable, first_bin, values);
        if self.error.is_some() {
            return;
        }
        let mut batch = SampleBatch::new(batch_kind::VALUES, self.lease, self.realization);
        batch.observable = observable;
        for (i, chunk) in values.chunks(BATCH_VALUES).enumerate() {
            batch.first_bin = first_bin + (i * BATCH_VALUES) as u32;
            batch.len = chunk.len() as u32;
            batch.values[..chunk.len()].copy_from_slice(chunk);
            batch.sent_unix_ns = unix_ns();
            if let Err(e) = self.link.send(&batch) {
                self.error = Some(e);
                return;
            }
        }
    }

    fn blob(&mut self, step: u64, bytes: &[u8]) {
        if self.error.is_none() {
            self.error = self.send_chunked(batch_kind::BLOB, step, bytes).err();
        }
    }
}

impl CheckpointSink for BatchingSink<'_> {
    fn checkpoint(&mut self, step: u64, state: &[u8]) -> Result<(), models::ModelError> {
        if self.error.is_none() {
            let c = proto::Checkpoint {
                step,
                digest: self.digest.finish(),
                state: state.to_vec(),
            };
            self.error = self
                .send_chunked(batch_kind::CHECKPOINT, step, &c.to_bytes())
                .err();
        }
        Ok(())
    }
}

impl BatchingSink<'_> {
    /// Sends `bytes` as batches of `kind` ([`batch_kind::BLOB`] or
    /// [`batch_kind::CHECKPOINT`], see [`proto::wire::chunked`]).
    fn send_chunked(&mut self, kind: u32, step: u64, bytes: &[u8]) -> Result<(), WorkerError> {
        for mut batch in proto::wire::chunked(kind, self.lease, self.realization, step, bytes) {
            batch.sent_unix_ns = unix_ns();
            self.link.send(&batch)?;
        }
        Ok(())
    }
}

/// Fetches the checkpoint of `lease` (`len` bytes) from the coordinator.
fn fetch_checkpoint(
    link: &mut dyn WorkerLink,
    worker: u32,
    lease: u64,
    len: u64,
) -> Result<proto::Checkpoint, WorkerError> {
    let mut bytes = Vec::with_capacity(len as usize);
    while (bytes.len() as u64) < len {
        let r = link.request(WorkRequest::checkpoint(worker, lease, bytes.len() as u64))?;
        if r.kind != response_kind::CHECKPOINT || r.checkpoint_len != len || r.plan_len == 0 {
            return Err(WorkerError::Transport(format!(
                "unexpected reply (kind {}, {} of {} bytes) to a checkpoint request",
                r.kind, r.plan_len, r.checkpoint_len
            )));
        }
        bytes.extend_from_slice(&r.plan[..r.plan_len as usize]);
    }
    proto::Checkpoint::from_bytes(&bytes)
        .map_err(|e| WorkerError::Transport(format!("cannot decode a checkpoint: {e}")))
}

/// Digest-computing sink wrapper: feeds the same bytes as the coordinator's ledger.
struct DigestSink<'a, S: SampleSink> {
    inner: &'a mut S,
    digest: proto::digest::Digest,
}

impl<S: SampleSink> SampleSink for DigestSink<'_, S> {
    fn samples(&mut self, observable: u32, first_bin: u32, values: &[i64]) {
        models::digest_samples(&mut self.digest, observable, first_bin, values);
        self.inner.samples(observable, first_bin, values);
    }

    fn blob(&mut self, step: u64, bytes: &[u8]) {
        self.inner.blob(step, bytes);
    }
}

/// What a worker did before it stopped.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct WorkerSummary {
    /// Units completed.
    pub units: u64,
    /// Realizations completed.
    pub realizations: u64,
}

/// Runs one realization into `sink` and returns its digest.
pub fn run_with_digest(
    plan: &Plan,
    point: usize,
    realization: u64,
    sink: &mut impl SampleSink,
) -> Result<u64, models::ModelError> {
    let mut d = DigestSink {
        inner: sink,
        digest: Default::default(),
    };
    models::run_realization(plan, point, realization, &mut d)?;
    Ok(d.digest.finish())
}

/// The worker loop: hello, then units until "done".
pub fn work_loop(link: &mut dyn WorkerLink, worker: u32) -> Result<WorkerSummary, WorkerError> {
    let hello = link.request(WorkRequest::hello(worker, proto::PROTOCOL_VERSION))?;
    let plan = match hello.kind {
        response_kind::PLAN => Plan::from_bytes(&hello.plan[..hello.plan_len as usize])
            .map_err(|e| WorkerError::BadPlan(e.to_string()))?,
        response_kind::REFUSED => return Err(WorkerError::Refused(hello.message())),
        k => {
            return Err(WorkerError::Transport(format!(
                "unexpected reply kind {k} to hello"
            )));
        }
    };
    drop(hello);
    let mut summary = WorkerSummary::default();
    loop {
        let reply = link.request(WorkRequest::next(worker))?;
        match reply.kind {
            response_kind::UNIT => {}
            response_kind::DONE => return Ok(summary),
            response_kind::WAIT => {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            k => return Err(WorkerError::Transport(format!("unexpected reply kind {k}"))),
        }
        let (lease, point) = (reply.lease, reply.point as usize);
        let unit_start = Instant::now();
        let mut resume = match reply.checkpoint_len {
            0 => None,
            len => Some(fetch_checkpoint(link, worker, lease, len)?),
        };
        let spec = plan
            .points
            .get(point)
            .ok_or_else(|| models::ModelError::InvalidParameters(format!("no point {point}")))?;
        for r in reply.first_realization..reply.first_realization + reply.realizations {
            let start = Instant::now();
            let resumed = resume.take();
            let mut sink = BatchingSink {
                link,
                lease,
                realization: r,
                digest: resumed.as_ref().map_or_else(Default::default, |c| {
                    proto::digest::Digest::resume(c.digest)
                }),
                error: None,
            };
            let from = match &resumed {
                Some(c) => {
                    tracing::info!(
                        realization = r,
                        step = c.step,
                        "continuing from a checkpoint"
                    );
                    models::Start::Resume {
                        step: c.step,
                        state: &c.state,
                    }
                }
                None => models::Start::Fresh(Box::new(models::realization_rng(&plan, spec, r))),
            };
            spec.model.run_checkpointed(
                spec.bins.as_ref(),
                from,
                spec.checkpoint_every,
                &mut sink,
            )?;
            let digest = sink.digest.finish();
            if let Some(e) = sink.error {
                return Err(e);
            }
            let mut done = SampleBatch::new(batch_kind::REALIZATION_DONE, lease, r);
            done.len = 2;
            done.values[0] = digest as i64;
            done.values[1] = start.elapsed().as_nanos() as i64;
            done.sent_unix_ns = unix_ns();
            link.send(&done)?;
            summary.realizations += 1;
        }
        let mut done = SampleBatch::new(batch_kind::UNIT_DONE, lease, reply.first_realization);
        done.len = 1;
        done.values[0] = unit_start.elapsed().as_nanos() as i64;
        done.sent_unix_ns = unix_ns();
        link.send(&done)?;
        summary.units += 1;
    }
}

/// Is the process that started us still our parent? (A coordinator that dies re-parents us.)
pub fn parent_alive(coordinator_pid: u32) -> bool {
    std::os::unix::process::parent_id() == coordinator_pid
}

/// Environment variable naming the directory of iceoryx2's node and service files (default:
/// iceoryx2's own, `/tmp/iceoryx2/`). The coordinator's workers inherit it, so a run and its
/// workers always meet; tests use it to get a directory of their own.
pub const IPC_ROOT_ENV: &str = "GRANULAR_IPC_ROOT";

/// The iceoryx2 configuration of the coordinator and its workers: iceoryx2's global one (its
/// config file, or its defaults), with the root directory from [`IPC_ROOT_ENV`] when set, and
/// with iceoryx2's scan for dead nodes on every node creation and destruction switched off.
///
/// That scan lists every node in the directory and probes each one's monitor: with W workers
/// starting and stopping it costs O(W²) file operations (and O(W · stale) after crashes), which
/// made start-up and shutdown of large runs slow. The coordinator cleans stale nodes once, at
/// start (`coordinator::transport::clean_stale_nodes`).
pub fn ipc_config() -> Result<Config, WorkerError> {
    let mut config = Config::global_config().clone();
    if let Some(root) = std::env::var_os(IPC_ROOT_ENV) {
        let mut bytes = root.into_encoded_bytes();
        if !bytes.ends_with(b"/") {
            bytes.push(b'/');
        }
        let path = iceoryx2::prelude::Path::new(&bytes).map_err(|e| {
            WorkerError::Transport(format!(
                "{IPC_ROOT_ENV}={} is not a usable directory name ({e:?})",
                String::from_utf8_lossy(&bytes)
            ))
        })?;
        config.global.set_root_path(&path);
    }
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    Ok(config)
}

/// Yields before a worker waiting for a reply starts to nap.
const REPLY_SPINS: u32 = 16;
/// First and longest nap of a worker waiting for a reply.
const REPLY_NAP_MIN: Duration = Duration::from_micros(20);
const REPLY_NAP_MAX: Duration = Duration::from_millis(1);

/// The worker's side of the iceoryx2 services of a run.
pub struct IpcLink {
    node: Node<ipc::Service>,
    client: iceoryx2::port::client::Client<ipc::Service, WorkRequest, (), WorkResponse, ()>,
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, SampleBatch, ()>,
    coordinator_pid: u32,
    timeout: Duration,
}

impl IpcLink {
    /// Opens the run's services (waiting up to `timeout` for the coordinator to create them).
    pub fn open(
        run_id: &str,
        coordinator_pid: u32,
        timeout: Duration,
    ) -> Result<Self, WorkerError> {
        let t = |e: &dyn std::fmt::Debug| WorkerError::Transport(format!("{e:?}"));
        let config = ipc_config()?;
        let node = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| t(&e))?;
        let work_name: ServiceName = proto::wire::work_service(run_id)
            .as_str()
            .try_into()
            .map_err(|e| t(&e))?;
        let samples_name: ServiceName = proto::wire::samples_service(run_id)
            .as_str()
            .try_into()
            .map_err(|e| t(&e))?;
        let start = Instant::now();
        let (work, samples) = loop {
            let work = node
                .service_builder(&work_name)
                .request_response::<WorkRequest, WorkResponse>()
                .open();
            let samples = node
                .service_builder(&samples_name)
                .publish_subscribe::<SampleBatch>()
                .open();
            match (work, samples) {
                (Ok(w), Ok(s)) => break (w, s),
                (w, s) => {
                    if start.elapsed() > timeout || !parent_alive(coordinator_pid) {
                        return Err(WorkerError::Transport(format!(
                            "cannot open the run's services: {:?} / {:?}",
                            w.err(),
                            s.err()
                        )));
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        };
        let client = work.client_builder().create().map_err(|e| t(&e))?;
        let publisher = samples
            .publisher_builder()
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |_info| {
                // Keep retrying while the coordinator lives; give up when it is gone.
                if parent_alive(coordinator_pid) {
                    std::thread::sleep(Duration::from_micros(50));
                    BackpressureAction::Retry
                } else {
                    BackpressureAction::DiscardDataAndFail
                }
            })
            .create()
            .map_err(|e| t(&e))?;
        Ok(Self {
            node,
            client,
            publisher,
            coordinator_pid,
            timeout,
        })
    }
}

impl WorkerLink for IpcLink {
    fn request(&mut self, request: WorkRequest) -> Result<Box<WorkResponse>, WorkerError> {
        let t = |e: &dyn std::fmt::Debug| WorkerError::Transport(format!("{e:?}"));
        let pending = self.client.send_copy(request).map_err(|e| t(&e))?;
        let start = Instant::now();
        let mut spins = 0u32;
        let mut nap = REPLY_NAP_MIN;
        loop {
            if let Some(resp) = pending.receive().map_err(|e| t(&e))? {
                return Ok(Box::new(*resp));
            }
            if !parent_alive(self.coordinator_pid) {
                return Err(WorkerError::CoordinatorGone);
            }
            if start.elapsed() > self.timeout {
                return Err(WorkerError::Transport(
                    "no reply from the coordinator".into(),
                ));
            }
            // A few yields catch a prompt reply; then naps that double up to REPLY_NAP_MAX,
            // so that hundreds of waiting workers on a few cores leave the CPU to the
            // coordinator they are waiting for (spinning made it starve at W = 256 on 2 cores).
            spins += 1;
            if spins < REPLY_SPINS {
                std::thread::yield_now();
            } else {
                let _ = self.node.wait(nap);
                nap = (nap * 2).min(REPLY_NAP_MAX);
            }
        }
    }

    fn send(&mut self, batch: &SampleBatch) -> Result<(), WorkerError> {
        let mut nap = REPLY_NAP_MIN;
        loop {
            if !parent_alive(self.coordinator_pid) {
                return Err(WorkerError::CoordinatorGone);
            }
            let sample = self
                .publisher
                .loan_uninit()
                .map_err(|e| WorkerError::Transport(format!("{e:?}")))?;
            let recipients = sample.write_payload(*batch).send().map_err(|_| {
                if parent_alive(self.coordinator_pid) {
                    WorkerError::Transport("sample not delivered".into())
                } else {
                    WorkerError::CoordinatorGone
                }
            })?;
            // iceoryx2 reports a sample it dropped as sent to nobody: when this worker's queue
            // is full before the coordinator's subscriber has attached to it (a starved
            // coordinator among hundreds of new workers), it drops the sample rather than
            // block. Sending it again once the subscriber is there loses nothing and keeps
            // the order; the coordinator counts each batch once.
            if recipients > 0 {
                return Ok(());
            }
            std::thread::sleep(nap);
            nap = (nap * 2).min(REPLY_NAP_MAX);
        }
    }
}
