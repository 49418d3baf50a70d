//! The collision operator of the tapping model: Walton's rough inelastic hard-disk collision
//! (docs/tapping.md#collisions, thesis eqs. 2.1.1–2.1.14) with a velocity-dependent normal
//! restitution ε(v) and a Coulomb/sticking tangential restitution β(γ). One law serves disk–disk,
//! disk–wall, disk–floor and disk–stopped-disk contacts; a wall, the floor and a stopped disk are
//! bodies of infinite mass that do not spin.
//!
//! Conventions. The contact normal `n` points from body 2 to body 1 (unit vector); the tangent
//! is `t = (−n_y, n_x)`. The contact-point relative velocity has the normal part
//! `u_n = (v₁ − v₂)·n` (negative when approaching) and the tangential slip
//! `u_t = (v₁ − v₂)·t − (R₁ω₁ + R₂ω₂)`. The collision maps `u_n → −ε u_n` and `u_t → −β u_t`,
//! with the impulse on body 1 `ΔP = −m₁₂(1 + ε) u_n n − m₁₂ (1 + β)/(1 + 1/q) u_t t`
//! (m₁₂ the reduced mass, m₁ for an infinite-mass partner) and spins changed by
//! `Δω_k = −(ΔP·t)/(q m_k R_k)` for both bodies. Linear momentum is conserved exactly up to
//! rounding; so is the angular momentum about the contact point.

/// The material of the disks: what a collision needs to know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// ε₀: normal restitution at the critical speed v₀ (0 < ε₀ ≤ 1).
    pub eps0: f64,
    /// μ: Coulomb friction coefficient (≥ 0).
    pub mu: f64,
    /// β₀: maximal tangential restitution, the sticking value (−1 ≤ β₀ ≤ 1).
    pub beta0: f64,
    /// v₀: critical normal speed of eq. 2.1.14 (> 0).
    pub v0: f64,
    /// q: moment-of-inertia factor, I = q m R² (1/2 for a uniform disk).
    pub q: f64,
    /// How ε(v)'s power is computed ([`Powers`]).
    pub powers: Powers,
}

/// How the restitution law's power (v/v₀)^(1/5) is computed. Serialised as its name; a plan
/// written before the choice existed reads as `libm`, the only way there was then.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Powers {
    /// `crate::numerics::elementary`: the same bits on every machine. A tapping trajectory is
    /// chaotic, so one ulp of ε changes it: this is what makes a realization replay identically
    /// on another processor.
    #[default]
    Portable,
    /// The platform's `powf`. glibc picks an FMA or a non-FMA variant at run time, and the two
    /// round differently now and then: trajectories differ between processors with and
    /// without FMA. Every run before `portable` existed.
    Libm,
}

impl Powers {
    /// The choice of a plan written before it existed.
    pub fn before_choices() -> Self {
        Powers::Libm
    }

    /// x^(1/5) for 0 ≤ x ≤ 1.
    #[inline]
    pub fn fifth_root(self, x: f64) -> f64 {
        match self {
            Powers::Libm => x.powf(0.2),
            // below the normal range x^(1/5) < 2^−204: ε is 1 to the last bit either way
            Powers::Portable if x < f64::MIN_POSITIVE => 0.0,
            Powers::Portable => {
                crate::numerics::elementary::exp(crate::numerics::elementary::ln(x) * 0.2)
            }
        }
    }
}

/// ε(v) of eq. 2.1.14: `1 − (1 − ε₀)(v/v₀)^(1/5)` for v ≤ v₀, `ε₀ (v/v₀)^(−1/4)` above;
/// continuous at v₀ (both give ε₀), 1 at v = 0, and never larger than 1.
#[inline]
pub fn normal_restitution(m: &Material, normal_speed: f64) -> f64 {
    let v = normal_speed.abs();
    if v <= m.v0 {
        1.0 - (1.0 - m.eps0) * m.powers.fifth_root(v / m.v0)
    } else {
        m.eps0 / (v / m.v0).sqrt().sqrt() // x^(−1/4), within 2 ulps of powf
    }
}

