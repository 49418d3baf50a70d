//! The iceoryx2 transport between a worker and the coordinator, with the real services.
//!
//! A worker that fills its sample queue before the coordinator's subscriber has attached to
//! it — the state of hundreds of new workers beside a coordinator starved of CPU — must not
//! lose a batch: iceoryx2 drops a sample then (it reports it as delivered to no one), and a
//! run of 256 workers on 2 cores lost the tail of some units and waited for it forever, or
//! failed with "malformed samples" when a batch in the middle was lost (issue 31).

use coordinator::runtime::transport::{Handler, Hub, IpcHub};
use proto::wire::{SampleBatch, WorkRequest, WorkResponse, batch_kind};
use std::time::{Duration, Instant};
use worker::service::{IpcLink, WorkerLink};

/// Records the realizations of the batches it is given, in order.
#[derive(Default)]
struct Received(Vec<u64>);

impl Handler for Received {
    fn request(&mut self, _: &WorkRequest) -> Option<Box<WorkResponse>> {
        None
    }
    fn batch(&mut self, b: &SampleBatch) {
        self.0.push(b.realization);
    }
    fn generation(&self) -> u64 {
        0
    }
}

#[test]
fn batches_sent_before_the_coordinator_reads_them_all_arrive_in_order() {
    // far more than the subscriber's queue per worker holds
    let sent = 4 * coordinator::runtime::transport::SUBSCRIBER_BUFFER as u64;
    let run_id = format!("transport-test-{}", std::process::id());
    let mut hub = IpcHub::create(&run_id, "granular-worker".into(), 2).expect("services");
    // the worker's liveness check asks whether its parent is the coordinator: here the
    // coordinator is this process, the worker a thread of it
    let parent = std::os::unix::process::parent_id();
    let id = run_id.clone();
    let worker = std::thread::spawn(move || {
        let mut link = IpcLink::open(&id, parent, Duration::from_secs(20)).expect("link");
        for r in 0..sent {
            let mut b = SampleBatch::new(batch_kind::VALUES, 1, r);
            b.len = 1;
            b.values[0] = r as i64;
            link.send(&b).expect("send");
        }
    });
    // the subscriber attaches to the worker's queue at its first receive: let the worker
    // fill the queue first (before the fix it had "sent" everything by now)
    std::thread::sleep(Duration::from_millis(500));
    let mut got = Received::default();
    let start = Instant::now();
    while (got.0.len() as u64) < sent && start.elapsed() < Duration::from_secs(20) {
        hub.pump(&mut got).expect("pump");
        std::thread::sleep(Duration::from_millis(1));
    }
    worker.join().expect("worker thread");
    // whatever is still queued
    hub.pump(&mut got).expect("pump");
    assert_eq!(
        got.0,
        (0..sent).collect::<Vec<_>>(),
        "{} of {sent} batches arrived",
        got.0.len()
    );
}
