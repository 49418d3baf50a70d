//! The Walton collision operator of the tapping model (docs/tapping.md#collisions, thesis eqs.
//! 2.1.1–2.1.14): momentum and contact-point angular momentum conservation, energy conservation in
//! the elastic smooth limit, hand-computed oblique collisions in the sliding and the sticking
//! branch, continuity of ε(v) at v₀ and of β(γ) at the sliding/sticking switch γ₀.

use worker::models::tapping::collision::{
    Body, Material, collide, normal_restitution, tangential_restitution,
};
use worker::uniform::half_open01;

const TYPE_A: Material = Material {
    eps0: 0.6,
    mu: 0.4,
    beta0: 0.5,
    v0: 0.02,
    q: 0.5,
    powers: worker::models::tapping::Powers::Portable,
};
const TYPE_B: Material = Material {
    eps0: 0.9,
    mu: 0.2,
    ..TYPE_A
};
const R: f64 = 0.00892;

fn disk(v: [f64; 2], omega: f64) -> Body {
    Body {
        v,
        omega,
        radius: R,
        mass: 1.0,
    }
}

/// Random approaching pair: normal, two bodies (u_n < 0).
fn random_pair(rng: &mut rand_chacha::ChaCha20Rng) -> ([f64; 2], Body, Body) {
    loop {
        let a = 2.0 * std::f64::consts::PI * half_open01(rng);
        let n = [a.cos(), a.sin()];
        let s = 10f64.powf(-3.0 + 3.0 * half_open01(rng)); // speeds 1e-3 … 1
        let mut r = || s * (2.0 * half_open01(rng) - 1.0);
        let b1 = disk([r(), r()], r() / R);
        let b2 = disk([r(), r()], r() / R);
        let un = (b1.v[0] - b2.v[0]) * n[0] + (b1.v[1] - b2.v[1]) * n[1];
        if un < 0.0 {
            return (n, b1, b2);
        }
    }
}

#[test]
fn momentum_and_contact_angular_momentum_are_conserved() {
    let mut rng = proto::seed::realization_rng(11, 1, 0);
    for m in [TYPE_A, TYPE_B] {
        for _ in 0..10_000 {
            let (n, mut b1, mut b2) = random_pair(&mut rng);
            let (p0, l0) = (
                [b1.v[0] + b2.v[0], b1.v[1] + b2.v[1]],
                // angular momentum about the contact point: spin I ω plus r × m v with the
                // centres at ±R n from the contact point
                contact_angular_momentum(&m, n, &b1, &b2),
            );
            let scale = b1.v[0].abs() + b1.v[1].abs() + b2.v[0].abs() + b2.v[1].abs();
            collide(&m, n, &mut b1, &mut b2);
            let p1 = [b1.v[0] + b2.v[0], b1.v[1] + b2.v[1]];
            let l1 = contact_angular_momentum(&m, n, &b1, &b2);
            assert!(
                (p1[0] - p0[0]).abs() <= 1e-14 * scale.max(1.0)
                    && (p1[1] - p0[1]).abs() <= 1e-14 * scale.max(1.0),
                "momentum {p0:?} → {p1:?}"
            );
            assert!(
                (l1 - l0).abs() <= 1e-14 * (scale * R).max(1e-16),
                "angular momentum {l0} → {l1}"
            );
        }
    }
}

fn contact_angular_momentum(m: &Material, n: [f64; 2], b1: &Body, b2: &Body) -> f64 {
    let cross = |r: [f64; 2], v: [f64; 2]| r[0] * v[1] - r[1] * v[0];
    let i = m.q * R * R;
    i * b1.omega
        + cross([R * n[0], R * n[1]], b1.v)
        + i * b2.omega
        + cross([-R * n[0], -R * n[1]], b2.v)
}

#[test]
fn elastic_smooth_collisions_keep_the_energy() {
    // ε₀ = 1 with v₀ above every speed: ε = 1; μ = 0: β = −1, no tangential impulse.
    let m = Material {
        eps0: 1.0,
        mu: 0.0,
        beta0: 0.5,
        v0: 1e9,
        q: 0.5,
        powers: worker::models::tapping::Powers::Portable,
    };
    let energy =
        |b: &Body| 0.5 * (b.v[0] * b.v[0] + b.v[1] * b.v[1]) + 0.25 * R * R * b.omega * b.omega;
    let mut rng = proto::seed::realization_rng(12, 1, 0);
    for _ in 0..10_000 {
        let (n, mut b1, mut b2) = random_pair(&mut rng);
        let e0 = energy(&b1) + energy(&b2);
        let spins = (b1.omega, b2.omega);
        collide(&m, n, &mut b1, &mut b2);
        let e1 = energy(&b1) + energy(&b2);
        assert!((e1 - e0).abs() <= 1e-14 * e0, "energy {e0} → {e1}");
        assert_eq!(
            (b1.omega, b2.omega),
            spins,
            "a smooth collision changed a spin"
        );
    }
    // …and an inelastic one loses energy.
    let (n, mut b1, mut b2) = random_pair(&mut rng);
    let e0 = energy(&b1) + energy(&b2);
    collide(&TYPE_A, n, &mut b1, &mut b2);
    assert!(energy(&b1) + energy(&b2) < e0);
}

