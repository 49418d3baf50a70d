//! The tapping model (docs/tapping.md, thesis ch. 2–4): N equal rough inelastic disks in a box
//! of width 1 under gravity, compacted by repeated taps. A tap dilates the packing vertically by
//! (1 + ξ), gives every disk a random velocity and spin, and lets it settle by event-driven
//! dynamics until every disk is stopped. This module owns the parameters, the between-tap state
//! of a replica ([`Replica`], serialisable) and the per-tap record ([`TapRecord`]); the engine,
//! the collision law, the contact-time solvers and the packing observables live in the
//! submodules.
//!
//! Choices where the thesis's text leaves room (the printed program is the reference there;
//! docs/tapping.md#conventions-and-rules lists them all):
//! - the initial RSA places whole disks inside [0, 1] × [0, 0.5] (the program drops random
//!   centres and pushes overlapping pairs apart);
//! - tap velocities follow the program: uniform in [−2v_T, 2v_T] per component with
//!   v_T = (2 g ξ ⟨y⟩)^(1/2), spins in [−2ω_T, 2ω_T], and disks touching the floor (y < d
//!   before the dilation) get v_y = 0.1·ξ[%] + v_T ([`TapParameters::floor_kick`]); the total
//!   momentum is not set to zero (the thesis text says it is, the program does not do it);
//! - lifting (see [`engine`]) moves the disk along the contact normal; the program shoves disk
//!   pairs apart horizontally first and does not lift off walls.
//!
//! Those are the default rules; [`rules`] makes each rule where the engine, the program and
//! the text differ an option ([`TapParameters::rules`], `--rules engine|program|text`,
//! `--rule NAME=VALUE`).
//!
//! Randomness: every random number comes from the caller's `ChaCha20Rng` in a fixed order (RSA
//! centres x then y; per tap and disk: v_x, v_y unless the disk gets the floor kick, ω), so a
//! replica is a deterministic function of (parameters, stream).

pub mod collision;
pub mod contact;
pub mod engine;
pub mod model;
pub mod packing;
pub mod queue;
pub mod rules;

use crate::uniform::half_open01;
use collision::Material;
pub use collision::Powers;
use engine::{Counters, Engine, EngineConfig, StoppingRules};
use rand_chacha::ChaCha20Rng;
use rules::{Momentum, SpinThreshold, TapRules};
use serde::{Deserialize, Serialize};

/// Box width L (units of length).
pub const WIDTH: f64 = 1.0;
/// Height of the rectangle of the initial RSA placement.
pub const INITIAL_HEIGHT: f64 = 0.5;

/// Errors of the tapping model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TapError {
    /// A parameter is out of its range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Random sequential adsorption did not place all disks in [`PLACEMENT_TRIES`] tries (too
    /// dense for RSA in this box).
    #[error(
        "disks: RSA placed at most {placed} of {wanted} disks at density {density} in {tries} tries; \
         with few disks the walls make the box jam below that density: use more disks"
    )]
    PackingFailed {
        /// Tries made.
        tries: u32,
        /// Disks placed.
        placed: usize,
        /// Disks asked for.
        wanted: usize,
        /// The initial density asked for.
        density: f64,
    },
}

