//! Transports between the coordinator and its workers, behind the [`Hub`] trait:
//! - [`IpcHub`]: worker processes (`granular-worker`) over iceoryx2 shared memory;
//! - [`InProcHub`]: worker threads over bounded channels (unit tests, `--workers 0`-style
//!   debugging), with optional fault injection.

use iceoryx2::node::NodeCleanupFailure;
use iceoryx2::prelude::*;
use proto::wire::{SampleBatch, WorkRequest, WorkResponse};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;
use worker::service::{WorkerError, WorkerLink};

/// What the run loop does with incoming traffic.
pub trait Handler {
    /// Answers a worker's request, or None to answer it later: the hub holds the request and
    /// offers it again once [`Handler::generation`] has changed, or after [`DEFER_MAX`] answers
    /// "wait" (so that no worker waits past its reply timeout).
    fn request(&mut self, request: &WorkRequest) -> Option<Box<WorkResponse>>;
    /// Takes one sample batch.
    fn batch(&mut self, batch: &SampleBatch);
    /// Changes whenever a held request might now get an answer (a unit was committed or
    /// returned, the run ended or failed).
    fn generation(&self) -> u64;
}

/// Longest a request is held before it is answered "wait" (the worker asks again).
///
/// Holding requests instead of answering "wait" at once matters with many workers: a worker
/// told to wait asks again 2 ms later, and each answer costs the coordinator O(W) in iceoryx2
/// (the server reclaims returned responses from every client), so 256 idle workers asking
/// 500 times a second starved the coordinator of the CPU it needed to read their samples.
pub const DEFER_MAX: Duration = Duration::from_millis(200);

/// Requests held for a later answer, oldest first: `R` is how to answer one.
struct Deferred<R> {
    queue: std::collections::VecDeque<(R, WorkRequest, std::time::Instant)>,
    offered: u64,
}

impl<R> Default for Deferred<R> {
    fn default() -> Self {
        Self {
            queue: Default::default(),
            offered: u64::MAX,
        }
    }
}

impl<R> Deferred<R> {
    /// Answers what can be answered now through `send`: the held requests (again, if the
    /// handler's generation changed), "wait" to those held longer than [`DEFER_MAX`], then
    /// the new ones from `incoming`. Returns how many were answered.
    fn serve<E>(
        &mut self,
        handler: &mut dyn Handler,
        mut incoming: impl FnMut() -> Result<Option<(R, WorkRequest)>, E>,
        mut send: impl FnMut(R, Box<WorkResponse>) -> Result<(), E>,
    ) -> Result<usize, E> {
        let mut n = 0;
        if handler.generation() != self.offered {
            self.offered = handler.generation();
            for _ in 0..self.queue.len() {
                let (r, req, since) = self.queue.pop_front().expect("counted");
                match handler.request(&req) {
                    Some(resp) => {
                        send(r, resp)?;
                        n += 1;
                    }
                    None => self.queue.push_back((r, req, since)),
                }
            }
        }
        while self
            .queue
            .front()
            .is_some_and(|(_, _, since)| since.elapsed() >= DEFER_MAX)
        {
            let (r, _, _) = self.queue.pop_front().expect("checked");
            send(
                r,
                Box::new(WorkResponse::of_kind(proto::wire::response_kind::WAIT)),
            )?;
            n += 1;
        }
        while let Some((r, req)) = incoming()? {
            match handler.request(&req) {
                Some(resp) => send(r, resp)?,
                None => self.queue.push_back((r, req, std::time::Instant::now())),
            }
            n += 1;
        }
        Ok(n)
    }
}

/// A worker that stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorkerExit {
    /// Worker index.
    pub worker: u32,
    /// Whether it exited normally (after "done").
    pub success: bool,
    /// Exit status or error, for messages.
    pub description: String,
    /// Whether its model failed ([`proto::EXIT_MODEL_FAILED`]): deterministic, so a
    /// replacement would fail the same way.
    pub model_failed: bool,
}