/// Hand computation for disk 1 on top of disk 2 (n = (0, 1), t = (−1, 0)), disk 2 at rest,
/// no spins: u_n = v_y, u_t = −v_x; m₁₂ = 1/2; P_n = −(1 + ε) u_n / 2,
/// P_t = −(1 + β) u_t / (2 (1 + 1/q)); ΔP = P_n n + P_t t = (−P_t, P_n);
/// v₁' = v₁ + ΔP, v₂' = −ΔP, ω₁' = ω₂' = −P_t / (q R).
fn hand(v1: [f64; 2], eps: f64, beta: f64) -> ([f64; 2], [f64; 2], f64) {
    let (un, ut) = (v1[1], -v1[0]);
    let q = 0.5;
    let pn = -(1.0 + eps) * un / 2.0;
    let pt = -(1.0 + beta) * ut / (2.0 * (1.0 + 1.0 / q));
    let dp = [-pt, pn];
    (
        [v1[0] + dp[0], v1[1] + dp[1]],
        [-dp[0], -dp[1]],
        -pt / (q * R),
    )
}

#[test]
fn oblique_collision_sliding_branch_matches_the_hand_computation() {
    // |u_n| = 0.05 > v₀: ε = ε₀ (0.05/0.02)^(−1/4). |u_n|/|u_t| = 1/6, so
    // β = −1 + μ (1 + 1/q)(1 + ε)/6 = −1 + 0.2 (1 + ε) < β₀: sliding (Coulomb).
    let v1 = [0.3, -0.05];
    let eps = 0.6 * (0.05f64 / 0.02).powf(-0.25);
    let beta = -1.0 + 0.4 * 3.0 * (1.0 + eps) / 6.0;
    assert!(beta < 0.5);
    let (w1, w2, spin) = hand(v1, eps, beta);
    let (mut b1, mut b2) = (disk(v1, 0.0), disk([0.0, 0.0], 0.0));
    let out = collide(&TYPE_A, [0.0, 1.0], &mut b1, &mut b2);
    assert!((out.eps - eps).abs() < 1e-15 && (out.beta - beta).abs() < 1e-15);
    for (got, want) in [(b1.v, w1), (b2.v, w2)] {
        assert!(
            (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
            "{got:?} vs {want:?}"
        );
    }
    assert!((b1.omega - spin).abs() < 1e-12 && (b2.omega - spin).abs() < 1e-12);
    // Sliding means Coulomb's law holds with equality: |P_t| = μ P_n.
    let pn = out.impulse[1];
    let pt = -out.impulse[0];
    assert!(
        (pt.abs() - 0.4 * pn).abs() < 1e-15,
        "P_t {pt}, μ P_n {}",
        0.4 * pn
    );
}

#[test]
fn oblique_collision_sticking_branch_matches_the_hand_computation() {
    // |u_n| = 0.01 < v₀: ε = 1 − (1 − ε₀)(0.5)^(1/5); |u_n|/|u_t| = 2: the Coulomb value
    // exceeds β₀, so β = β₀ = 0.5 and the slip reverses: u_t' = −β₀ u_t.
    let v1 = [0.005, -0.01];
    let eps = 1.0 - 0.4 * 0.5f64.powf(0.2);
    let beta = 0.5;
    assert!(-1.0 + 0.4 * 3.0 * (1.0 + eps) * 2.0 > beta);
    let (w1, w2, spin) = hand(v1, eps, beta);
    let (mut b1, mut b2) = (disk(v1, 0.0), disk([0.0, 0.0], 0.0));
    let out = collide(&TYPE_A, [0.0, 1.0], &mut b1, &mut b2);
    assert!((out.eps - eps).abs() < 1e-15 && out.beta == 0.5);
    for (got, want) in [(b1.v, w1), (b2.v, w2)] {
        assert!(
            (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
            "{got:?} vs {want:?}"
        );
    }
    assert!((b1.omega - spin).abs() < 1e-12 && (b2.omega - spin).abs() < 1e-12);
    // Post-collision slip: (v₁' − v₂')·t − R(ω₁' + ω₂') = −β u_t.
    let ut_after = -(b1.v[0] - b2.v[0]) - R * (b1.omega + b2.omega);
    assert!(
        (ut_after - (-beta * -v1[0])).abs() < 1e-12,
        "slip after {ut_after}"
    );
}

#[test]
fn wall_collision_reverses_the_normal_velocity_by_eps() {
    // Floor (infinite mass): u_n' = −ε u_n, the floor unchanged.
    let mut b1 = disk([0.1, -0.3], 5.0);
    let mut floor = Body {
        v: [0.0, 0.0],
        omega: 0.0,
        radius: R,
        mass: f64::INFINITY,
    };
    let out = collide(&TYPE_B, [0.0, 1.0], &mut b1, &mut floor);
    assert!((b1.v[1] - 0.3 * out.eps).abs() < 1e-15);
    assert_eq!(floor.v, [0.0, 0.0]);
    // Slip with the infinite-mass partner: u_t = v·t − R ω, t = (−1, 0).
    let ut_before = -0.1 - R * 5.0;
    let ut_after = -b1.v[0] - R * b1.omega;
    assert!((ut_after + out.beta * ut_before).abs() < 1e-14);
}

#[test]
fn restitution_laws_are_continuous_at_their_switches() {
    for m in [TYPE_A, TYPE_B] {
        // ε(v) at v₀ from both sides, and ε(0) = 1.
        let below = normal_restitution(&m, m.v0 * (1.0 - 1e-12));
        let above = normal_restitution(&m, m.v0 * (1.0 + 1e-12));
        assert!((below - m.eps0).abs() < 1e-11 && (above - m.eps0).abs() < 1e-11);
        assert_eq!(normal_restitution(&m, 0.0), 1.0);
        // β(γ) at γ₀, where −1 + μ(1 + 1/q)(1 + ε) |u_n|/|u_t| = β₀.
        let un = 0.01;
        let eps = normal_restitution(&m, un);
        let ratio0 = (1.0 + m.beta0) / (m.mu * (1.0 + 1.0 / m.q) * (1.0 + eps));
        let ut0 = un / ratio0;
        for h in [1e-4, 1e-6, 1e-8] {
            let b_slide = tangential_restitution(&m, eps, un, ut0 * (1.0 + h));
            let b_stick = tangential_restitution(&m, eps, un, ut0 * (1.0 - h));
            assert_eq!(b_stick, m.beta0, "below γ₀ the contact sticks");
            assert!(b_slide < m.beta0, "above γ₀ it slides");
            assert!(
                (b_stick - b_slide).abs() < 10.0 * h * (1.0 + m.beta0),
                "jump {} at h = {h}",
                b_stick - b_slide
            );
        }
    }
}

/// The portable fifth root, exp(ln(x)/5), agrees with `powf` on (0, 1] to the rounding of
/// ln(x)/5 (a relative (|ln x|/5 + 2)·ε: a few ulp where ε(v) is far from 1, about a hundred
/// where x^(1/5) < 1e-50 and ε is 1), is 0 at and below the normal range (where ε is 1 to the
/// last bit either way), and ε(v) of both agree to 1e-15.
#[test]
fn portable_fifth_root_agrees_with_libm() {
    use worker::models::tapping::Powers;
    let mut worst = 0.0f64;
    for i in 0..=200_000 {
        let x = (-700.0 * f64::from(i) / 200_000.0).exp();
        let (a, b) = (Powers::Portable.fifth_root(x), Powers::Libm.fifth_root(x));
        let bound = (x.ln().abs() / 5.0 + 2.0) * f64::EPSILON;
        worst = worst.max((a / b - 1.0).abs() / bound);
    }
    assert!(worst <= 1.0, "worst {worst} of the bound");
    assert_eq!(Powers::Portable.fifth_root(0.0), 0.0);
    assert_eq!(Powers::Portable.fifth_root(1e-310), 0.0);
    for v in [0.0, 1e-310, 1e-9, 1e-3, 0.019, 0.02, 0.5] {
        let e = |powers| normal_restitution(&Material { powers, ..TYPE_A }, v);
        assert!(
            (e(Powers::Portable) - e(Powers::Libm)).abs() < 1e-15,
            "v = {v}"
        );
    }
    assert_eq!(
        normal_restitution(
            &Material {
                powers: Powers::Portable,
                ..TYPE_A
            },
            1e-310
        ),
        1.0
    );
}

/// A plan written before the choice existed reads as `libm` (so its runs replay), and the
/// choice is not part of the seed key.
#[test]
fn a_plan_without_powers_reads_as_libm_with_the_same_seed_key() {
    use worker::models::ModelSpec;
    use worker::models::tapping::Powers;
    use worker::models::tapping::model::TappingParams;
    let p = TappingParams::default();
    assert_eq!(p.disks.powers, Powers::Portable);
    let mut old = serde_json::to_value(&p).unwrap();
    old["disks"].as_object_mut().unwrap().remove("powers");
    let read: TappingParams = serde_json::from_value(old).unwrap();
    assert_eq!(read.disks.powers, Powers::Libm);
    assert_eq!(
        ModelSpec::Tapping(read).key(),
        ModelSpec::Tapping(p).key(),
        "the powers are not part of the seed key"
    );
}
