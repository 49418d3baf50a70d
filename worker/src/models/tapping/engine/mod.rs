//! The event-driven engine of the tapping model: equal rough inelastic disks in parabolic free
//! flight in a box (walls x = 0 and x = W, floor y = 0, open top or, for tests, a ceiling),
//! colliding by the Walton law of [`super::collision`], and — when stopping rules are given —
//! settling until every disk is stopped (docs/tapping.md#the-tap-and-the-settle).
//!
//! Method (Marín–Risso–Cordero style). Disks carry delayed states (position, velocity, spin at
//! their own last update time) and are advanced only when they take part in an event. The box
//! is covered by a grid of square-ish cells of side ≥ d (the top row is open upwards); the
//! disks of all cells are kept in one array, cell after cell, so the cells of a row of a
//! neighbourhood are one contiguous run. Each moving disk has one predicted event — the
//! earliest of its contacts with walls, floor, ceiling, the moving and stopped disks of its 3×3
//! neighbourhood, and its cell crossing — kept in an indexed min-queue (a tournament tree,
//! [`super::queue`]). A prediction against a disk records that disk's event counter; a popped
//! event whose partner has changed since is stale and only triggers a new prediction (lazy
//! invalidation). After an event only the disks involved are re-predicted; when a disk stops,
//! its moving neighbours are re-predicted, since a frozen obstacle changes their relative
//! motion (linear → quartic). A prediction skips only
//! work that provably cannot change its answer — contact times shown by cheap bounds to be
//! later than the best so far (`earliest`, [`contact::linear_pair_before`],
//! [`contact::provably_after`]) — so the trajectory is bit for bit the one of the plain search.
//!
//! Stopping (docs/tapping.md#stopping-and-lifting): after each collision a moving disk whose last
//! `history` collisions all left it slower than `min(speed2_max, (speed_growth·g·t)²)` in speed²
//! and `spin_factor ×` that speed / d in spin is stopped ("speed"); so is one whose last `history`
//! collisions span less than `1/rate_factor` of the system's mean time between collisions ("rate").
//! A disk that is neither but hit the same partner `history` times in a row is lifted away from it
//! ([`Engine`]'s `lift`): moved along the contact normal by at most `lift_max·d`, never ending
//! closer to any other disk, wall or floor than to that partner, its speed reduced to pay for any
//! height gained (energy conserved), then slowed by factors of `slow_factor` until its next
//! collision is at least `1/slow_factor` of the time scale `max(mean collision interval, next other
//! event)` away; if it collides at once, or `slow_steps_max` slow-downs do not suffice, it is
//! stopped ("lift failure"). A settle that exceeds `max_collisions` stops the remaining disks
//! ("cap").

use super::collision::{self, Body, Material};
use super::contact;
use super::queue::EventQueue;
use super::rules::{LiftMove, LiftOff, SUPPORT_CUTOFF, StopSupport};
use serde::{Deserialize, Serialize};

mod cells;
mod dispatch;
mod predict;
mod settle;

const NONE: u32 = u32::MAX;

/// The program's sideways shove of a lifted pair, in units of `d − 0.9·|Δx|`.
const PROGRAM_SHOVE: f64 = 0.1;
/// The weight of the pair's horizontal separation in the program's shove.
const PROGRAM_SHOVE_OVERLAP: f64 = 0.9;
/// The program's vertical lift after a shove, in diameters.
const PROGRAM_LIFT: f64 = 0.1;
/// The program's lift off the floor, in diameters.
const PROGRAM_FLOOR_LIFT: f64 = 0.5;

/// What stopped a disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// Its last collisions all left it slow (speed and spin below the thresholds).
    Speed,
    /// Its last collisions came at `rate_factor ×` the system's mean rate.
    Rate,
    /// Lifting could not make its next collision non-imminent.
    Lift,
    /// The settle reached its collision cap.
    Cap,
}