/// Parameters of the tapping model. `Default` is the thesis's type A disks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TapParameters {
    /// N: number of disks (default 1000).
    pub disks: usize,
    /// ρ₀: area fraction of the initial RSA placement in [0, 1] × [0, 0.5]; fixes the diameter
    /// by N·πd²/4 = ρ₀ · 0.5 (default 0.5, giving d = 0.017841 for N = 1000). RSA cannot go
    /// beyond ≈ 0.547, so at most 0.53 is accepted.
    pub initial_density: f64,
    /// ε₀: normal restitution at the critical speed (default 0.6, type A; B: 0.9), in (0, 1].
    pub eps0: f64,
    /// μ: Coulomb friction coefficient (default 0.4, type A; B: 0.2), ≥ 0.
    pub mu: f64,
    /// β₀: maximal (sticking) tangential restitution (default 0.5), in [−1, 1].
    pub beta0: f64,
    /// v₀: critical normal speed of ε(v), eq. 2.1.14 (default 0.02, units L/√(L/g)), > 0.
    pub v0: f64,
    /// q: moment-of-inertia factor I = q m (d/2)² (default 0.5, a uniform disk), > 0.
    pub inertia_factor: f64,
    /// g: gravity (default 1), > 0.
    pub gravity: f64,
    /// Disks touching the floor before the dilation (y < d) get v_y = `floor_kick` · ξ[%] +
    /// v_T instead of a random v_y, as the thesis's program does (default 0.1, velocity per
    /// percent of ξ); 0 disables the kick (they then get a random v_y like the others).
    pub floor_kick: f64,
    /// Upper bound of the speed² stopping threshold (default 1e-4).
    pub stop_speed2: f64,
    /// The speed threshold is `stop_speed_growth · g · t` (t since the tap) until it reaches
    /// √stop_speed2 (default 0.1).
    pub stop_speed_growth: f64,
    /// Spin threshold = this × speed threshold / d (default 4).
    pub stop_spin_factor: f64,
    /// Number of last collisions the stopping criteria look at (default 10).
    pub stop_history: usize,
    /// Rate criterion factor (default 1000): last `stop_history` collisions within 1/this of
    /// the system's mean time between collisions.
    pub stop_rate_factor: f64,
    /// Largest lift, in diameters (default √2/10).
    pub lift_max: f64,
    /// Speed divisor of a slow-down after a lift (default 3).
    pub lift_slow_factor: f64,
    /// Slow-downs after which a lifted disk is stopped (default 40).
    pub lift_slow_steps: u32,
    /// Collisions per settle after which the remaining disks are stopped (default 10⁸).
    pub max_collisions: u64,
    /// The rules where the engine, the thesis's program and its text differ (see [`rules`]);
    /// default the engine's. Must stay the last field but one: the seed key leaves the default
    /// rules out, so points without rules keep their seeds ([`model::Tapping`]'s `key_bytes`).
    #[serde(default)]
    pub rules: TapRules,
    /// How ε(v)'s power is computed ([`Powers`]); default `portable`, a plan written before
    /// the choice reads as `libm`. Not part of the seed key. Must stay the last field.
    #[serde(default = "Powers::before_choices")]
    pub powers: Powers,
}

impl rules::RuleSlots for TapParameters {
    fn rules(&self) -> &TapRules {
        &self.rules
    }
    fn rules_mut(&mut self) -> &mut TapRules {
        &mut self.rules
    }
    fn floor_kick(&self) -> f64 {
        self.floor_kick
    }
    fn floor_kick_mut(&mut self) -> &mut f64 {
        &mut self.floor_kick
    }
}

impl Default for TapParameters {
    fn default() -> Self {
        Self::type_a()
    }
}

impl TapParameters {
    /// The thesis's type A disks (ε₀ = 0.6, μ = 0.4), N = 1000.
    pub fn type_a() -> Self {
        let rules = StoppingRules::default();
        Self {
            disks: 1000,
            initial_density: 0.5,
            eps0: 0.6,
            mu: 0.4,
            beta0: 0.5,
            v0: 0.02,
            inertia_factor: 0.5,
            gravity: 1.0,
            floor_kick: 0.1,
            stop_speed2: rules.speed2_max,
            stop_speed_growth: rules.speed_growth,
            stop_spin_factor: rules.spin_factor,
            stop_history: rules.history,
            stop_rate_factor: rules.rate_factor,
            lift_max: rules.lift_max,
            lift_slow_factor: rules.slow_factor,
            lift_slow_steps: rules.slow_steps_max,
            max_collisions: rules.max_collisions,
            rules: TapRules::default(),
            powers: Powers::default(),
        }
    }

    /// The thesis's type B disks (ε₀ = 0.9, μ = 0.2), N = 1000.
    pub fn type_b() -> Self {
        Self {
            eps0: 0.9,
            mu: 0.2,
            ..Self::type_a()
        }
    }

    /// The disk diameter: N·πd²/4 = ρ₀ · 1 · 0.5.
    pub fn diameter(&self) -> f64 {
        (4.0 * self.initial_density * WIDTH * INITIAL_HEIGHT
            / (std::f64::consts::PI * self.disks as f64))
            .sqrt()
    }