/// Transport errors.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// iceoryx2 failed.
    #[error("iceoryx2: {0}")]
    Ipc(String),
    /// A worker process could not be started.
    #[error("cannot start worker {worker} ({exe}): {error}")]
    Spawn {
        /// Worker index.
        worker: u32,
        /// Executable.
        exe: String,
        /// OS error.
        error: String,
    },
    /// The user asked to stop: SIGINT (2) or SIGTERM (15), the signal's number.
    #[error("stopped by {}", signal_name(*signal))]
    Interrupted {
        /// The signal's number.
        signal: i32,
    },
}

/// The coordinator's side of a transport.
pub trait Hub {
    /// Starts worker `worker`.
    fn spawn(&mut self, worker: u32) -> Result<(), TransportError>;
    /// Delivers pending requests and batches to `handler`; returns how many it delivered.
    fn pump(&mut self, handler: &mut dyn Handler) -> Result<usize, TransportError>;
    /// Workers that stopped since the last call.
    fn exited(&mut self) -> Vec<WorkerExit>;
    /// Number of workers still running.
    fn running(&self) -> usize;
    /// Waits up to `wait` when there was nothing to do (less if a signal arrives).
    fn idle(&self, wait: Duration) -> Result<(), TransportError>;
    /// Stops every worker still running.
    fn shutdown(&mut self);
    /// Kills worker `worker` (found stalled); its exit is reported by [`Hub::exited`] as a
    /// failure.
    fn kill(&mut self, worker: u32);
}

/// `SIGINT`, `SIGTERM` or `signal N`.
pub fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

fn ipc_err(e: impl std::fmt::Debug) -> TransportError {
    TransportError::Ipc(format!("{e:?}"))
}

/// A node whose creation has not finished after this long was left behind by a process that
/// died while creating it. (Creating a node takes a few file operations: well under a
/// millisecond, or a few milliseconds on a machine oversubscribed a hundredfold.)
pub const UNFINISHED_NODE_AGE: Duration = Duration::from_secs(2);

/// What [`clean_stale_nodes`] found in iceoryx2's node directory.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct StaleNodes {
    /// Nodes of processes that died (`NodeState::Dead`), removed by iceoryx2 with their ports
    /// and service registrations.
    pub dead_removed: usize,
    /// Nodes whose process died while creating them (a details file, and no monitor or only
    /// a half-made one), which iceoryx2 never lists, and remnants of dead nodes iceoryx2
    /// reports as already cleaned up though their files remain: removed file by file.
    pub unfinished_removed: usize,
    /// Dead nodes iceoryx2 could not remove (another process is removing them, or they
    /// belong to another iceoryx2 version).
    pub dead_failed: usize,
    /// Nodes left alone: alive, of another user (`Inaccessible`), in an `Undefined` state, or
    /// unfinished but younger than [`UNFINISHED_NODE_AGE`] (possibly being created now).
    pub kept: usize,
    /// Shared-memory segments left half-created, removed first
    /// ([`remove_half_created_segments`]).
    pub segments_removed: usize,
}

impl StaleNodes {
    /// Nodes removed in all.
    pub fn removed(&self) -> usize {
        self.dead_removed + self.unfinished_removed + self.segments_removed
    }
}

fn os_path(p: &iceoryx2::prelude::Path) -> std::path::PathBuf {
    use std::os::unix::ffi::OsStrExt;
    std::ffi::OsStr::from_bytes(p.as_bytes()).into()
}