/// The stopping criteria and lifting procedure of a settle
/// (docs/tapping.md#stopping-and-lifting). Defaults: the thesis's program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StoppingRules {
    /// Upper bound of the speed² threshold (default 1e-4, units (L/√(L/g))²).
    pub speed2_max: f64,
    /// The speed threshold grows as `speed_growth · g · t` with the time t since the tap
    /// (default 0.1) until it reaches √speed2_max.
    pub speed_growth: f64,
    /// Spin threshold = `spin_factor` × speed threshold / d (default 4).
    pub spin_factor: f64,
    /// Number of last collisions the criteria look at (default 10).
    pub history: usize,
    /// A disk whose last `history` collisions span less than 1/`rate_factor` of the mean time
    /// between collisions of the system is stopped (default 1000).
    pub rate_factor: f64,
    /// The rate criterion applies only after this many collisions in the settle (default 1000).
    pub rate_min_collisions: u64,
    /// Largest lift, in diameters (default √2/10).
    pub lift_max: f64,
    /// Speed divisor of each slow-down after a lift (default 3).
    pub slow_factor: f64,
    /// Slow-downs after which a lifted disk is stopped instead (default 40, a 3⁴⁰ ≈ 10¹⁹
    /// reduction; the program divides until the speed underflows to 0).
    pub slow_steps_max: u32,
    /// Collisions after which a settle stops its remaining disks (default 10⁸).
    pub max_collisions: u64,
    /// How a disk is lifted (default the engine's move along the contact normal).
    pub lift_move: LiftMove,
    /// Off which partners a disk may be lifted (default any).
    pub lift_off: LiftOff,
    /// Where the speed and rate criteria may stop a disk (default anywhere).
    pub stop_support: StopSupport,
}

impl Default for StoppingRules {
    fn default() -> Self {
        Self {
            speed2_max: 1e-4,
            speed_growth: 0.1,
            spin_factor: 4.0,
            history: 10,
            rate_factor: 1000.0,
            rate_min_collisions: 1000,
            lift_max: std::f64::consts::SQRT_2 / 10.0,
            slow_factor: 3.0,
            slow_steps_max: 40,
            max_collisions: 100_000_000,
            lift_move: LiftMove::Engine,
            lift_off: LiftOff::Any,
            stop_support: StopSupport::Any,
        }
    }
}

/// Geometry, field and material of an engine run.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineConfig {
    /// Disk diameter d.
    pub diameter: f64,
    /// Box width W (walls at x = 0 and x = W).
    pub width: f64,
    /// Gravity g (downwards, ≥ 0).
    pub gravity: f64,
    /// A ceiling at this height (only with g = 0; tests), or an open top.
    pub ceiling: Option<f64>,
    /// The cell grid covers heights [0, grid_height]; its top row is open upwards.
    pub grid_height: f64,
    /// Disk material.
    pub material: Material,
    /// Stopping criteria; `None`: disks never stop (free dynamics, tests).
    pub stopping: Option<StoppingRules>,
}

/// The other party of a predicted event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    /// Another disk.
    Disk(u32),
    /// The wall x = 0.
    LeftWall,
    /// The wall x = W.
    RightWall,
    /// The floor y = 0.
    Floor,
    /// The ceiling.
    Ceiling,
    /// Crossing into the cell on the left.
    CellLeft,
    /// … on the right.
    CellRight,
    /// … below.
    CellDown,
    /// … above.
    CellUp,
    /// No event.
    Nothing,
}

impl Partner {
    fn code(self, n: usize) -> u32 {
        match self {
            Partner::Disk(j) => j,
            Partner::LeftWall => n as u32,
            Partner::RightWall => n as u32 + 1,
            Partner::Floor => n as u32 + 2,
            Partner::Ceiling => n as u32 + 3,
            _ => n as u32 + 4,
        }
    }
}

/// One processed event, as returned by [`Engine::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Its time.
    pub time: f64,
    /// The disk whose prediction it was.
    pub disk: u32,
    /// The other party.
    pub partner: Partner,
    /// Whether it was a stale prediction (nothing happened but a new prediction).
    pub stale: bool,
}

/// A disk's delayed state. The fields a neighbour's prediction reads (x, y, vx, vy, t,
/// stopped) come first and the struct fills one cache line, so a scan loads one line per
/// candidate (the default layout put `stopped` at the far end).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct Disk {
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    t: f64,
    stopped: bool,
    cell: u32,
    spin: f64,
    count: u64,
}