    /// Checks every parameter; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), TapError> {
        fn bad(name: &'static str, reason: impl Into<String>) -> Result<(), TapError> {
            Err(TapError::InvalidParameter {
                name,
                reason: reason.into(),
            })
        }
        if self.disks == 0 {
            return bad("disks", "N must be at least 1");
        }
        if !(self.initial_density > 0.0 && self.initial_density <= 0.53) {
            return bad(
                "initial_density",
                format!("{} is not in (0, 0.53]", self.initial_density),
            );
        }
        let d = self.diameter();
        if !(d <= INITIAL_HEIGHT / 4.0) {
            return bad(
                "disks",
                format!(
                    "{} disks at density {} have d = {d:.4}, more than a quarter of the initial height; \
                     the box does not fit them",
                    self.disks, self.initial_density
                ),
            );
        }
        if !(self.eps0 > 0.0 && self.eps0 <= 1.0) {
            return bad("eps0", format!("{} is not in (0, 1]", self.eps0));
        }
        if !(self.mu >= 0.0 && self.mu.is_finite()) {
            return bad("mu", format!("{} is not ≥ 0", self.mu));
        }
        if !(-1.0..=1.0).contains(&self.beta0) {
            return bad("beta0", format!("{} is not in [-1, 1]", self.beta0));
        }
        if !(self.v0 > 0.0 && self.v0.is_finite()) {
            return bad("v0", format!("{} is not > 0", self.v0));
        }
        if !(self.inertia_factor > 0.0 && self.inertia_factor.is_finite()) {
            return bad(
                "inertia_factor",
                format!("{} is not > 0", self.inertia_factor),
            );
        }
        if !(self.gravity > 0.0 && self.gravity.is_finite()) {
            return bad("gravity", format!("{} is not > 0", self.gravity));
        }
        if !(self.floor_kick >= 0.0 && self.floor_kick.is_finite()) {
            return bad("floor_kick", format!("{} is not ≥ 0", self.floor_kick));
        }
        if !(self.stop_speed2 > 0.0 && self.stop_speed2.is_finite()) {
            return bad("stop_speed2", format!("{} is not > 0", self.stop_speed2));
        }
        if !(self.stop_speed_growth > 0.0 && self.stop_speed_growth.is_finite()) {
            return bad(
                "stop_speed_growth",
                format!("{} is not > 0", self.stop_speed_growth),
            );
        }
        if !(self.stop_spin_factor > 0.0 && self.stop_spin_factor.is_finite()) {
            return bad(
                "stop_spin_factor",
                format!("{} is not > 0", self.stop_spin_factor),
            );
        }
        if self.stop_history < 2 {
            return bad("stop_history", "must be at least 2");
        }
        if !(self.stop_rate_factor > 0.0 && self.stop_rate_factor.is_finite()) {
            return bad(
                "stop_rate_factor",
                format!("{} is not > 0", self.stop_rate_factor),
            );
        }
        if !(0.0..=0.5).contains(&self.lift_max) {
            return bad("lift_max", format!("{} is not in [0, 0.5]", self.lift_max));
        }
        if !(self.lift_slow_factor > 1.0 && self.lift_slow_factor.is_finite()) {
            return bad(
                "lift_slow_factor",
                format!("{} is not > 1", self.lift_slow_factor),
            );
        }
        if self.max_collisions == 0 {
            return bad("max_collisions", "must be at least 1");
        }
        Ok(())
    }

    /// The collision material.
    pub fn material(&self) -> Material {
        Material {
            eps0: self.eps0,
            mu: self.mu,
            beta0: self.beta0,
            v0: self.v0,
            q: self.inertia_factor,
            powers: self.powers,
        }
    }

    /// The stopping rules of a settle.
    pub fn stopping_rules(&self) -> StoppingRules {
        let spin_factor = match self.rules.spin_threshold {
            SpinThreshold::Codes => self.stop_spin_factor,
            // ½ q (d/2)² ω² = ratio · ½ v²  ⇔  ω = (v / d) · √(4 ratio / q)
            SpinThreshold::Text => {
                (4.0 * rules::TEXT_SPIN_ENERGY_RATIO / self.inertia_factor).sqrt()
            }
        };
        StoppingRules {
            speed2_max: self.stop_speed2,
            speed_growth: self.stop_speed_growth,
            spin_factor,
            history: self.stop_history,
            rate_factor: self.stop_rate_factor,
            rate_min_collisions: 1000,
            lift_max: self.lift_max,
            slow_factor: self.lift_slow_factor,
            slow_steps_max: self.lift_slow_steps,
            max_collisions: self.max_collisions,
            lift_move: self.rules.lift_move,
            lift_off: self.rules.lift_off,
            stop_support: self.rules.stop_support,
        }
    }
}

