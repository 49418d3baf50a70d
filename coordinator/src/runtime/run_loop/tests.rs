use super::*;
use crate::runtime::transport::InProcHub;
use proto::LogBins;
use worker::models::fractional::FractionalParams;
use worker::models::{ModelSpec, PointSpec};

fn plan() -> Plan {
    let point = |gamma: f64| PointSpec {
        label: format!("gamma={gamma}"),
        model: ModelSpec::Fractional(FractionalParams::thesis(gamma)),
        bins: Some(LogBins {
            t_min: 1.0,
            t_max: 1e5,
            count: 40,
        }),
        realizations: 60,
        checkpoint_every: 0,
    };
    Plan {
        master_seed: 9,
        points: vec![point(1.5), point(1.0)],
        traces: false,
    }
}

fn run_with(workers: u32, unit_size: u64, faults: Vec<(u32, u64)>) -> RunOutcome {
    let mut hub = InProcHub::with_faults(faults);
    let opts = RunOptions {
        workers,
        unit_size,
        traces: false,
        max_respawns: 8,
        shard: None,
        restored: Vec::new(),
        restored_checkpoints: Vec::new(),
        restored_progress: Vec::new(),
        target: None,
        stall: StallLimit::Off,
    };
    run(&plan(), &opts, &mut hub, &mut NullSink, &mut NoProgress).unwrap()
}

#[test]
fn ensembles_are_bit_identical_for_any_worker_count_unit_size_and_faults() {
    let reference = run_with(1, 60, vec![]).ensembles;
    assert_eq!(reference[0][0].n[0], 60);
    for (w, u) in [(2, 1), (4, 7), (3, 100)] {
        assert_eq!(
            run_with(w, u, vec![]).ensembles,
            reference,
            "workers {w}, unit {u}"
        );
    }
    // worker 0 dies after 5 batches, worker 1 after 30: their units are redone elsewhere.
    // Under load a worker thread may start after the others have taken every unit, so
    // only one death is certain; the ensembles must be the same either way.
    let faulty = run_with(3, 4, vec![(0, 5), (1, 30)]);
    assert!(
        faulty.timing.worker_failures >= 1,
        "no worker died: {} failures",
        faulty.timing.worker_failures
    );
    assert_eq!(faulty.ensembles, reference);
}

fn target_run(
    workers: u32,
    faults: Vec<(u32, u64)>,
) -> (RunOutcome, Vec<runfile::records::TargetRecord>) {
    let mut hub = InProcHub::with_faults(faults);
    let opts = RunOptions {
        workers,
        unit_size: 5,
        traces: false,
        max_respawns: 8,
        shard: None,
        restored: Vec::new(),
        restored_checkpoints: Vec::new(),
        restored_progress: Vec::new(),
        target: Some(runfile::domain::target::TargetSem {
            sem: Some(0.025),
            fit: None,
            observable: "density".into(),
        }),
        stall: StallLimit::Off,
    };
    let o = run(&plan(), &opts, &mut hub, &mut NullSink, &mut NoProgress).unwrap();
    let t = o.target.clone();
    (o, t)
}

#[test]
fn a_target_run_stops_at_the_same_prefix_for_any_worker_count_and_faults() {
    let (reference, stops) = target_run(1, vec![]);
    assert_eq!(stops.len(), 2);
    for t in &stops {
        assert!(t.reached, "{t:?}");
        assert!(t.realizations < 60 && t.realizations % 5 == 0, "{t:?}");
        assert!(t.sem.unwrap() <= 0.025, "{t:?}");
        let n = reference.ensembles[t.point as usize][0].n[0];
        assert_eq!(n, t.realizations, "the ensemble holds the prefix only");
    }
    for (w, faults) in [(3, vec![]), (4, vec![(0, 5), (1, 30)])] {
        let (o, t) = target_run(w, faults);
        assert_eq!(t, stops, "workers {w}");
        assert_eq!(o.ensembles, reference.ensembles, "workers {w}");
        assert_eq!(o.batches, reference.batches, "workers {w}");
    }
}