#[derive(Debug, Clone, Copy)]
struct Prediction {
    time: f64,
    partner: Partner,
    partner_count: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Record {
    time: f64,
    speed2: f64,
    spin: f64,
    partner: u32,
}

/// Counters of a settle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Collisions (disk–disk, disk–wall, disk–floor, disk–stopped-disk).
    pub collisions: u64,
    /// All events popped, including cell crossings and stale predictions.
    pub events: u64,
    /// Cell crossings.
    pub crossings: u64,
    /// Stale predictions popped.
    pub stale: u64,
    /// Disks stopped by the speed criterion.
    pub stopped_by_speed: u64,
    /// … by the rate criterion.
    pub stopped_by_rate: u64,
    /// … because lifting failed.
    pub stopped_by_lift: u64,
    /// … by the collision cap.
    pub stopped_by_cap: u64,
    /// Lifts performed (with the program's move: disks shoved or raised).
    pub lifts: u64,
    /// Disk–disk collisions of two moving disks.
    pub collisions_moving: u64,
    /// Collisions of a moving disk with a stopped one.
    pub collisions_stopped: u64,
    /// Collisions with the floor.
    pub collisions_floor: u64,
    /// Collisions with a side wall (or the ceiling).
    pub collisions_wall: u64,
    /// Collisions (of any kind) of a disk lifted earlier in the settle.
    pub collisions_lifted: u64,
    /// Disks stopped (by any criterion) while faster than the speed threshold.
    pub stopped_moving: u64,
    /// Stops refused for want of support (`stop_support = contacts`).
    pub stops_refused: u64,
    /// Collisions less than [`ZERO_TIME`] of simulated time after the previous collision (of
    /// any disks): mostly pairs resting in contact.
    pub collisions_zero_time: u64,
    /// Collisions in the last 10 % of the settle's simulated time so far, to within one bucket
    /// of [`CollisionTimes`] (at most 0.2 % of that time).
    pub collisions_late: u64,
    /// Lifting procedures begun, by the partner the disk kept hitting: a moving disk, a
    /// stopped disk, the floor, a side wall (or the ceiling).
    pub lifts_off: [u64; 4],
}

/// A collision "at zero time" follows the previous one by less than this (simulated time).
pub const ZERO_TIME: f64 = 1e-12;

/// Buckets of [`CollisionTimes`].
const TIME_BUCKETS: usize = 1024;

/// The collision times of a settle, counted in [`TIME_BUCKETS`] buckets of equal width from
/// time 0; when a collision falls beyond the last bucket the width doubles (pairs of buckets
/// merge), so the buckets always span between the settle's duration and twice it and a
/// bucket is at most 2/[`TIME_BUCKETS`] of that duration.
#[derive(Debug, Clone)]
struct CollisionTimes {
    /// Buckets per unit of simulated time.
    per_time: f64,
    counts: Vec<u64>,
}

impl CollisionTimes {
    fn new() -> Self {
        Self {
            per_time: TIME_BUCKETS as f64,
            counts: vec![0; TIME_BUCKETS],
        }
    }

    #[inline]
    fn add(&mut self, t: f64) {
        let mut k = (t * self.per_time) as usize;
        while k >= TIME_BUCKETS {
            for m in 0..TIME_BUCKETS / 2 {
                self.counts[m] = self.counts[2 * m] + self.counts[2 * m + 1];
            }
            self.counts[TIME_BUCKETS / 2..].fill(0);
            self.per_time *= 0.5;
            k = (t * self.per_time) as usize;
        }
        self.counts[k] += 1;
    }

    /// Collisions at times from `t` on, the whole bucket holding `t` included.
    fn from(&self, t: f64) -> u64 {
        let k = ((t * self.per_time) as usize).min(TIME_BUCKETS);
        self.counts[k..].iter().sum()
    }
}

