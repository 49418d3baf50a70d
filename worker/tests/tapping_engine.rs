//! The tapping model's event-driven engine: an elastic smooth gas keeps its energy over 10⁶
//! events with no overlap, with and without gravity; a dropped disk meets the floor at the
//! analytic time; a disk thrown at a stopped disk meets it at the analytic contact time of the
//! quartic (head-on, oblique, from below, grazing), and the contact solver's guarantees (no
//! negative time, immediate collision of touching approaching pairs, none for receding ones)
//! hold.

use worker::models::tapping::collision::Material;
use worker::models::tapping::contact;
use worker::models::tapping::engine::{Engine, EngineConfig, Partner};
use worker::models::tapping::packing;
use worker::uniform::half_open01;

const ELASTIC: Material = Material {
    eps0: 1.0,
    mu: 0.0,
    beta0: 0.5,
    v0: 1e9, // every collision is in the low-speed branch: ε = 1
    q: 0.5,
    powers: worker::models::tapping::Powers::Portable,
};

fn config(d: f64, g: f64, ceiling: Option<f64>) -> EngineConfig {
    EngineConfig {
        diameter: d,
        width: 1.0,
        gravity: g,
        ceiling,
        grid_height: ceiling.unwrap_or(1.0),
        material: ELASTIC,
        stopping: None,
    }
}

/// A dilute gas: RSA centres in [0,1]×[0,h], random velocities of size ~1.
fn gas(n: usize, d: f64, h: f64, seed: u64) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>) {
    let mut rng = proto::seed::realization_rng(seed, 2, 0);
    let pos = packing::rsa(n, d, 1.0, h, 10_000_000, &mut rng).expect("rsa");
    let vel = (0..n)
        .map(|_| {
            [
                2.0 * half_open01(&mut rng) - 1.0,
                2.0 * half_open01(&mut rng) - 1.0,
            ]
        })
        .collect();
    let spins = (0..n)
        .map(|_| 10.0 * (2.0 * half_open01(&mut rng) - 1.0))
        .collect();
    (pos, vel, spins)
}

fn run_gas(g: f64) {
    let (n, d) = (400, 0.02);
    let ceiling = if g == 0.0 { Some(1.0) } else { None };
    let (pos, vel, spins) = gas(n, d, 0.9, 5);
    let mut e = Engine::new(config(d, g, ceiling), &pos, &vel, &spins);
    let potential = |e: &Engine| -> f64 { (0..n).map(|k| g * e.state(k).0[1]).sum::<f64>() };
    let e0 = e.kinetic_energy() + potential(&e);
    let mut last = 0.0;
    while e.counters().collisions < 1_000_000 {
        let ev = e.step().expect("a gas never runs out of events");
        assert!(ev.time >= last, "time went back: {} < {last}", ev.time);
        last = ev.time;
        // Every collision happens at contact: centres d apart, or d/2 from the wall.
        if !ev.stale {
            let (p, _, _) = e.state(ev.disk as usize);
            let gap = match ev.partner {
                Partner::Disk(j) => {
                    let (q, _, _) = e.state(j as usize);
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() - d
                }
                Partner::LeftWall => p[0] - 0.5 * d,
                Partner::RightWall => 1.0 - 0.5 * d - p[0],
                Partner::Floor => p[1] - 0.5 * d,
                Partner::Ceiling => 1.0 - 0.5 * d - p[1],
                _ => 0.0,
            };
            assert!(
                gap.abs() <= 1e-10 * d,
                "g = {g}: collision {ev:?} at a gap of {:e} d",
                gap / d
            );
        }
    }
    let e1 = e.kinetic_energy() + potential(&e);
    assert!(
        ((e1 - e0) / e0).abs() < 1e-9,
        "g = {g}: energy {e0} → {e1} (relative {:e})",
        (e1 - e0) / e0
    );
    assert!(
        e.max_overlap() <= 1e-10,
        "g = {g}: overlap {:e} d at a collision",
        e.max_overlap()
    );
    let now = packing::max_overlap(&e.positions(), d, 1.0);
    assert!(now <= 1e-10, "g = {g}: overlap {now:e} d at the end");
    let c = e.counters();
    assert!(c.crossings > 0 && c.stale > 0, "{c:?}");
}

