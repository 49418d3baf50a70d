//! The tap cycle of the tapping model (docs/tapping.md#the-tap-and-the-settle): N = 1000 type-A
//! disks tapped at ξ = 3 %. Every tap ends with all disks stopped, none by the collision cap, no
//! overlap beyond 1e-9 d; the density rises on average; the initial packing is about 0.35 high
//! (thesis: "usually about 0.35 L"). Also: bad parameters are refused naming the parameter, and a
//! replica is a deterministic function of (parameters, random stream) that survives serialisation.

use worker::models::tapping::{Replica, TapError, TapParameters, TapRecord, packing};

fn check_tap(p: &TapParameters, replica: &Replica, r: &TapRecord, what: &str) {
    let n = p.disks as u64;
    assert_eq!(
        r.counters.stopped_by_speed
            + r.counters.stopped_by_rate
            + r.counters.stopped_by_lift
            + r.counters.stopped_by_cap,
        n,
        "{what}: not every disk stopped exactly once: {r:?}"
    );
    assert_eq!(
        r.counters.stopped_by_cap, 0,
        "{what}: the collision cap was hit: {r:?}"
    );
    let overlap = packing::max_overlap(replica.disks(), replica.diameter(), 1.0);
    assert!(overlap <= 1e-9, "{what}: overlap {overlap:e} d");
    assert!(
        r.max_overlap <= 1e-9,
        "{what}: overlap {:e} d at a collision",
        r.max_overlap
    );
    assert!(
        r.density > 0.7 && r.density < 0.91,
        "{what}: density {}",
        r.density
    );
}

fn tapping_run(replicas: u64, taps: usize) {
    let p = TapParameters::type_a();
    let xi = 0.03;
    let mut rises = Vec::new();
    for rep in 0..replicas {
        let mut rng = proto::seed::realization_rng(2013, 8, rep);
        let (mut replica, first) = Replica::new(&p, xi, &mut rng).expect("initial packing");
        check_tap(&p, &replica, &first, "initial");
        assert!(
            first.height > 0.30 && first.height < 0.40,
            "initial height {} (thesis: about 0.35)",
            first.height
        );
        let mut densities = vec![first.density];
        let mut global = vec![first.global_density];
        for k in 1..=taps {
            let r = replica.tap(&p, xi, &mut rng).expect("tap");
            check_tap(&p, &replica, &r, &format!("replica {rep} tap {k}"));
            densities.push(r.density);
            global.push(r.global_density);
        }
        let tail = taps.min(5);
        let late = densities[densities.len() - tail..].iter().sum::<f64>() / tail as f64;
        rises.push(late - densities[0]);
        eprintln!("replica {rep}: densities {densities:.4?}");
        eprintln!("replica {rep}: global densities {global:.4?}");
    }
    let mean_rise = rises.iter().sum::<f64>() / rises.len() as f64;
    // The bulk estimator's tap-to-tap spread is about 0.01; the thesis's type-A curves at
    // ξ = 3 % rise by several hundredths within 30 taps.
    assert!(mean_rise > 0.01, "density rise {mean_rise} ({rises:?})");
}

/// The case of the brief: 2 replicas × 30 taps (about 20 s in release on one core).
#[test]
fn taps_settle_completely_and_compact() {
    tapping_run(2, 30);
}

#[test]
fn replicas_are_deterministic_and_serialisable() {
    let p = TapParameters {
        disks: 300,
        ..TapParameters::type_b()
    };
    let run = || {
        let mut rng = proto::seed::realization_rng(7, 8, 1);
        let (mut replica, first) = Replica::new(&p, 0.01, &mut rng).expect("initial");
        let second = replica.tap(&p, 0.01, &mut rng).expect("tap");
        (replica, first, second, rng)
    };
    let (a, a1, a2, mut rng_a) = run();
    let (b, b1, b2, _) = run();
    assert_eq!(a, b);
    assert_eq!((a1, a2.clone()), (b1, b2));
    assert_eq!(a.taps(), 1);
    // The between-tap state round-trips and continues identically.
    // (postcard: binary, bit-exact floats; the checkpoint format of the runtime)
    let bytes = postcard::to_allocvec(&a).expect("serialise");
    let mut c: Replica = postcard::from_bytes(&bytes).expect("deserialise");
    assert_eq!(c, a);
    let mut a = a;
    let mut rng_c = rng_a.clone();
    assert_eq!(
        a.tap(&p, 0.01, &mut rng_a).expect("tap"),
        c.tap(&p, 0.01, &mut rng_c).expect("tap")
    );
    assert_ne!(a2.counters.collisions, 0);
}