fn tapping_run(
    disks: usize,
    taps: u64,
    checkpoint_every: u64,
    faults: Vec<(u32, u64)>,
) -> RunOutcome {
    use worker::models::tapping::TapParameters;
    use worker::models::tapping::model::TappingParams;
    let point = PointSpec {
        label: "a150".into(),
        model: ModelSpec::Tapping(TappingParams {
            disks: TapParameters {
                disks,
                ..TapParameters::type_a()
            },
            taps,
            ..TappingParams::default()
        }),
        bins: None,
        realizations: 2,
        checkpoint_every,
    };
    let plan = Plan {
        master_seed: 4,
        points: vec![point],
        traces: false,
    };
    let mut hub = InProcHub::with_faults(faults);
    let opts = RunOptions {
        workers: 1,
        unit_size: 1,
        traces: true,
        max_respawns: 4,
        shard: None,
        restored: Vec::new(),
        restored_checkpoints: Vec::new(),
        restored_progress: Vec::new(),
        target: None,
        stall: StallLimit::Off,
    };
    run(&plan, &opts, &mut hub, &mut NullSink, &mut NoProgress).unwrap()
}

#[test]
fn a_dead_workers_replica_continues_from_its_checkpoint_bit_for_bit() {
    let reference = tapping_run(150, 6, 0, vec![]);
    assert_eq!(reference.timing.checkpoints, 0);
    // every 2 steps: records 0..=6 give checkpoints after 2, 4 and 6 records (not after
    // the 7th, the end)
    let checkpointed = tapping_run(150, 6, 2, vec![]);
    assert_eq!(checkpointed.timing.checkpoints, 2 * 3);
    assert_eq!(checkpointed.ensembles, reference.ensembles);
    // 17 one-value batches per record and one per checkpoint (its state is < 4 KB): the
    // worker dies after 90 batches, in record 5 of the first replica, after the checkpoint
    // at 4 records (batch 70) and before the one at 6 (batch 105)
    let faulty = tapping_run(150, 6, 2, vec![(0, 90)]);
    assert_eq!(faulty.timing.worker_failures, 1);
    assert_eq!(faulty.timing.resumed_from_checkpoint, 1);
    assert_eq!(faulty.timing.steps_kept, 4);
    assert_eq!(faulty.ensembles, reference.ensembles);
    assert_eq!(faulty.batches, reference.batches);
}

#[test]
fn a_stalled_worker_is_killed_and_replaced_and_its_replica_continues_from_its_checkpoint() {
    use worker::models::tapping::TapParameters;
    use worker::models::tapping::model::TappingParams;
    let run_stalling = |stalls: Vec<(u32, u64)>, workers: u32| {
        let point = PointSpec {
            label: "a150".into(),
            model: ModelSpec::Tapping(TappingParams {
                disks: TapParameters {
                    disks: 150,
                    ..TapParameters::type_a()
                },
                taps: 6,
                ..TappingParams::default()
            }),
            bins: None,
            realizations: 2,
            checkpoint_every: 2,
        };
        let plan = Plan {
            master_seed: 4,
            points: vec![point],
            traces: false,
        };
        let mut hub = InProcHub::default();
        hub.stalls = stalls;
        let opts = RunOptions {
            workers,
            unit_size: 1,
            traces: true,
            max_respawns: 4,
            shard: None,
            restored: Vec::new(),
            restored_checkpoints: Vec::new(),
            restored_progress: Vec::new(),
            target: None,
            stall: StallLimit::After(Duration::from_secs(1)),
        };
        run(&plan, &opts, &mut hub, &mut NullSink, &mut NoProgress).unwrap()
    };
    let reference = tapping_run(150, 6, 0, vec![]);
    // one worker of two stops sending after 90 batches (in record 5 of its replica, after
    // the checkpoint at 4 records, see above); then both stop at once
    for (stalls, workers) in [(vec![(0, 90)], 2), (vec![(0, 90), (1, 60)], 2)] {
        let n = stalls.len() as u32;
        let o = run_stalling(stalls.clone(), workers);
        // at least the stopped ones (a thread starved on a loaded machine may be one more)
        assert!(o.timing.workers_stalled >= n, "{stalls:?}");
        assert_eq!(
            o.timing.worker_failures, o.timing.workers_stalled,
            "{stalls:?}"
        );
        assert!(o.timing.resumed_from_checkpoint >= 1, "{stalls:?}");
        assert_eq!(o.ensembles, reference.ensembles, "{stalls:?}");
        assert_eq!(o.batches, reference.batches, "{stalls:?}");
    }
}