/// Checks a tap intensity ξ (a fraction: 0.03 for 3 %).
pub fn validate_xi(xi: f64) -> Result<(), TapError> {
    if !(0.0..=1.0).contains(&xi) {
        return Err(TapError::InvalidParameter {
            name: "xi",
            reason: format!("{xi} is not in [0, 1] (a fraction: 0.03 for 3 %)"),
        });
    }
    Ok(())
}

/// What one tap (or the initial packing) produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TapRecord {
    /// Bulk packing density: disk area over Voronoi-cell area of the disks centred in a window
    /// away from walls, floor and surface (see [`packing::bulk_density`]).
    pub density: f64,
    /// N·πd²/4 over (width × height).
    pub global_density: f64,
    /// Mean height of the free surface (see [`packing`]).
    pub height: f64,
    /// Simulated duration of the settle (units √(L/g)).
    pub settle_time: f64,
    /// Largest overlap seen at any collision, in diameters.
    pub max_overlap: f64,
    /// The engine's counters of the settle: collisions (all and by kind), events, stops by
    /// cause, lifts.
    pub counters: Counters,
}

/// Everything of a replica between taps, when all disks are stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Replica {
    /// Disk centres.
    positions: Vec<[f64; 2]>,
    /// Disk diameter.
    diameter: f64,
    /// Taps done after the initial packing (0 right after [`Replica::new`]).
    taps: u64,
    /// Collisions of all settles so far.
    total_collisions: u64,
}

/// A tap's kicks for disks of diameter `d` at `positions`, intensity `xi` (see the module
/// doc): the velocities and spins drawn, with the floor kick and the momentum rule applied;
/// the positions are dilated by 1 + ξ.
pub fn kicks(
    p: &TapParameters,
    positions: &mut [[f64; 2]],
    d: f64,
    xi: f64,
    rng: &mut ChaCha20Rng,
) -> (Vec<[f64; 2]>, Vec<f64>) {
    let n = positions.len();
    let g = p.gravity;
    let mean_y = positions.iter().map(|q| q[1]).sum::<f64>() / n as f64;
    let gain = g * xi * mean_y; // ⟨ΔE⟩ per unit mass
    let v_t = (2.0 * gain).sqrt();
    let inertia = p.inertia_factor * 0.25 * d * d;
    let w_t = (2.0 * gain / inertia).sqrt();
    let mut velocities = Vec::with_capacity(n);
    let mut spins = Vec::with_capacity(n);
    for q in positions.iter_mut() {
        let vx = (4.0 * half_open01(rng) - 2.0) * v_t;
        let vy = if p.floor_kick > 0.0 && q[1] < d {
            p.floor_kick * 100.0 * xi + v_t
        } else {
            (4.0 * half_open01(rng) - 2.0) * v_t
        };
        let w = (4.0 * half_open01(rng) - 2.0) * w_t;
        q[1] *= 1.0 + xi;
        velocities.push([vx, vy]);
        spins.push(w);
    }
    if p.rules.momentum == Momentum::Zeroed {
        let mean = velocities
            .iter()
            .fold([0.0; 2], |a, v| [a[0] + v[0], a[1] + v[1]])
            .map(|c| c / n as f64);
        for v in &mut velocities {
            v[0] -= mean[0];
            v[1] -= mean[1];
        }
    }
    (velocities, spins)
}

/// Tries of the initial RSA placement before a replica gives up (see [`Replica::new`]).
pub const PLACEMENT_TRIES: u32 = 20;