/// Removes the shared-memory segments of iceoryx2 (names beginning with the config's prefix)
/// that a process killed while creating them left half-made: of size zero, unchanged for
/// [`UNFINISHED_NODE_AGE`]. Returns how many it removed.
///
/// iceoryx2 creates a segment with `shm_open` and gives it its size (never zero, which it
/// refuses) at once with `ftruncate`, so a segment still of size zero that long after its
/// creation belongs to a dead creator. Such a segment must go before the dead nodes are
/// removed: iceoryx2 0.10 opens every connection of a dead node's ports to remove the port
/// from it, and its open (`dynamic_storage::posix_shared_memory`, `open_impl`) retries a
/// segment whose mapping has size zero without its time-out, i.e. for ever. (Before this
/// removal, that wait held `scale.rs::workers_killed_during_start_up_do_not_slow_later_runs`
/// and every later run's clean-up; `half_created_segment_does_not_hold_up_the_clean_up` in
/// the same file plants such a segment.)
pub fn remove_half_created_segments(config: &Config) -> usize {
    let dir = os_path(&iceoryx2_bb_posix::config::SHARED_MEMORY_DIRECTORY);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return 0;
    };
    let prefix = config.global.prefix.as_bytes();
    let mut removed = 0;
    for entry in entries.flatten() {
        if !entry.file_name().as_encoded_bytes().starts_with(prefix) {
            continue;
        }
        let Ok(meta) = entry.metadata() else {
            continue;
        };
        let settled = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age >= UNFINISHED_NODE_AGE);
        if meta.is_file() && meta.len() == 0 && settled {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed += 1,
                Err(e) => tracing::debug!(error = %e, path = ?entry.path(),
                    "cannot remove a half-created iceoryx2 segment"),
            }
        }
    }
    removed
}

/// Removes the iceoryx2 resources of crashed processes, once per run (workers do not scan, see
/// [`worker::service::ipc_config`]), in time linear in the number of entries:
/// 1. nodes iceoryx2 lists (those with a monitor) in the `Dead` state go through iceoryx2's own
///    clean-up (ports, service registrations, shared memory);
/// 2. node entries iceoryx2 does not list — a details directory without a monitor, or a
///    monitor left half-made (`Starting`) — belong to processes that died while creating the
///    node, before it joined any service: their files are deleted, once the id's creation time
///    is [`UNFINISHED_NODE_AGE`] in the past (the id carries it); so are the files of dead
///    nodes iceoryx2 reports as already cleaned up (a process killed during a clean-up leaves
///    such remnants).
///
/// Before both, [`remove_half_created_segments`] removes segments that would make iceoryx2's
/// removal of a dead node wait for ever.
///
/// `Alive`, `Inaccessible` (another user's) and `Undefined` nodes are never touched.
pub fn clean_stale_nodes(config: &Config) -> StaleNodes {
    use iceoryx2_bb_posix::clock::{ClockType, Time};
    let mut report = StaleNodes {
        segments_removed: remove_half_created_segments(config),
        ..StaleNodes::default()
    };
    let mut listed = std::collections::HashSet::new();
    // A node unlisted by a scan that began more than UNFINISHED_NODE_AGE after the node's
    // creation was incomplete when probed, that long after it began: its creator is dead.
    let Ok(scan_start) = Time::now_with_clock(ClockType::default()) else {
        return report;
    };
    let _ = Node::<ipc::Service>::list(config, |state| {
        let id = state.node_id().value();
        match state {
            NodeState::Dead(view) => match view.try_remove_stale_resources() {
                Ok(()) => report.dead_removed += 1,
                // someone else is on it, or it is not ours to remove
                Err(
                    e @ (NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode
                    | NodeCleanupFailure::InsufficientPermissions),
                ) => {
                    tracing::debug!(error = ?e, "cannot remove a dead iceoryx2 node");
                    listed.insert(id);
                    report.dead_failed += 1;
                }
                // A node whose process died during its own clean-up (or while being removed
                // by a killed coordinator) keeps files iceoryx2 no longer removes
                // (`ResourcesAlreadyCleanedUp`): its process is dead, so its files go below.
                Err(e) => tracing::debug!(error = ?e, "removing a dead node's remnants"),
            },
            NodeState::Alive(_) | NodeState::Inaccessible(_) | NodeState::Undefined(_) => {
                listed.insert(id);
                report.kept += 1
            }
        }
        CallbackProgression::Continue
    });
    let dir = os_path(&config.global.node_dir());
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return report;
    };
    let prefix = config.global.prefix.as_bytes().to_vec();
    let monitor = config.global.node.monitor_suffix.as_bytes().to_vec();
    // node id → its entries (the details directory and the monitor's files)
    let mut unlisted: std::collections::HashMap<u128, Vec<std::path::PathBuf>> = Default::default();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let bytes = name.as_encoded_bytes();
        // `<id>` (directory) or `<prefix><id><monitor suffix>[_context|_owner_lock]`
        let id_part = match bytes.strip_prefix(prefix.as_slice()) {
            Some(rest) => match rest.windows(monitor.len()).position(|w| w == monitor) {
                Some(end) => &rest[..end],
                None => continue,
            },
            None => bytes,
        };
        let Some(id) = std::str::from_utf8(id_part)
            .ok()
            .and_then(|s| s.parse::<u128>().ok())
        else {
            continue;
        };
        if !listed.contains(&id) {
            unlisted.entry(id).or_default().push(entry.path());
        }
    }
    for (id, paths) in unlisted {
        let created = iceoryx2_bb_posix::unique_system_id::UniqueSystemId::from(id).creation_time();
        let old = created.clock_type() == scan_start.clock_type()
            && created.as_duration() + UNFINISHED_NODE_AGE < scan_start.as_duration();
        if !old {
            report.kept += 1;
            continue;
        }
        for p in &paths {
            let _ = if p.is_dir() {
                std::fs::remove_dir_all(p)
            } else {
                std::fs::remove_file(p)
            };
        }
        report.unfinished_removed += 1;
    }
    report
}