#[test]
fn elastic_smooth_gas_without_gravity_keeps_its_energy() {
    run_gas(0.0);
}

#[test]
fn elastic_smooth_gas_under_gravity_keeps_its_energy() {
    run_gas(1.0);
}

fn first_event_with(e: &mut Engine, want: impl Fn(Partner) -> bool) -> f64 {
    for _ in 0..100_000 {
        let ev = e.step().expect("event");
        if !ev.stale && want(ev.partner) {
            return ev.time;
        }
    }
    panic!("no such event");
}

#[test]
fn dropped_and_thrown_disks_hit_the_floor_at_the_analytic_time() {
    let d = 0.02;
    let r = 0.5 * d;
    for (y0, vy, g) in [
        (0.3, 0.0, 1.0),
        (0.05, 0.7, 1.0),
        (0.8, -0.2, 2.5),
        (r + 1e-9, 0.0, 1.0),
    ] {
        let mut e = Engine::new(config(d, g, None), &[[0.37, y0]], &[[0.013, vy]], &[0.0]);
        let t = first_event_with(&mut e, |p| p == Partner::Floor);
        // y0 + vy t − g t²/2 = r
        let exact = (vy + (vy * vy + 2.0 * g * (y0 - r)).sqrt()) / g;
        assert!(
            (t - exact).abs() <= 1e-13 * exact.max(1e-3),
            "y0 {y0}, vy {vy}: {t} vs {exact}"
        );
    }
}

/// Sets up a moving disk that touches the stopped disk at the origin-offset `centre` at time
/// `t_hit`, at contact angle `phi` (direction from the stopped centre to the moving one), with
/// velocity `v_hit` at contact; returns its start position and velocity.
fn aimed(
    centre: [f64; 2],
    d: f64,
    g: f64,
    phi: f64,
    v_hit: [f64; 2],
    t_hit: f64,
) -> ([f64; 2], [f64; 2]) {
    let contact = [centre[0] + d * phi.cos(), centre[1] + d * phi.sin()];
    // r(t) = r0 + v0 t − g t²/2 ŷ, v(t) = v0 − g t ŷ.
    let v0 = [v_hit[0], v_hit[1] + g * t_hit];
    let r0 = [
        contact[0] - v0[0] * t_hit,
        contact[1] - v0[1] * t_hit + 0.5 * g * t_hit * t_hit,
    ];
    (r0, v0)
}

#[test]
fn thrown_disk_hits_a_stopped_disk_at_the_analytic_root() {
    let d: f64 = 0.02;
    let g: f64 = 1.0;
    let centre = [0.5, 0.5];
    let deg = std::f64::consts::PI / 180.0;
    // (contact angle, velocity at contact, time of flight, relative tolerance). A transversal
    // contact time is a simple root, found to rounding; at a double (grazing) root a rounding
    // change δ of the squared distance moves the root by √(2δ/f''), so there the time is only
    // determined to ~1e-8 relative and the tolerance is 1e-6.
    let cases: &[(f64, [f64; 2], f64, f64)] = &[
        (90.0 * deg, [0.0, -0.3], 0.2, 1e-11), // falls straight onto it
        (0.0, [-0.4, -0.1], 0.15, 1e-11),      // hits it from the side
        (60.0 * deg, [-0.2, -0.5], 0.3, 1e-11), // oblique, from above
        (-70.0 * deg, [0.05, 0.6], 0.1, 1e-11), // thrown up against its underside
        (150.0 * deg, [0.5, -0.05], 0.05, 1e-11), // almost horizontal
        // Grazing: at the top with a horizontal velocity, v² = 1.5 g d > g d, so the parabola
        // (curvature g/v²) touches the circle (curvature 1/d) from outside: a double root.
        (90.0 * deg, [(1.5 * g * d).sqrt(), 0.0], 0.25, 1e-6),
        // Nearly grazing but crossing: v² = 1.1 g d and a small inward normal component.
        (90.0 * deg, [(1.1 * g * d).sqrt(), -1e-3], 0.25, 1e-11),
    ];
    for &(phi, v_hit, t_hit, tol) in cases {
        let (r0, v0) = aimed(centre, d, g, phi, v_hit, t_hit);
        // Check the geometry: no contact before t_hit (distance > d on a fine grid).
        for k in 0..2000 {
            let t = t_hit * k as f64 / 2000.0;
            let (x, y) = (r0[0] + v0[0] * t, r0[1] + v0[1] * t - 0.5 * g * t * t);
            let dist = ((x - centre[0]).powi(2) + (y - centre[1]).powi(2)).sqrt();
            assert!(
                dist > d,
                "bad case φ = {phi}: contact at t = {t} before {t_hit}"
            );
        }
        // The solver directly, over the whole flight…
        let rel = [r0[0] - centre[0], r0[1] - centre[1]];
        let t = contact::against_stopped(rel, v0, g, d, 1.0).expect("contact");
        assert!(
            t >= 0.0 && (t - t_hit).abs() <= tol * t_hit,
            "φ = {phi}: solver {t} vs {t_hit}"
        );
        // …and the engine, through its cell crossings.
        let mut e = Engine::new(
            config(d, g, None),
            &[centre, r0],
            &[[0.0, 0.0], v0],
            &[0.0, 0.0],
        );
        e.freeze(0);
        let t = first_event_with(&mut e, |p| p == Partner::Disk(0));
        assert!(
            (t - t_hit).abs() <= tol * t_hit,
            "φ = {phi}: engine {t} vs {t_hit}"
        );
        assert!(e.is_stopped(0));
    }
}

