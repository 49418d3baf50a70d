//! The tapping rules (worker/src/models/tapping/rules.rs), one test per rule: each changes what
//! it should and nothing else, and would fail if the rule were ignored. Small packings
//! (N = 300, type A, ξ = 3 %, fixed streams), a few taps each.

use rand_chacha::ChaCha20Rng;
use worker::models::tapping::rules::{self, Preset, SpinThreshold};
use worker::models::tapping::{Replica, TapParameters, TapRecord, WIDTH, kicks, packing};

const XI: f64 = 0.03;

fn params(rule: &[(&str, &str)]) -> TapParameters {
    let mut p = TapParameters {
        disks: 300,
        ..TapParameters::type_a()
    };
    for (name, value) in rule {
        rules::set_rule(&mut p, name, value).expect("a valid rule");
    }
    p
}

/// The initial packing and `taps` taps of stream `stream`; the records and the stream after.
fn run(p: &TapParameters, stream: u64, taps: usize) -> (Vec<TapRecord>, Replica, ChaCha20Rng) {
    let mut rng = proto::seed::realization_rng(16, 16, stream);
    let (mut replica, first) = Replica::new(p, XI, &mut rng).expect("initial packing");
    let mut records = vec![first];
    for _ in 0..taps {
        records.push(replica.tap(p, XI, &mut rng).expect("tap"));
    }
    (records, replica, rng)
}

/// Every disk stopped once, none by the cap, no overlap beyond rounding.
fn sound(p: &TapParameters, replica: &Replica, records: &[TapRecord], what: &str) {
    for r in records {
        assert_eq!(
            r.counters.stopped_by_speed
                + r.counters.stopped_by_rate
                + r.counters.stopped_by_lift
                + r.counters.stopped_by_cap,
            p.disks as u64,
            "{what}: {r:?}"
        );
        assert_eq!(r.counters.stopped_by_cap, 0, "{what}: cap hit");
        assert!(r.max_overlap <= 1e-9, "{what}: overlap {:e}", r.max_overlap);
    }
    let overlap = packing::max_overlap(replica.disks(), replica.diameter(), 1.0);
    assert!(overlap <= 1e-9, "{what}: overlap {overlap:e} d");
}

/// Disks on a loose grid with one row on the floor (y < d).
fn grid(d: f64) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for row in 0..6 {
        for col in 0..20 {
            v.push([0.03 + 0.047 * col as f64, 0.6 * d + 1.3 * d * row as f64]);
        }
    }
    v
}

#[test]
fn floor_kick_gives_floor_disks_the_programs_upward_speed_and_none_draws_it() {
    let kick = params(&[]);
    let none = params(&[("floor_kick", "none")]);
    let d = kick.diameter();
    let mut at_kick = grid(d);
    let mut at_none = grid(d);
    let mean_y = at_kick.iter().map(|q| q[1]).sum::<f64>() / at_kick.len() as f64;
    let v_t = (2.0 * kick.gravity * XI * mean_y).sqrt();
    let mut rng = proto::seed::realization_rng(1, 2, 3);
    let (v_kick, _) = kicks(&kick, &mut at_kick, d, XI, &mut rng.clone());
    let (v_none, _) = kicks(&none, &mut at_none, d, XI, &mut rng);
    let floor: Vec<usize> = (0..grid(d).len()).filter(|&k| grid(d)[k][1] < d).collect();
    assert_eq!(floor.len(), 20);
    for &k in &floor {
        // v_y = 0.1 · ξ[%] + v_T, the same for every floor disk
        let want = rules::PROGRAM_FLOOR_KICK * 100.0 * XI + v_t;
        assert!(
            (v_kick[k][1] - want).abs() <= 1e-15,
            "disk {k}: {}",
            v_kick[k][1]
        );
        // without the kick, a random v_y in [−2v_T, 2v_T]
        assert!(
            v_none[k][1].abs() <= 2.0 * v_t,
            "disk {k}: {}",
            v_none[k][1]
        );
    }
    assert!(floor.iter().any(|&k| v_none[k][1] != v_kick[k][1]));
    // the first disk (on the floor) draws the same v_x under both; only the v_y draw differs
    assert_eq!(v_kick[0][0], v_none[0][0]);
    assert_eq!(at_kick, at_none, "the dilation does not depend on the kick");
}

