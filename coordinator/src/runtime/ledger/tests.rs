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