/// Worker processes over iceoryx2.
pub struct IpcHub {
    // kept for its lifetime: the node owns the services and the signal handler `idle` reads
    #[allow(dead_code)]
    node: Node<ipc::Service>,
    server: iceoryx2::port::server::Server<ipc::Service, WorkRequest, (), WorkResponse, ()>,
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, SampleBatch, ()>,
    run_id: String,
    exe: std::path::PathBuf,
    children: Vec<(u32, Child)>,
    /// The start-up clean-up of stale nodes, running beside the run.
    cleaner: Option<std::thread::JoinHandle<StaleNodes>>,
    deferred: Deferred<ActiveRequest>,
}

type ActiveRequest =
    iceoryx2::active_request::ActiveRequest<ipc::Service, WorkRequest, (), WorkResponse, ()>;

/// Subscriber buffer (batches, per worker): deep enough to keep workers busy (tens of
/// milliseconds of the fastest model's output), bounded so that a slow coordinator throttles
/// them. Each worker's queue is shared memory of this many 4 KiB batches (256 KiB; it was
/// 2 MiB at 512, half a gigabyte for 256 workers).
pub const SUBSCRIBER_BUFFER: usize = 64;

impl IpcHub {
    /// Creates the run's services. `max_workers` bounds the workers alive at once (including
    /// replacements of dead ones, whose ports iceoryx2 reclaims).
    pub fn create(
        run_id: &str,
        worker_exe: std::path::PathBuf,
        max_workers: usize,
    ) -> Result<Self, TransportError> {
        let config = worker::service::ipc_config().map_err(ipc_err)?;
        // Stale nodes concern other (crashed) runs, never this run's services: remove them
        // beside the run instead of making its start wait (iceoryx2 takes milliseconds per
        // dead node, so thousands of them would cost seconds).
        let cleaner_config = config.clone();
        let cleaner = std::thread::Builder::new()
            .name("stale-node-cleaner".into())
            .spawn(move || {
                let started = std::time::Instant::now();
                let stale = clean_stale_nodes(&cleaner_config);
                if stale.removed() > 0 || stale.dead_failed > 0 {
                    tracing::info!(
                        dead = stale.dead_removed,
                        unfinished = stale.unfinished_removed,
                        segments = stale.segments_removed,
                        failed = stale.dead_failed,
                        ms = started.elapsed().as_millis() as u64,
                        "removed stale iceoryx2 nodes of crashed processes"
                    );
                }
                stale
            })
            .map_err(ipc_err)?;
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .map_err(ipc_err)?;
        let work_name: ServiceName = proto::wire::work_service(run_id)
            .as_str()
            .try_into()
            .map_err(ipc_err)?;
        let samples_name: ServiceName = proto::wire::samples_service(run_id)
            .as_str()
            .try_into()
            .map_err(ipc_err)?;
        let ports = max_workers + 4;
        let work = node
            .service_builder(&work_name)
            .request_response::<WorkRequest, WorkResponse>()
            .enable_safe_overflow_for_requests(false)
            .enable_safe_overflow_for_responses(false)
            .max_clients(ports)
            .max_servers(1)
            .max_nodes(ports + 1)
            .max_active_requests_per_client(2)
            .max_response_buffer_size(2)
            .create()
            .map_err(ipc_err)?;
        let samples = node
            .service_builder(&samples_name)
            .publish_subscribe::<SampleBatch>()
            .enable_safe_overflow(false)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(0)
            .max_publishers(ports)
            .max_subscribers(1)
            .max_nodes(ports + 1)
            .create()
            .map_err(ipc_err)?;
        let server = work.server_builder().create().map_err(ipc_err)?;
        let subscriber = samples
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_BUFFER)
            .create()
            .map_err(ipc_err)?;
        Ok(Self {
            node,
            server,
            subscriber,
            run_id: run_id.to_string(),
            exe: worker_exe,
            children: Vec::new(),
            cleaner: Some(cleaner),
            deferred: Deferred::default(),
        })
    }

    /// Waits for the start-up clean-up of stale nodes, at most [`CLEANING_WAIT`], and returns
    /// what it did (None if it was already collected, panicked or is still running). A
    /// coordinator should not exit half-way through it, or it would leave remnants of the nodes
    /// it was removing, so dropping the hub waits too; but not for ever. The one unbounded
    /// wait of iceoryx2 0.10 known here (a segment left of size zero by a killed creator) is
    /// removed before the clean-up begins ([`remove_half_created_segments`]); should another
    /// such wait appear, the clean-up is left to end with the process, with a warning, and the
    /// next run's clean-up takes up what it left.
    pub fn finish_cleaning(&mut self) -> Option<StaleNodes> {
        let cleaner = self.cleaner.take()?;
        let start = std::time::Instant::now();
        while !cleaner.is_finished() {
            if start.elapsed() >= CLEANING_WAIT {
                tracing::warn!(
                    waited_s = start.elapsed().as_secs_f64(),
                    "the clean-up of stale iceoryx2 nodes has not finished (a segment left \
                     half-created by a killed process?); leaving it to the next run"
                );
                return None;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        cleaner.join().ok()
    }

    /// Process ids of the running workers.
    pub fn worker_pids(&self) -> Vec<u32> {
        self.children.iter().map(|(_, c)| c.id()).collect()
    }
}

impl Hub for IpcHub {
    fn spawn(&mut self, worker: u32) -> Result<(), TransportError> {
        let child = Command::new(&self.exe)
            .arg("--run-id")
            .arg(&self.run_id)
            .arg("--worker")
            .arg(worker.to_string())
            .arg("--coordinator-pid")
            .arg(std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| TransportError::Spawn {
                worker,
                exe: self.exe.display().to_string(),
                error: e.to_string(),
            })?;
        tracing::debug!(worker, pid = child.id(), "worker started");
        self.children.push((worker, child));
        Ok(())
    }

    fn pump(&mut self, handler: &mut dyn Handler) -> Result<usize, TransportError> {
        let mut n = 0;
        // Drain samples first: they free the workers' send buffers.
        while let Some(sample) = self.subscriber.receive().map_err(ipc_err)? {
            handler.batch(&sample);
            n += 1;
            if n % 4096 == 0 {
                break;
            }
        }
        let server = &self.server;
        n += self.deferred.serve(
            handler,
            || {
                Ok(server.receive().map_err(ipc_err)?.map(|active| {
                    let req = *active.payload();
                    (active, req)
                }))
            },
            |active, reply| {
                // a held request of a worker that died since: nobody to answer
                if !active.is_connected() {
                    return Ok(());
                }
                let uninit = active.loan_uninit().map_err(ipc_err)?;
                uninit.write_payload(*reply).send().map_err(ipc_err)?;
                Ok::<(), TransportError>(())
            },
        )?;
        Ok(n)
    }

    fn exited(&mut self) -> Vec<WorkerExit> {
        let mut out = Vec::new();
        self.children.retain_mut(|(w, c)| match c.try_wait() {
            Ok(Some(status)) => {
                out.push(WorkerExit {
                    worker: *w,
                    success: status.success(),
                    description: status.to_string(),
                    model_failed: status.code() == Some(i32::from(proto::EXIT_MODEL_FAILED)),
                });
                false
            }
            Ok(None) => true,
            Err(e) => {
                out.push(WorkerExit {
                    worker: *w,
                    success: false,
                    description: e.to_string(),
                    model_failed: false,
                });
                false
            }
        });
        out
    }

    fn running(&self) -> usize {
        self.children.len()
    }

    fn idle(&self, wait: Duration) -> Result<(), TransportError> {
        // what `Node::wait` does, keeping which signal asked to stop (its termination check
        // consumes the signal without saying which): the node's signal handler records the
        // last signal; any signal (SIGCONT after a SIGSTOP, SIGWINCH, …) cuts the sleep short
        use iceoryx2_bb_posix::signal::{NonFatalFetchableSignal, SignalHandler};
        let check = || match SignalHandler::last_signal() {
            Some(s @ (NonFatalFetchableSignal::Interrupt | NonFatalFetchableSignal::Terminate)) => {
                Err(TransportError::Interrupted { signal: s as i32 })
            }
            _ => Ok(()),
        };
        check()?;
        let _ = iceoryx2_bb_posix::clock::nanosleep(wait);
        check()
    }

    fn shutdown(&mut self) {
        for (_, c) in &mut self.children {
            let _ = c.kill();
        }
        for (_, c) in &mut self.children {
            let _ = c.wait();
        }
        self.children.clear();
    }

    fn kill(&mut self, worker: u32) {
        // SIGKILL: it also ends a stopped process
        if let Some((_, c)) = self.children.iter_mut().find(|(w, _)| *w == worker) {
            let _ = c.kill();
        }
    }
}

/// How long a finishing coordinator waits for its clean-up of stale nodes.
pub const CLEANING_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

impl Drop for IpcHub {
    fn drop(&mut self) {
        self.shutdown();
        let _ = self.finish_cleaning();
    }
}

type RequestMsg = (WorkRequest, mpsc::SyncSender<Box<WorkResponse>>);

/// A worker thread's link: requests with a reply channel, batches over a bounded channel
/// (a full channel blocks the worker: lossless backpressure).
pub struct InProcLink {
    requests: mpsc::Sender<RequestMsg>,
    batches: mpsc::SyncSender<SampleBatch>,
    /// Fail (as if the worker died) after this many batches.
    fail_after: Option<u64>,
    /// Stop sending (as if the process were stopped) after this many batches, until killed.
    stall_after: Option<u64>,
    /// Set by [`Hub::kill`]: the link fails.
    killed: std::sync::Arc<std::sync::atomic::AtomicBool>,
    sent: u64,
}

impl WorkerLink for InProcLink {
    fn request(&mut self, request: WorkRequest) -> Result<Box<WorkResponse>, WorkerError> {
        let (tx, rx) = mpsc::sync_channel(1);
        self.requests
            .send((request, tx))
            .map_err(|_| WorkerError::CoordinatorGone)?;
        rx.recv().map_err(|_| WorkerError::CoordinatorGone)
    }

    fn send(&mut self, batch: &SampleBatch) -> Result<(), WorkerError> {
        use std::sync::atomic::Ordering;
        if self.fail_after.is_some_and(|k| self.sent >= k) {
            return Err(WorkerError::Transport("injected fault: worker died".into()));
        }
        if self.stall_after.is_some_and(|k| self.sent >= k) {
            while !self.killed.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        if self.killed.load(Ordering::Relaxed) {
            return Err(WorkerError::Transport("killed".into()));
        }
        self.sent += 1;
        self.batches
            .send(*batch)
            .map_err(|_| WorkerError::CoordinatorGone)
    }
}

/// Worker threads over channels.
pub struct InProcHub {
    requests_tx: mpsc::Sender<RequestMsg>,
    requests: mpsc::Receiver<RequestMsg>,
    batches_tx: mpsc::SyncSender<SampleBatch>,
    batches: mpsc::Receiver<SampleBatch>,
    /// Worker threads; an error is (message, whether the model failed).
    threads: Vec<(u32, std::thread::JoinHandle<Result<(), (String, bool)>>)>,
    /// Workers that die after this many batches: (worker, batches).
    pub faults: Vec<(u32, u64)>,
    /// Workers that stop sending after this many batches until killed: (worker, batches).
    pub stalls: Vec<(u32, u64)>,
    killed: Vec<(u32, std::sync::Arc<std::sync::atomic::AtomicBool>)>,
    deferred: Deferred<mpsc::SyncSender<Box<WorkResponse>>>,
}

impl InProcHub {
    /// A hub whose workers `w` die (their link fails) after `k` batches, for each `(w, k)`.
    pub fn with_faults(faults: Vec<(u32, u64)>) -> Self {
        Self {
            faults,
            ..Self::default()
        }
    }
}

impl Default for InProcHub {
    fn default() -> Self {
        let (requests_tx, requests) = mpsc::channel();
        let (batches_tx, batches) = mpsc::sync_channel(64);
        Self {
            requests_tx,
            requests,
            batches_tx,
            batches,
            threads: Vec::new(),
            faults: Vec::new(),
            stalls: Vec::new(),
            killed: Vec::new(),
            deferred: Deferred::default(),
        }
    }
}

impl Hub for InProcHub {
    fn spawn(&mut self, worker: u32) -> Result<(), TransportError> {
        let killed = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        self.killed.push((worker, killed.clone()));
        let mut link = InProcLink {
            requests: self.requests_tx.clone(),
            batches: self.batches_tx.clone(),
            fail_after: self
                .faults
                .iter()
                .find(|(w, _)| *w == worker)
                .map(|&(_, k)| k),
            stall_after: self
                .stalls
                .iter()
                .find(|(w, _)| *w == worker)
                .map(|&(_, k)| k),
            killed,
            sent: 0,
        };
        let handle = std::thread::spawn(move || {
            worker::service::work_loop(&mut link, worker)
                .map(|_| ())
                .map_err(|e| {
                    let model = matches!(e, worker::service::WorkerError::Model(_));
                    (e.to_string(), model)
                })
        });
        self.threads.push((worker, handle));
        Ok(())
    }

    fn pump(&mut self, handler: &mut dyn Handler) -> Result<usize, TransportError> {
        let mut n = 0;
        while let Ok(b) = self.batches.try_recv() {
            handler.batch(&b);
            n += 1;
        }
        let requests = &self.requests;
        n += self.deferred.serve(
            handler,
            || Ok::<_, TransportError>(requests.try_recv().ok().map(|(req, tx)| (tx, req))),
            |tx, reply| {
                let _ = tx.send(reply);
                Ok(())
            },
        )?;
        Ok(n)
    }

    fn exited(&mut self) -> Vec<WorkerExit> {
        let mut out = Vec::new();
        let mut still = Vec::new();
        for (w, h) in self.threads.drain(..) {
            if h.is_finished() {
                let r = h.join().unwrap_or_else(|_| Err(("panicked".into(), false)));
                let success = r.is_ok();
                let (description, model_failed) = r.err().unwrap_or_else(|| ("ok".into(), false));
                out.push(WorkerExit {
                    worker: w,
                    success,
                    description,
                    model_failed,
                });
            } else {
                still.push((w, h));
            }
        }
        self.threads = still;
        out
    }

    fn running(&self) -> usize {
        self.threads.len()
    }

    fn idle(&self, wait: Duration) -> Result<(), TransportError> {
        std::thread::sleep(wait);
        Ok(())
    }

    fn shutdown(&mut self) {
        // Threads end when they get "done" or when their channels close (hub dropped).
    }

    fn kill(&mut self, worker: u32) {
        for (w, k) in &self.killed {
            if *w == worker {
                k.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        }
    }
}