#[test]
fn zeroed_momentum_removes_the_mean_velocity_and_nothing_else() {
    let kept = params(&[]);
    let zeroed = params(&[("momentum", "zeroed")]);
    let d = kept.diameter();
    let (mut a, mut b) = (grid(d), grid(d));
    let mut rng_a = proto::seed::realization_rng(4, 5, 6);
    let mut rng_b = rng_a.clone();
    let (va, wa) = kicks(&kept, &mut a, d, XI, &mut rng_a);
    let (vb, wb) = kicks(&zeroed, &mut b, d, XI, &mut rng_b);
    let total = |v: &[[f64; 2]]| v.iter().fold([0.0; 2], |s, x| [s[0] + x[0], s[1] + x[1]]);
    let scale: f64 = va.iter().map(|v| v[0].abs() + v[1].abs()).sum();
    let [px, py] = total(&vb);
    assert!(
        px.abs() < 1e-13 * scale && py.abs() < 1e-13 * scale,
        "{px}, {py}"
    );
    // the floor kicks alone make the kept momentum clearly upward
    assert!(total(&va)[1] > 0.01 * scale, "{:?}", total(&va));
    // the same shift for every disk, the same spins, positions and stream
    let shift = [va[0][0] - vb[0][0], va[0][1] - vb[0][1]];
    for (x, y) in va.iter().zip(&vb) {
        assert!((x[0] - y[0] - shift[0]).abs() < 1e-14 && (x[1] - y[1] - shift[1]).abs() < 1e-14);
    }
    assert_eq!(wa, wb);
    assert_eq!(a, b);
    assert_eq!(rng_a, rng_b);
}

#[test]
fn the_texts_spin_threshold_is_a_rotational_energy_of_one_fiftieth_of_the_translational() {
    let codes = params(&[]);
    let text = params(&[("spin_threshold", "text")]);
    assert_eq!(text.rules.spin_threshold, SpinThreshold::Text);
    let (rc, rt) = (codes.stopping_rules(), text.stopping_rules());
    assert_eq!(rc.spin_factor, codes.stop_spin_factor);
    // at the full speed threshold v, the spin threshold ω = factor · v / d has
    // ½ I ω² = (1/50) · ½ v² with I = q (d/2)² (unit mass)
    let d = text.diameter();
    let v2 = text.stop_speed2;
    let omega = rt.spin_factor * v2.sqrt() / d;
    let e_rot = 0.5 * text.inertia_factor * 0.25 * d * d * omega * omega;
    assert!((e_rot / (0.5 * v2) - rules::TEXT_SPIN_ENERGY_RATIO).abs() < 1e-12);
    // the codes' threshold is 100× the text's in energy (4 against 0.4 in the factor)
    assert!((rc.spin_factor / rt.spin_factor - 10.0).abs() < 1e-12);
    // nothing else of the stopping rules differs
    assert_eq!(
        engine_rules_without_spin(rc),
        engine_rules_without_spin(rt),
        "only the spin factor differs"
    );
    // and it changes the settle: fewer disks are slow enough in spin
    let (a, _, _) = run(&codes, 0, 1);
    let (b, replica, _) = run(&text, 0, 1);
    sound(&text, &replica, &b, "text spin threshold");
    assert_ne!(a, b);
}

fn engine_rules_without_spin(
    r: worker::models::tapping::engine::StoppingRules,
) -> worker::models::tapping::engine::StoppingRules {
    worker::models::tapping::engine::StoppingRules {
        spin_factor: 0.0,
        ..r
    }
}

#[test]
fn lifting_only_off_stopped_disks_never_lifts_off_moving_disks_the_floor_or_walls() {
    let any = params(&[]);
    let stopped = params(&[("lift_off", "stopped")]);
    let (a, _, _) = run(&any, 1, 3);
    let (b, replica, _) = run(&stopped, 1, 3);
    sound(&stopped, &replica, &b, "lift off stopped");
    let sum = |rs: &[TapRecord], k: usize| rs.iter().map(|r| r.counters.lifts_off[k]).sum::<u64>();
    // with any partner, disks are lifted off moving disks and the floor (the codes' rule)
    assert!(sum(&a, 0) > 0, "no lift off a moving disk: {a:?}");
    assert!(sum(&a, 0) + sum(&a, 2) + sum(&a, 3) > sum(&a, 1) / 10);
    // only off stopped disks: none off anything else, some off stopped disks
    assert_eq!(sum(&b, 0) + sum(&b, 2) + sum(&b, 3), 0, "{b:?}");
    assert!(sum(&b, 1) > 0);
}