#[test]
fn bad_parameters_are_refused_naming_the_parameter() {
    let ok = TapParameters::type_a();
    assert_eq!(ok.validate(), Ok(()));
    let cases: Vec<(&str, TapParameters)> = vec![
        (
            "disks",
            TapParameters {
                disks: 0,
                ..ok.clone()
            },
        ),
        (
            "disks",
            TapParameters {
                disks: 5,
                ..ok.clone()
            },
        ),
        (
            "initial_density",
            TapParameters {
                initial_density: 0.6,
                ..ok.clone()
            },
        ),
        (
            "initial_density",
            TapParameters {
                initial_density: f64::NAN,
                ..ok.clone()
            },
        ),
        (
            "eps0",
            TapParameters {
                eps0: 0.0,
                ..ok.clone()
            },
        ),
        (
            "eps0",
            TapParameters {
                eps0: 1.2,
                ..ok.clone()
            },
        ),
        (
            "eps0",
            TapParameters {
                eps0: f64::NAN,
                ..ok.clone()
            },
        ),
        (
            "mu",
            TapParameters {
                mu: -0.1,
                ..ok.clone()
            },
        ),
        (
            "beta0",
            TapParameters {
                beta0: -1.5,
                ..ok.clone()
            },
        ),
        (
            "beta0",
            TapParameters {
                beta0: 1.01,
                ..ok.clone()
            },
        ),
        (
            "v0",
            TapParameters {
                v0: 0.0,
                ..ok.clone()
            },
        ),
        (
            "v0",
            TapParameters {
                v0: -1.0,
                ..ok.clone()
            },
        ),
        (
            "gravity",
            TapParameters {
                gravity: 0.0,
                ..ok.clone()
            },
        ),
    ];
    let mut rng = proto::seed::realization_rng(1, 1, 1);
    for (name, p) in cases {
        match p.validate() {
            Err(TapError::InvalidParameter { name: got, .. }) => assert_eq!(got, name, "{p:?}"),
            other => panic!("{name}: {other:?}"),
        }
        match Replica::new(&p, 0.03, &mut rng) {
            Err(TapError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    for xi in [-0.01, f64::NAN, 2.0] {
        match Replica::new(&ok, xi, &mut rng) {
            Err(TapError::InvalidParameter { name, .. }) => assert_eq!(name, "xi"),
            other => panic!("xi = {xi}: {other:?}"),
        }
    }
}

#[test]
fn a_jammed_initial_placement_of_few_disks_starts_again() {
    // N = 40: the walls make RSA at ρ₀ = 0.5 jam short of N in about a third of the streams;
    // the placement starts again from the continuing stream, so every replica gets its packing
    // (before, 4 of these 12 streams failed with PackingFailed)
    let p = TapParameters {
        disks: 40,
        ..TapParameters::type_a()
    };
    let mut retried = 0;
    for rep in 0..12 {
        let mut rng = proto::seed::realization_rng(5, 40, rep);
        let first_try = packing::rsa(
            40,
            p.diameter(),
            1.0,
            0.5,
            20_000 * 40 + 1_000_000,
            &mut rng.clone(),
        );
        retried += usize::from(first_try.is_err());
        let (replica, r) = Replica::new(&p, 0.03, &mut rng).expect("a packing");
        // (too few disks for the bulk window: only the global density is defined)
        assert_eq!(
            r.counters.stopped_by_speed
                + r.counters.stopped_by_rate
                + r.counters.stopped_by_lift
                + r.counters.stopped_by_cap,
            40
        );
        assert!(packing::max_overlap(replica.disks(), replica.diameter(), 1.0) <= 1e-9);
        assert!(r.global_density > 0.6 && r.global_density < 0.91, "{r:?}");
    }
    assert!(
        retried > 0,
        "no stream jammed at once: the test shows nothing"
    );
}