impl Replica {
    /// RSA placement at ρ₀ in [0,1]×[0,0.5], one settle from rest, then one tap at intensity
    /// `xi`; the record is that tap's. The replica then counts 0 taps.
    pub fn new(
        p: &TapParameters,
        xi: f64,
        rng: &mut ChaCha20Rng,
    ) -> Result<(Self, TapRecord), TapError> {
        p.validate()?;
        validate_xi(xi)?;
        let d = p.diameter();
        // RSA at ρ₀ = 0.5 is close to its jamming coverage (≈ 0.547 without walls); in a small
        // box the walls lower it, and a placement can jam short of N (about one in three at
        // N = 40). A jammed placement starts again from the continuing random stream: the
        // result is still a function of the stream alone, and a placement that succeeds at
        // once is unchanged.
        let mut best = 0;
        let mut centres = None;
        for _ in 0..PLACEMENT_TRIES {
            match packing::rsa(
                p.disks,
                d,
                WIDTH,
                INITIAL_HEIGHT,
                20_000 * p.disks as u64 + 1_000_000,
                rng,
            ) {
                Ok(c) => {
                    centres = Some(c);
                    break;
                }
                Err(placed) => best = best.max(placed),
            }
        }
        let centres = centres.ok_or(TapError::PackingFailed {
            tries: PLACEMENT_TRIES,
            placed: best,
            wanted: p.disks,
            density: p.initial_density,
        })?;
        let mut replica = Self {
            positions: centres,
            diameter: d,
            taps: 0,
            total_collisions: 0,
        };
        let n = p.disks;
        let first = replica.settle(p, vec![[0.0; 2]; n], vec![0.0; n]);
        replica.positions = first.0;
        replica.total_collisions += first.1.counters.collisions;
        let record = replica.tap_inner(p, xi, rng);
        replica.taps = 0;
        Ok((replica, record))
    }

    /// One tap at intensity `xi` (a fraction: 0.03 for 3 %): dilate, random kicks, settle.
    pub fn tap(
        &mut self,
        p: &TapParameters,
        xi: f64,
        rng: &mut ChaCha20Rng,
    ) -> Result<TapRecord, TapError> {
        p.validate()?;
        validate_xi(xi)?;
        if p.disks != self.positions.len() || p.diameter() != self.diameter {
            return Err(TapError::InvalidParameter {
                name: "disks",
                reason: format!(
                    "the replica has {} disks of diameter {}, the parameters {} of {}",
                    self.positions.len(),
                    self.diameter,
                    p.disks,
                    p.diameter()
                ),
            });
        }
        Ok(self.tap_inner(p, xi, rng))
    }

    fn tap_inner(&mut self, p: &TapParameters, xi: f64, rng: &mut ChaCha20Rng) -> TapRecord {
        let (velocities, spins) = kicks(p, &mut self.positions, self.diameter, xi, rng);
        let (positions, record) = self.settle(p, velocities, spins);
        self.positions = positions;
        self.taps += 1;
        self.total_collisions += record.counters.collisions;
        record
    }

    /// Settles from the current positions with the given velocities and spins.
    fn settle(
        &self,
        p: &TapParameters,
        velocities: Vec<[f64; 2]>,
        spins: Vec<f64>,
    ) -> (Vec<[f64; 2]>, TapRecord) {
        let top = self.positions.iter().map(|q| q[1]).fold(0.0, f64::max);
        let cfg = EngineConfig {
            diameter: self.diameter,
            width: WIDTH,
            gravity: p.gravity,
            ceiling: None,
            grid_height: (1.5 * top).max(2.0 * INITIAL_HEIGHT),
            material: p.material(),
            stopping: Some(p.stopping_rules()),
        };
        let mut engine = Engine::new(cfg, &self.positions, &velocities, &spins);
        let c = engine.settle();
        let positions = engine.positions();
        let d = self.diameter;
        let h = packing::height(&positions, d, WIDTH);
        let record = TapRecord {
            density: packing::bulk_density(&positions, d, WIDTH, h),
            global_density: packing::global_density(positions.len(), d, WIDTH, h),
            height: h,
            settle_time: engine.now(),
            max_overlap: engine.max_overlap(),
            counters: c,
        };
        (positions, record)
    }

    /// Disk centres (all disks at rest).
    pub fn disks(&self) -> &[[f64; 2]] {
        &self.positions
    }

    /// Disk diameter.
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Taps done after the initial packing.
    pub fn taps(&self) -> u64 {
        self.taps
    }

    /// Collisions of all settles so far (including the initial ones).
    pub fn total_collisions(&self) -> u64 {
        self.total_collisions
    }
}