#[test]
fn the_programs_lifting_move_changes_the_settle_and_keeps_packings_sound() {
    let engine = params(&[]);
    let program = params(&[("lift_move", "program")]);
    let (a, _, _) = run(&engine, 2, 3);
    let (b, replica, _) = run(&program, 2, 3);
    sound(&program, &replica, &b, "program lift");
    assert!(b.iter().map(|r| r.counters.lifts).sum::<u64>() > 0);
    assert_ne!(a, b, "the lifting move made no difference");
}

#[test]
fn stopping_instead_of_lifting_moves_no_disk_and_stops_the_ones_it_would_lift() {
    let engine = params(&[]);
    let stop = params(&[("lift_move", "stop")]);
    let (a, _, _) = run(&engine, 2, 3);
    let (b, replica, _) = run(&stop, 2, 3);
    sound(&stop, &replica, &b, "stop instead of lift");
    // no disk is moved; every lifting procedure begun ends in a lift failure at once
    for r in &b {
        assert_eq!(r.counters.lifts, 0, "{r:?}");
        assert_eq!(r.counters.collisions_lifted, 0, "{r:?}");
        assert_eq!(
            r.counters.lifts_off.iter().sum::<u64>(),
            r.counters.stopped_by_lift,
            "{r:?}"
        );
    }
    let sum = |rs: &[TapRecord], f: fn(&TapRecord) -> u64| rs.iter().map(f).sum::<u64>();
    assert!(sum(&a, |r| r.counters.lifts) > 0);
    // far more lift failures, far fewer collisions than with the engine's move
    assert!(
        sum(&b, |r| r.counters.stopped_by_lift) > 2 * sum(&a, |r| r.counters.stopped_by_lift),
        "{a:?} {b:?}"
    );
    assert!(sum(&b, |r| r.counters.collisions) < sum(&a, |r| r.counters.collisions));
}

#[test]
fn a_support_aware_stop_refuses_stops_without_two_stopped_contacts() {
    let any = params(&[]);
    let contacts = params(&[("stop_support", "contacts")]);
    let (a, _, _) = run(&any, 4, 3);
    let (b, rb, _) = run(&contacts, 4, 3);
    sound(&contacts, &rb, &b, "support required");
    let d = contacts.diameter();
    let cutoff = rules::SUPPORT_CUTOFF;
    // a disk stopped by speed or rate touched the floor or two disks stopped before it, so only
    // lift- (or cap-) stopped disks can end with fewer than two contacts
    let disks = rb.disks();
    let alone = (0..disks.len())
        .filter(|&k| {
            let others = disks
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, q)| *q);
            !packing::supported(disks[k], others, d, WIDTH, cutoff, false)
        })
        .count() as u64;
    let last = b.last().unwrap();
    assert!(
        alone <= last.counters.stopped_by_lift + last.counters.stopped_by_cap,
        "{alone} alone, {last:?}"
    );
    // the rule refuses stops and so changes the settle; the codes' rule never refuses
    assert!(
        b.iter().map(|r| r.counters.stops_refused).sum::<u64>() > 0,
        "{b:?}"
    );
    assert_eq!(a.iter().map(|r| r.counters.stops_refused).sum::<u64>(), 0);
    assert_ne!(a, b, "the support rule made no difference");
}

#[test]
fn presets_set_every_rule_and_the_engine_preset_is_the_default() {
    let mut p = params(&[]);
    rules::apply_preset(&mut p, Preset::Text);
    assert_eq!(p.floor_kick, 0.0);
    assert_eq!(
        rules::describe(&p),
        vec![
            ("lift_move", "engine"),
            ("lift_off", "stopped"),
            ("floor_kick", "none"),
            ("momentum", "zeroed"),
            ("spin_threshold", "text"),
            ("stop_support", "any"),
        ]
    );
    rules::apply_preset(&mut p, Preset::Program);
    // labels name the rules relative to the preset of runs that name none (program)
    assert_eq!(rules::label(&p), "");
    rules::apply_preset(&mut p, Preset::Text);
    assert_eq!(rules::label(&p), "rules=text");
    rules::apply_preset(&mut p, Preset::Engine);
    assert_eq!(p, params(&[]));
    // the engine's rules give the very trajectory of the default parameters
    let (a, _, _) = run(&p, 3, 1);
    let (b, _, _) = run(&params(&[]), 3, 1);
    assert_eq!(a, b);
}