#[test]
fn contact_solver_handles_touching_and_invalid_states() {
    let d = 0.02;
    // Touching and approaching: now. Receding: nothing (linear) / the return (gravity).
    assert_eq!(contact::linear_pair([d, 0.0], [-1.0, 0.0], d), Some(0.0));
    assert_eq!(contact::linear_pair([d, 0.0], [1.0, 0.0], d), None);
    assert_eq!(
        contact::linear_pair([0.99 * d, 0.0], [-1.0, 0.3], d),
        Some(0.0)
    );
    assert_eq!(contact::linear_pair([0.99 * d, 0.0], [1.0, 0.3], d), None);
    // Resting on top of a stopped disk (pulled in by gravity): collide now.
    assert_eq!(
        contact::against_stopped([0.0, d], [0.0, 0.0], 1.0, d, 1.0),
        Some(0.0)
    );
    // Overlapping slightly, receding upwards at 0.1: back at the same separation after
    // t = 2 v / g (vertical flight), and never deeper in between.
    let r = [0.0, d * (1.0 - 1e-12)];
    let t = contact::against_stopped(r, [0.0, 0.1], 1.0, d, 10.0).expect("return");
    assert!((t - 0.2).abs() < 1e-12, "{t}");
    // Floor: below the surface and rising: back after 2 v_y / g; falling: now.
    assert_eq!(contact::floor(-1e-15, 0.1, 1.0), Some(0.2));
    assert_eq!(contact::floor(-1e-15, -0.1, 1.0), Some(0.0));
    assert_eq!(contact::floor(0.0, 0.0, 1.0), Some(0.0));
    // Never a negative time, for random states near contact.
    let mut rng = proto::seed::realization_rng(3, 3, 0);
    for _ in 0..100_000 {
        let a = 2.0 * std::f64::consts::PI * half_open01(&mut rng);
        let s = d * (1.0 + 1e-3 * (2.0 * half_open01(&mut rng) - 1.0));
        let r = [s * a.cos(), s * a.sin()];
        let v = [
            2.0 * half_open01(&mut rng) - 1.0,
            2.0 * half_open01(&mut rng) - 1.0,
        ];
        if let Some(t) = contact::against_stopped(r, v, 1.0, d, 1.0) {
            assert!((0.0..=1.0).contains(&t));
            // The contact found is a contact: |r(t)| within rounding of d…
            let (x, y) = (r[0] + v[0] * t, r[1] + v[1] * t - 0.5 * t * t);
            let dist = (x * x + y * y).sqrt();
            let f0 = r[0] * r[0] + r[1] * r[1] - d * d;
            if f0 > 1e-13 * d * d {
                assert!((dist - d).abs() < 1e-9 * d, "dist {dist} at {t}");
            }
        }
        if let Some(t) = contact::linear_pair(r, v, d) {
            assert!(t >= 0.0);
        }
    }
}