/// The event-driven engine (see the module doc). Its scratch lives here; the caller keeps only
/// positions between settles.
#[derive(Debug, Clone)]
pub struct Engine {
    cfg: EngineConfig,
    rules: StoppingRules,
    radius: f64,
    mass: f64,
    disks: Vec<Disk>,
    pred: Vec<Prediction>,
    queue: EventQueue,
    nx: usize,
    ny: usize,
    cw: f64,
    ch: f64,
    /// The disks of each cell, cell after cell (row by row), most recently entered first;
    /// cell `c` holds `members[cell_start[c]..cell_start[c + 1]]`.
    members: Vec<u32>,
    cell_start: Vec<u32>,
    hist: Vec<Record>,
    hist_len: Vec<u32>,
    hist_head: Vec<u32>,
    now: f64,
    moving: usize,
    counters: Counters,
    max_overlap: f64,
    /// Whether each disk has been lifted in this settle (for [`Counters::collisions_lifted`]).
    lifted: Vec<bool>,
    /// Time of the latest collision (for [`Counters::collisions_zero_time`]).
    last_collision: f64,
    /// For [`Counters::collisions_late`].
    times: CollisionTimes,
}

impl Engine {
    /// An engine with disks at `positions` (non-overlapping, inside the box), velocities
    /// `velocities` and spins `spins`, at time 0.
    pub fn new(
        cfg: EngineConfig,
        positions: &[[f64; 2]],
        velocities: &[[f64; 2]],
        spins: &[f64],
    ) -> Self {
        let n = positions.len();
        assert!(velocities.len() == n && spins.len() == n);
        let d = cfg.diameter;
        let nx = ((cfg.width / d).floor() as usize).max(1);
        let top = cfg.ceiling.unwrap_or(cfg.grid_height).max(d);
        let ny = ((top / d).floor() as usize).max(1);
        let rules = cfg.stopping.unwrap_or_default();
        let history = rules.history.max(1);
        let mut e = Self {
            radius: 0.5 * d,
            mass: 1.0,
            disks: Vec::with_capacity(n),
            pred: vec![
                Prediction {
                    time: f64::INFINITY,
                    partner: Partner::Nothing,
                    partner_count: 0,
                };
                n
            ],
            queue: EventQueue::new(n),
            nx,
            ny,
            cw: cfg.width / nx as f64,
            ch: top / ny as f64,
            members: vec![NONE; n],
            cell_start: vec![0; nx * ny + 1],
            hist: vec![Record::default(); n * history],
            hist_len: vec![0; n],
            hist_head: vec![0; n],
            now: 0.0,
            moving: n,
            counters: Counters::default(),
            max_overlap: 0.0,
            lifted: vec![false; n],
            last_collision: f64::NEG_INFINITY,
            times: CollisionTimes::new(),
            rules: StoppingRules { history, ..rules },
            cfg,
        };
        for k in 0..n {
            let [x, y] = positions[k];
            let cell = e.cell_of(x, y);
            e.disks.push(Disk {
                x,
                y,
                vx: velocities[k][0],
                vy: velocities[k][1],
                spin: spins[k],
                t: 0.0,
                stopped: false,
                cell,
                count: 0,
            });
        }
        e.build_cells();
        for k in 0..n {
            e.predict(k as u32);
        }
        e
    }

    /// Current time.
    pub fn now(&self) -> f64 {
        self.now
    }

    /// Counters so far.
    pub fn counters(&self) -> Counters {
        Counters {
            collisions_late: self.times.from(0.9 * self.now),
            ..self.counters
        }
    }

    /// Number of disks still moving.
    pub fn moving(&self) -> usize {
        self.moving
    }

    /// Largest overlap (d − distance, or radius − wall gap), in diameters, seen at any
    /// collision so far.
    pub fn max_overlap(&self) -> f64 {
        self.max_overlap
    }

    /// Position, velocity and spin of disk `k` at the current time.
    pub fn state(&self, k: usize) -> ([f64; 2], [f64; 2], f64) {
        let (x, y, vx, vy) = self.at(k, self.now);
        ([x, y], [vx, vy], self.disks[k].spin)
    }