#[test]
fn a_failing_model_stops_the_run_instead_of_failing_on_every_worker() {
    use worker::models::tapping::TapParameters;
    use worker::models::tapping::model::TappingParams;
    // 10 disks do not fit the box (the coordinator's validation refuses them; this plan
    // bypasses it): the model fails on the first worker, deterministically
    let plan = Plan {
        master_seed: 1,
        points: vec![PointSpec {
            label: "ten".into(),
            model: ModelSpec::Tapping(TappingParams {
                disks: TapParameters {
                    disks: 10,
                    ..TapParameters::type_a()
                },
                taps: 2,
                ..TappingParams::default()
            }),
            bins: None,
            realizations: 2,
            checkpoint_every: 0,
        }],
        traces: false,
    };
    let mut hub = InProcHub::default();
    let opts = RunOptions {
        workers: 2,
        unit_size: 1,
        traces: true,
        max_respawns: 8,
        shard: None,
        restored: Vec::new(),
        restored_checkpoints: Vec::new(),
        restored_progress: Vec::new(),
        target: None,
        stall: StallLimit::Off,
    };
    match run(&plan, &opts, &mut hub, &mut NullSink, &mut NoProgress) {
        Err(RunError::ModelFailed { status, .. }) => {
            assert!(status.contains("disks"), "{status}")
        }
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("the run succeeded"),
    }
}

#[test]
fn a_checkpoint_larger_than_a_reply_travels_in_pieces() {
    // N = 1100: the state (16 bytes a centre) exceeds a reply's PLAN_CAPACITY of 16 KiB,
    // so the worker fetches it in two pieces; a checkpoint is 5 batches. Records 0, 1, 2;
    // the worker dies after 30 batches, in record 1, after the checkpoint at 1 record.
    let reference = tapping_run(1100, 2, 0, vec![]);
    let faulty = tapping_run(1100, 2, 1, vec![(0, 30)]);
    assert_eq!(faulty.timing.resumed_from_checkpoint, 1);
    assert_eq!(faulty.timing.steps_kept, 1);
    assert!(faulty.timing.checkpoint_bytes > 2 * proto::wire::PLAN_CAPACITY as u64);
    assert_eq!(faulty.ensembles, reference.ensembles);
    assert_eq!(faulty.batches, reference.batches);
}

#[test]
fn shards_add_up_to_the_whole_run_bit_for_bit() {
    let whole = run_with(2, 7, vec![]);
    let mut ensembles: Option<Vec<Vec<BinSums>>> = None;
    for i in 0..3 {
        let mut hub = InProcHub::with_faults(vec![]);
        let opts = RunOptions {
            workers: 2,
            unit_size: 5,
            traces: false,
            max_respawns: 8,
            shard: Some((i, 3)),
            restored: Vec::new(),
            restored_checkpoints: Vec::new(),
            restored_progress: Vec::new(),
            target: None,
            stall: StallLimit::Off,
        };
        let part = run(&plan(), &opts, &mut hub, &mut NullSink, &mut NoProgress).unwrap();
        match &mut ensembles {
            None => ensembles = Some(part.ensembles),
            Some(e) => {
                for (a, b) in e.iter_mut().flatten().zip(part.ensembles.iter().flatten()) {
                    a.merge(b);
                }
            }
        }
    }
    assert_eq!(ensembles.unwrap(), whole.ensembles);
}

#[test]
fn a_worker_of_another_protocol_version_is_refused_with_a_reason() {
    let p = plan();
    let mut sink = NullSink;
    let ledger = Ledger::new(plan_shard_units(&[1], 1, 0, 1), vec![vec![40]], false);
    let mut core = Core {
        plan: &p,
        plan_bytes: p.to_bytes(),
        ledger,
        sink: &mut sink,
        stopper: None,
        error: None,
        unit_us: Histogram::new(3).unwrap(),
        latency_us: Histogram::new(3).unwrap(),
        kernel_ns: 0,
        values: 0,
        batches: 0,
        ingest: Duration::ZERO,
        hellos: 0,
        generation: 0,
        watchdog: Watchdog::new(StallLimit::Off),
    };
    let r = core
        .request(&WorkRequest::hello(0, proto::PROTOCOL_VERSION + 1))
        .unwrap();
    assert_eq!(r.kind, response_kind::REFUSED);
    assert!(
        r.message().contains("protocol version mismatch"),
        "{}",
        r.message()
    );
    let ok = core
        .request(&WorkRequest::hello(0, proto::PROTOCOL_VERSION))
        .unwrap();
    assert_eq!(ok.kind, response_kind::PLAN);
    assert_eq!(
        Plan::from_bytes(&ok.plan[..ok.plan_len as usize]).unwrap(),
        p
    );
}