/// The program's clamp of cot γ: when the normal part of the contact velocity exceeds this many
/// times the tangential part (or the slip is zero), cot γ is taken as −30.
pub const COT_GAMMA_CLAMP: f64 = 30.0;

/// β of eqs. 2.1.9–2.1.10: `min{β₀, −1 − μ(1 + 1/q)(1 + ε) cot γ}` with
/// `cot γ = −|u_n|/|u_t|` (γ is the angle between the normal and the contact velocity, obtuse
/// for an approaching pair), clamped at −30. The first branch is sticking, the second
/// Coulomb sliding; the switch at cot γ₀ is continuous because it is a minimum.
#[inline]
pub fn tangential_restitution(m: &Material, eps: f64, normal_speed: f64, slip: f64) -> f64 {
    let un = normal_speed.abs();
    let ut = slip.abs();
    let cot_gamma = if un > COT_GAMMA_CLAMP * ut {
        -COT_GAMMA_CLAMP
    } else {
        -un / ut
    };
    let sliding = -1.0 - m.mu * (1.0 + 1.0 / m.q) * (1.0 + eps) * cot_gamma;
    sliding.min(m.beta0)
}

/// A body taking part in a collision: velocity, spin, radius, mass (`f64::INFINITY` for a
/// wall, the floor or a stopped disk).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Velocity (v_x, v_y).
    pub v: [f64; 2],
    /// Angular velocity ω (counter-clockwise positive).
    pub omega: f64,
    /// Radius R (ignored for an infinite-mass body).
    pub radius: f64,
    /// Mass (∞ for an immovable body).
    pub mass: f64,
}

/// What a collision did: the restitution coefficients used and the impulse on body 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// ε used.
    pub eps: f64,
    /// β used.
    pub beta: f64,
    /// Impulse on body 1 (body 2 receives its negative).
    pub impulse: [f64; 2],
    /// u_n before the collision (negative when approaching).
    pub normal_velocity: f64,
    /// u_t before the collision.
    pub slip: f64,
}

/// Applies the Walton collision to bodies `b1` and `b2` with contact normal `n` (unit, from
/// body 2 to body 1). An infinite-mass body is left unchanged. Applied to a pair that is not
/// approaching (u_n ≥ 0) it still acts (the engine never calls it so, except at u_n = 0).
pub fn collide(m: &Material, n: [f64; 2], b1: &mut Body, b2: &mut Body) -> Outcome {
    let t = [-n[1], n[0]];
    let dv = [b1.v[0] - b2.v[0], b1.v[1] - b2.v[1]];
    let un = dv[0] * n[0] + dv[1] * n[1];
    let spin1 = if b1.mass.is_finite() {
        b1.radius * b1.omega
    } else {
        0.0
    };
    let spin2 = if b2.mass.is_finite() {
        b2.radius * b2.omega
    } else {
        0.0
    };
    let ut = dv[0] * t[0] + dv[1] * t[1] - (spin1 + spin2);
    let inv_m1 = 1.0 / b1.mass;
    let inv_m2 = 1.0 / b2.mass;
    let reduced = 1.0 / (inv_m1 + inv_m2);
    let eps = normal_restitution(m, un);
    let beta = tangential_restitution(m, eps, un, ut);
    let pn = -reduced * (1.0 + eps) * un;
    let pt = -reduced * (1.0 + beta) / (1.0 + 1.0 / m.q) * ut;
    let impulse = [pn * n[0] + pt * t[0], pn * n[1] + pt * t[1]];
    // ΔP·t = pt since n ⟂ t.
    if b1.mass.is_finite() {
        b1.v[0] += impulse[0] * inv_m1;
        b1.v[1] += impulse[1] * inv_m1;
        b1.omega -= pt / (m.q * b1.mass * b1.radius);
    }
    if b2.mass.is_finite() {
        b2.v[0] -= impulse[0] * inv_m2;
        b2.v[1] -= impulse[1] * inv_m2;
        b2.omega -= pt / (m.q * b2.mass * b2.radius);
    }
    Outcome {
        eps,
        beta,
        impulse,
        normal_velocity: un,
        slip: ut,
    }
}