    /// All positions at the current time.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        (0..self.disks.len())
            .map(|k| {
                let (x, y, _, _) = self.at(k, self.now);
                [x, y]
            })
            .collect()
    }

    /// Whether disk `k` is stopped.
    pub fn is_stopped(&self, k: usize) -> bool {
        self.disks[k].stopped
    }

    /// Kinetic energy (translational + rotational) of all disks at the current time.
    pub fn kinetic_energy(&self) -> f64 {
        let inertia = self.cfg.material.q * self.mass * self.radius * self.radius;
        (0..self.disks.len())
            .map(|k| {
                let (_, _, vx, vy) = self.at(k, self.now);
                let s = self.disks[k].spin;
                0.5 * self.mass * (vx * vx + vy * vy) + 0.5 * inertia * s * s
            })
            .sum()
    }

    /// The time and partner of disk `k`'s current prediction.
    pub fn prediction(&self, k: usize) -> (f64, Partner) {
        (self.pred[k].time, self.pred[k].partner)
    }

    /// Freezes disk `k` now, as if it had stopped (no stop cause counted); its moving
    /// neighbours are re-predicted. For tests and for setting up obstacles.
    pub fn freeze(&mut self, k: usize) {
        if self.disks[k].stopped {
            return;
        }
        self.advance(k);
        let d = &mut self.disks[k];
        d.vx = 0.0;
        d.vy = 0.0;
        d.spin = 0.0;
        d.stopped = true;
        d.count += 1;
        self.queue.remove(k as u32);
        self.moving -= 1;
        let mut around = Vec::new();
        self.for_neighbours(self.disks[k].cell, 1, |j| {
            if !self.disks[j as usize].stopped {
                around.push(j);
            }
        });
        for j in around {
            self.predict(j);
        }
    }

    /// Runs events until every disk is stopped (needs stopping rules) and returns the counters.
    pub fn settle(&mut self) -> Counters {
        debug_assert!(self.cfg.stopping.is_some());
        while self.step().is_some() {}
        self.counters()
    }

    /// Processes the next event; `None` when no disk has an event left.
    pub fn step(&mut self) -> Option<Event> {
        let (time, i) = self.queue.top()?;
        if !time.is_finite() {
            return None;
        }
        self.now = time;
        self.counters.events += 1;
        let p = self.pred[i as usize];
        let mut ev = Event {
            time,
            disk: i,
            partner: p.partner,
            stale: false,
        };
        match p.partner {
            Partner::Disk(j) => {
                if self.disks[j as usize].count != p.partner_count {
                    self.counters.stale += 1;
                    ev.stale = true;
                    self.predict(i);
                } else {
                    self.collide_pair(i, j);
                }
            }
            Partner::LeftWall | Partner::RightWall | Partner::Floor | Partner::Ceiling => {
                self.collide_fixed(i, p.partner);
            }
            Partner::CellLeft | Partner::CellRight | Partner::CellDown | Partner::CellUp => {
                self.counters.crossings += 1;
                self.cross(i, p.partner);
            }
            Partner::Nothing => {
                self.queue.remove(i);
            }
        }
        if self.cfg.stopping.is_some()
            && self.counters.collisions >= self.rules.max_collisions
            && self.moving > 0
        {
            for k in 0..self.disks.len() {
                if !self.disks[k].stopped {
                    self.stop(k as u32, StopCause::Cap, false);
                }
            }
        }
        Some(ev)
    }

    // ----- state and cells -----

    #[inline]
    fn at(&self, k: usize, t: f64) -> (f64, f64, f64, f64) {
        let d = &self.disks[k];
        if d.stopped {
            return (d.x, d.y, 0.0, 0.0);
        }
        let dt = t - d.t;
        let g = self.cfg.gravity;
        (
            d.x + d.vx * dt,
            d.y + (d.vy - 0.5 * g * dt) * dt,
            d.vx,
            d.vy - g * dt,
        )
    }

    #[inline]
    fn advance(&mut self, k: usize) {
        if self.disks[k].stopped {
            return;
        }
        let (x, y, vx, vy) = self.at(k, self.now);
        let d = &mut self.disks[k];
        d.x = x;
        d.y = y;
        d.vx = vx;
        d.vy = vy;
        d.t = self.now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uniform::below;

    /// Random moves between cells against a model of per-cell lists (enter at the front,
    /// leave keeping the order of the rest — what the engine's neighbour scans rely on for
    /// their order): every cell's run and every 3×3 and 5×5 scan agree with the model.
    #[test]
    fn cell_moves_keep_the_order_of_per_cell_lists() {
        let mut rng = proto::seed::realization_rng(13, 0, 0);
        let n = 80;
        let d = 0.05;
        let positions: Vec<[f64; 2]> = (0..n)
            .map(|_| {
                let x = 0.01 + 0.98 * crate::uniform::half_open01(&mut rng);
                let y = 0.01 + 0.48 * crate::uniform::half_open01(&mut rng);
                [x, y]
            })
            .collect();
        let cfg = EngineConfig {
            diameter: d,
            width: 1.0,
            gravity: 1.0,
            ceiling: None,
            grid_height: 0.5,
            material: Material {
                eps0: 0.9,
                mu: 0.2,
                beta0: 0.5,
                v0: 0.02,
                q: 0.5,
                powers: super::collision::Powers::Portable,
            },
            stopping: None,
        };
        let mut e = Engine::new(cfg, &positions, &vec![[0.0; 2]; n], &vec![0.0; n]);
        let cells = e.nx * e.ny;
        let mut model: Vec<Vec<u32>> = vec![Vec::new(); cells];
        for k in 0..n {
            model[e.disks[k].cell as usize].insert(0, k as u32);
        }
        for step in 0..5000 {
            let k = below(&mut rng, n as u64) as u32;
            let from = e.disks[k as usize].cell as usize;
            // Mostly near moves (as crossings and lifts make), sometimes anywhere.
            let to = if below(&mut rng, 4) == 0 {
                below(&mut rng, cells as u64) as usize
            } else {
                let steps = [from.saturating_sub(1), from, (from + 1).min(cells - 1)];
                steps[below(&mut rng, 3) as usize]
            };
            e.disks[k as usize].cell = to as u32;
            e.relink(k, from, to);
            let p = model[from].iter().position(|&m| m == k).unwrap();
            model[from].remove(p);
            model[to].insert(0, k);
            for (c, want) in model.iter().enumerate() {
                let run = &e.members[e.cell_start[c] as usize..e.cell_start[c + 1] as usize];
                assert_eq!(run, &want[..], "step {step}, cell {c}");
            }
            let centre = below(&mut rng, cells as u64) as u32;
            for reach in [1, 2] {
                let mut got = Vec::new();
                e.for_neighbours(centre, reach, |j| got.push(j));
                let (cx, cy) = (centre as usize % e.nx, centre as usize / e.nx);
                let mut want = Vec::new();
                for yy in cy.saturating_sub(reach)..=(cy + reach).min(e.ny - 1) {
                    for xx in cx.saturating_sub(reach)..=(cx + reach).min(e.nx - 1) {
                        want.extend_from_slice(&model[yy * e.nx + xx]);
                    }
                }
                assert_eq!(got, want, "step {step}, scan around {centre}");
            }
        }
    }

    /// The late count of the collision-time buckets against an exact count, for settles of
    /// several lengths (the buckets double several times for the longest).
    #[test]
    fn collision_times_count_the_late_ones_to_within_a_bucket() {
        for (n, span) in [(10_000u32, 0.3), (50_000, 1.7), (20_000, 40.0)] {
            let mut times = CollisionTimes::new();
            let mut exact = Vec::new();
            let mut rng = proto::seed::realization_rng(3, 4, u64::from(n));
            let mut t = 0.0;
            for _ in 0..n {
                // increasing times, denser towards the end
                t += span / f64::from(n) * 2.0 * crate::uniform::half_open01(&mut rng);
                times.add(t);
                exact.push(t);
            }
            let late = exact.iter().filter(|&&x| x >= 0.9 * t).count() as u64;
            let got = times.from(0.9 * t);
            // at most the collisions of one bucket (≤ 2/1024 of the span) more
            let bucket = exact
                .iter()
                .filter(|&&x| x >= 0.9 * t - 2.0 * t / 1024.0)
                .count() as u64;
            assert!(
                got >= late && got <= bucket,
                "n {n}: {got} against {late}..{bucket}"
            );
            assert_eq!(times.from(0.0), u64::from(n));
        }
    }
}
