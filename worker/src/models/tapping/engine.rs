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

    fn cell_of(&self, x: f64, y: f64) -> u32 {
        let cx = ((x / self.cw).floor().max(0.0) as usize).min(self.nx - 1);
        let cy = ((y / self.ch).floor().max(0.0) as usize).min(self.ny - 1);
        (cy * self.nx + cx) as u32
    }

    /// Fills the cell lists from the disks' cells, each cell's disks in decreasing index (the
    /// order of entering them one by one in increasing index, most recent first).
    fn build_cells(&mut self) {
        let cells = self.nx * self.ny;
        let mut count = vec![0u32; cells + 1];
        for d in &self.disks {
            count[d.cell as usize + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        self.cell_start.copy_from_slice(&count);
        let mut fill = count;
        for k in (0..self.disks.len()).rev() {
            let c = self.disks[k].cell as usize;
            self.members[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
    }

    /// Moves disk `k` from cell `from` to the front of cell `to` (possibly the same), keeping
    /// the order of every other disk: the members between the two places shift by one and the
    /// cell starts between them move with them — O(distance between the cells).
    fn relink(&mut self, k: u32, from: usize, to: usize) {
        let lo = self.cell_start[from] as usize;
        let hi = self.cell_start[from + 1] as usize;
        let p = lo
            + self.members[lo..hi]
                .iter()
                .position(|&m| m == k)
                .expect("disk in its cell");
        if from < to {
            let front = self.cell_start[to] as usize;
            self.members[p..front].rotate_left(1);
            for c in from + 1..=to {
                self.cell_start[c] -= 1;
            }
        } else {
            let front = self.cell_start[to] as usize;
            self.members[front..=p].rotate_right(1);
            for c in to + 1..=from {
                self.cell_start[c] += 1;
            }
        }
    }

    /// Calls `f` for every disk in the cells within `reach` cells of `cell` (3×3 for reach 1).
    #[inline]
    fn for_neighbours(&self, cell: u32, reach: usize, mut f: impl FnMut(u32)) {
        let cx = cell as usize % self.nx;
        let cy = cell as usize / self.nx;
        let x0 = cx.saturating_sub(reach);
        let x1 = (cx + reach).min(self.nx - 1);
        let y0 = cy.saturating_sub(reach);
        let y1 = (cy + reach).min(self.ny - 1);
        // The cells x0..=x1 of a row are adjacent in `members`: one run per row, visited in
        // the same order as cell by cell.
        for yy in y0..=y1 {
            let row = yy * self.nx;
            let a = self.cell_start[row + x0] as usize;
            let b = self.cell_start[row + x1 + 1] as usize;
            for &k in &self.members[a..b] {
                f(k);
            }
        }
    }

    // ----- prediction -----

    /// Earliest event of disk `i` (moving) from now: returns (dt, partner). With `crossings`
    /// the cell crossings count; `reach` is the neighbourhood (1: 3×3); contacts later than
    /// `horizon` are not searched for.
    ///
    /// The answer is defined by one order of candidates — left wall, right wall, floor,
    /// ceiling, cell crossings, moving partners, stopped partners — each replacing the best so
    /// far only when strictly earlier (a tie goes to the first), the stopped ones searched only
    /// up to the best so far (their quartic solve depends on that horizon). The moving
    /// partners are searched before the fixed candidates, though, and a fixed candidate's time
    /// (a square root and a division) is computed only when a cheap bound cannot show it
    /// strictly later than the best moving one ([`contact::provably_after`]): the winner of
    /// the first two groups is the same — the fixed one when it is earlier than or equal to
    /// the moving one, and a candidate skipped is strictly later than that — and so is the
    /// horizon handed to the stopped partners.
    fn earliest(&self, i: u32, crossings: bool, reach: usize, horizon: f64) -> (f64, Partner) {
        let iu = i as usize;
        let d = &self.disks[iu];
        let (x, y, vx, vy) = (d.x, d.y, d.vx, d.vy);
        debug_assert!(d.t == self.now);
        let r = self.radius;
        let g = self.cfg.gravity;
        let consider = |t: Option<f64>, p: Partner, best: &mut f64, partner: &mut Partner| {
            if let Some(t) = t
                && t < *best
            {
                *best = t;
                *partner = p;
            }
        };
        let sigma = self.cfg.diameter;
        let now = self.now;
        // Moving partners (cheap); the stopped ones are kept for the end.
        let mut best = horizon;
        let mut partner = Partner::Nothing;
        let mut stopped_buf = [0u32; 64];
        let mut n_stopped = 0usize;
        let mut overflow = false;
        self.for_neighbours(d.cell, reach, |j| {
            if j == i {
                return;
            }
            let dj = &self.disks[j as usize];
            if dj.stopped {
                if n_stopped < stopped_buf.len() {
                    stopped_buf[n_stopped] = j;
                    n_stopped += 1;
                } else {
                    overflow = true;
                }
                return;
            }
            let (xj, yj, vxj, vyj) = self.at(j as usize, now);
            let t =
                contact::linear_pair_before([x - xj, y - yj], [vx - vxj, vy - vyj], sigma, best);
            consider(t, Partner::Disk(j), &mut best, &mut partner);
        });
        let moving_best = best;
        // Fixed candidates, in their order, from the horizon; each is skipped when the time to
        // close its gap — at most the approach speed (and g, for a drop) — is provably
        // strictly later than `moving_best`.
        let later = |gap: f64, speed: f64, accel: f64| {
            contact::provably_after(gap, speed.max(0.0), accel, moving_best)
        };
        let mut fixed_best = horizon;
        let mut fixed = Partner::Nothing;
        if !later(x - r, -vx, 0.0) {
            consider(
                contact::wall(x - r, -vx),
                Partner::LeftWall,
                &mut fixed_best,
                &mut fixed,
            );
        }
        let gap = self.cfg.width - r - x;
        if !later(gap, vx, 0.0) {
            consider(
                contact::wall(gap, vx),
                Partner::RightWall,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if !later(y - r, -vy, g) {
            consider(
                contact::floor(y - r, vy, g),
                Partner::Floor,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if let Some(c) = self.cfg.ceiling {
            consider(
                contact::wall(c - r - y, vy),
                Partner::Ceiling,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if crossings {
            let cx = d.cell as usize % self.nx;
            let cy = d.cell as usize / self.nx;
            if vx > 0.0 && cx + 1 < self.nx {
                let gap = (cx + 1) as f64 * self.cw - x;
                if !later(gap, vx, 0.0) {
                    let t = (gap / vx).max(0.0);
                    consider(Some(t), Partner::CellRight, &mut fixed_best, &mut fixed);
                }
            } else if vx < 0.0 && cx > 0 {
                let toward = cx as f64 * self.cw - x;
                // (−toward)/(−vx) is the same quotient, bit for bit.
                if !later(-toward, -vx, 0.0) {
                    let t = (toward / vx).max(0.0);
                    consider(Some(t), Partner::CellLeft, &mut fixed_best, &mut fixed);
                }
            }
            // Whether the disk reaches the row above decides whether the one below counts.
            let mut up = None;
            if cy + 1 < self.ny && vy > 0.0 {
                let gap = ((cy + 1) as f64 * self.ch - y).max(0.0);
                if g == 0.0 {
                    up = Some((gap, None));
                } else {
                    let disc = vy * vy - 2.0 * g * gap;
                    if disc >= 0.0 {
                        up = Some((gap, Some(disc)));
                    }
                }
            }
            if let Some((gap, disc)) = up {
                // The computed time is at least fl(gap / vy) (the computed √disc is at most
                // v_y when v_y² is normal), so the bound for a uniform approach holds for it.
                if !(vy * vy >= f64::MIN_POSITIVE && later(gap, vy, 0.0)) {
                    let t = match disc {
                        None => gap / vy,
                        Some(disc) => 2.0 * gap / (vy + disc.sqrt()),
                    };
                    consider(Some(t), Partner::CellUp, &mut fixed_best, &mut fixed);
                }
            } else if cy > 0 {
                let gap = y - cy as f64 * self.ch;
                if !later(gap, -vy, g) {
                    let t = contact::floor(gap, vy, g);
                    consider(t, Partner::CellDown, &mut fixed_best, &mut fixed);
                }
            }
        }
        if fixed != Partner::Nothing && fixed_best <= best {
            best = fixed_best;
            partner = fixed;
        }
        // Stopped partners, with the horizon found so far.
        let against = |j: u32, best: &mut f64, partner: &mut Partner| {
            let dj = &self.disks[j as usize];
            let t = contact::against_stopped([x - dj.x, y - dj.y], [vx, vy], g, sigma, *best);
            consider(t, Partner::Disk(j), best, partner);
        };
        for &j in &stopped_buf[..n_stopped] {
            against(j, &mut best, &mut partner);
        }
        if overflow {
            // Dense 5×5 scans may exceed the buffer: visit the stopped ones directly.
            let mut rest = Vec::new();
            self.for_neighbours(d.cell, reach, |j| {
                if j != i && self.disks[j as usize].stopped && !stopped_buf.contains(&j) {
                    rest.push(j);
                }
            });
            for j in rest {
                against(j, &mut best, &mut partner);
            }
        }
        (best, partner)
    }

    fn predict(&mut self, i: u32) {
        let iu = i as usize;
        if self.disks[iu].stopped {
            self.queue.remove(i);
            return;
        }
        self.advance(iu);
        let (dt, partner) = self.earliest(i, true, 1, f64::INFINITY);
        let partner_count = match partner {
            Partner::Disk(j) => self.disks[j as usize].count,
            _ => 0,
        };
        let time = self.now + dt;
        self.pred[iu] = Prediction {
            time,
            partner,
            partner_count,
        };
        if partner == Partner::Nothing {
            self.queue.remove(i);
        } else {
            self.queue.set(i, time);
        }
    }

    // ----- events -----

    fn cross(&mut self, i: u32, dir: Partner) {
        let iu = i as usize;
        self.advance(iu);
        let c = self.disks[iu].cell as usize;
        let nc = match dir {
            Partner::CellLeft => c - 1,
            Partner::CellRight => c + 1,
            Partner::CellDown => c - self.nx,
            _ => c + self.nx,
        };
        self.disks[iu].cell = nc as u32;
        self.relink(i, c, nc);
        self.predict(i);
    }

    fn body(&self, k: usize) -> Body {
        let d = &self.disks[k];
        Body {
            v: [d.vx, d.vy],
            omega: d.spin,
            radius: self.radius,
            mass: if d.stopped { f64::INFINITY } else { self.mass },
        }
    }

    fn collide_pair(&mut self, i: u32, j: u32) {
        let (iu, ju) = (i as usize, j as usize);
        self.advance(iu);
        self.advance(ju);
        let dx = self.disks[iu].x - self.disks[ju].x;
        let dy = self.disks[iu].y - self.disks[ju].y;
        let dist = (dx * dx + dy * dy).sqrt();
        // Only an overlap can raise the maximum (which starts at 0): no division otherwise.
        let excess = self.cfg.diameter - dist;
        if excess > 0.0 {
            let overlap = excess / self.cfg.diameter;
            if overlap > self.max_overlap {
                self.max_overlap = overlap;
            }
        }
        let n = [dx / dist, dy / dist];
        let mut b1 = self.body(iu);
        let mut b2 = self.body(ju);
        collision::collide(&self.cfg.material, n, &mut b1, &mut b2);
        self.set_body(iu, &b1);
        self.set_body(ju, &b2);
        self.count_collision();
        if self.disks[ju].stopped {
            self.counters.collisions_stopped += 1;
        } else {
            self.counters.collisions_moving += 1;
        }
        if self.lifted[iu] || self.lifted[ju] {
            self.counters.collisions_lifted += 1;
        }
        self.record(iu, ju as u32);
        self.record(ju, iu as u32);
        self.after_collision(i, Partner::Disk(j));
        if !self.disks[ju].stopped {
            self.after_collision(j, Partner::Disk(i));
        }
        self.predict(i);
        self.predict(j);
    }

    fn collide_fixed(&mut self, i: u32, wall: Partner) {
        let iu = i as usize;
        self.advance(iu);
        let r = self.radius;
        let d = &self.disks[iu];
        let (n, gap) = match wall {
            Partner::LeftWall => ([1.0, 0.0], d.x - r),
            Partner::RightWall => ([-1.0, 0.0], self.cfg.width - r - d.x),
            Partner::Floor => ([0.0, 1.0], d.y - r),
            _ => (
                [0.0, -1.0],
                self.cfg.ceiling.unwrap_or(f64::INFINITY) - r - d.y,
            ),
        };
        let overlap = -gap / self.cfg.diameter;
        if overlap > self.max_overlap {
            self.max_overlap = overlap;
        }
        let mut b1 = self.body(iu);
        let mut b2 = Body {
            v: [0.0, 0.0],
            omega: 0.0,
            radius: r,
            mass: f64::INFINITY,
        };
        collision::collide(&self.cfg.material, n, &mut b1, &mut b2);
        self.set_body(iu, &b1);
        self.count_collision();
        if wall == Partner::Floor {
            self.counters.collisions_floor += 1;
        } else {
            self.counters.collisions_wall += 1;
        }
        if self.lifted[iu] {
            self.counters.collisions_lifted += 1;
        }
        let code = wall.code(self.disks.len());
        self.record(iu, code);
        self.after_collision(i, wall);
        self.predict(i);
    }

    /// Counts a collision at the current time (all, zero-time, and its time).
    #[inline]
    fn count_collision(&mut self) {
        self.counters.collisions += 1;
        if self.now - self.last_collision < ZERO_TIME {
            self.counters.collisions_zero_time += 1;
        }
        self.last_collision = self.now;
        self.times.add(self.now);
    }

    fn set_body(&mut self, k: usize, b: &Body) {
        let d = &mut self.disks[k];
        if d.stopped {
            return;
        }
        d.vx = b.v[0];
        d.vy = b.v[1];
        d.spin = b.omega;
        d.count += 1;
    }

    fn record(&mut self, k: usize, partner: u32) {
        if self.disks[k].stopped || self.cfg.stopping.is_none() {
            return;
        }
        let h = self.rules.history;
        let d = &self.disks[k];
        let slot = k * h + self.hist_head[k] as usize;
        self.hist[slot] = Record {
            time: self.now,
            speed2: d.vx * d.vx + d.vy * d.vy,
            spin: d.spin.abs(),
            partner,
        };
        let next = self.hist_head[k] as usize + 1;
        self.hist_head[k] = if next == h { 0 } else { next as u32 }; // (head + 1) mod h
        if (self.hist_len[k] as usize) < h {
            self.hist_len[k] += 1;
        }
    }

    /// Stopping criteria and lifting for moving disk `k` after a collision with `partner`.
    fn after_collision(&mut self, k: u32, partner: Partner) {
        if self.cfg.stopping.is_none() || self.disks[k as usize].stopped {
            return;
        }
        let ku = k as usize;
        let h = self.rules.history;
        if (self.hist_len[ku] as usize) < h {
            return;
        }
        let rules = self.rules;
        let v_thr = (rules.speed_growth * self.cfg.gravity * self.now).min(rules.speed2_max.sqrt());
        let s2_thr = v_thr * v_thr;
        let spin_thr = rules.spin_factor * v_thr / self.cfg.diameter;
        let recs = &self.hist[ku * h..(ku + 1) * h];
        let too_fast = recs.iter().any(|r| r.speed2 > s2_thr || r.spin > spin_thr);
        // The ring is full: its oldest record is at the write position, the newest before it.
        let head = self.hist_head[ku] as usize;
        let t_first = recs[head].time;
        let t_last = recs[if head == 0 { h - 1 } else { head - 1 }].time; // (head − 1) mod h
        let collisions = self.counters.collisions;
        let rate = collisions > rules.rate_min_collisions
            && (t_last - t_first) * rules.rate_factor < self.now / collisions as f64;
        let may_stop = (!too_fast || rate) && self.may_stop(ku);
        if !too_fast && may_stop {
            self.stop(k, StopCause::Speed, true);
        } else if rate && may_stop {
            self.stop(k, StopCause::Rate, true);
        } else if self.same_partner(ku) && self.may_lift_off(partner) {
            let kind = match partner {
                Partner::Disk(j) if !self.disks[j as usize].stopped => 0,
                Partner::Disk(_) => 1,
                Partner::Floor => 2,
                _ => 3,
            };
            self.counters.lifts_off[kind] += 1;
            match rules.lift_move {
                LiftMove::Engine => self.lift(k, partner),
                LiftMove::Program => self.lift_program(k, partner),
                LiftMove::Stop => self.stop(k, StopCause::Lift, true),
            }
        }
    }

    /// Whether the last `history` collisions of disk `k` (a full ring) were all with one partner.
    fn same_partner(&self, k: usize) -> bool {
        let h = self.rules.history;
        let recs = &self.hist[k * h..(k + 1) * h];
        recs.iter().all(|r| r.partner == recs[0].partner)
    }

    /// Freezes disk `k`; with `refresh`, re-predicts its moving neighbours.
    fn stop(&mut self, k: u32, cause: StopCause, refresh: bool) {
        let ku = k as usize;
        self.advance(ku);
        let v_thr = (self.rules.speed_growth * self.cfg.gravity * self.now)
            .min(self.rules.speed2_max.sqrt());
        let d = &mut self.disks[ku];
        if d.vx * d.vx + d.vy * d.vy > v_thr * v_thr {
            self.counters.stopped_moving += 1;
        }
        d.vx = 0.0;
        d.vy = 0.0;
        d.spin = 0.0;
        d.stopped = true;
        d.count += 1;
        self.queue.remove(k);
        self.moving -= 1;
        match cause {
            StopCause::Speed => self.counters.stopped_by_speed += 1,
            StopCause::Rate => self.counters.stopped_by_rate += 1,
            StopCause::Lift => self.counters.stopped_by_lift += 1,
            StopCause::Cap => self.counters.stopped_by_cap += 1,
        }
        if refresh {
            let mut around = Vec::new();
            self.for_neighbours(self.disks[ku].cell, 1, |j| {
                if !self.disks[j as usize].stopped {
                    around.push(j);
                }
            });
            for j in around {
                self.predict(j);
            }
        }
    }

    /// The lifting procedure (docs/tapping.md#stopping-and-lifting) for disk `k`, which hit
    /// `partner` `history` times in a row without slowing down (see the module doc).
    fn lift(&mut self, k: u32, partner: Partner) {
        let ku = k as usize;
        self.advance(ku);
        let r = self.radius;
        let dia = self.cfg.diameter;
        let (x, y) = (self.disks[ku].x, self.disks[ku].y);
        let u = match partner {
            Partner::Disk(j) => {
                let (xj, yj, _, _) = self.at(j as usize, self.now);
                let (dx, dy) = (x - xj, y - yj);
                let l = (dx * dx + dy * dy).sqrt();
                [dx / l, dy / l]
            }
            Partner::LeftWall => [1.0, 0.0],
            Partner::RightWall => [-1.0, 0.0],
            Partner::Floor => [0.0, 1.0],
            _ => [0.0, -1.0],
        };
        let mut s = self.rules.lift_max * dia;
        let now = self.now;
        self.for_neighbours(self.disks[ku].cell, 2, |m| {
            if m == k || Partner::Disk(m) == partner {
                return;
            }
            let (xm, ym, _, _) = self.at(m as usize, now);
            let w = [x - xm, y - ym];
            let a = w[0] * w[0] + w[1] * w[1] - dia * dia;
            let b = dia - (w[0] * u[0] + w[1] * u[1]);
            if b > 0.0 {
                s = s.min(0.5 * a / b);
            }
        });
        // Walls and floor: their gap after the move must stay ≥ s.
        let fixed = [
            (Partner::LeftWall, x - r, u[0]),
            (Partner::RightWall, self.cfg.width - r - x, -u[0]),
            (Partner::Floor, y - r, u[1]),
        ];
        for (p, gap, along) in fixed {
            if p != partner && along < 1.0 {
                s = s.min(gap / (1.0 - along));
            }
        }
        if let Some(c) = self.cfg.ceiling
            && partner != Partner::Ceiling
            && -u[1] < 1.0
        {
            s = s.min((c - r - y) / (1.0 + u[1]));
        }
        let mut s = s.max(0.0);
        let g = self.cfg.gravity;
        let d = &mut self.disks[ku];
        let rise = s * u[1];
        if rise > 0.0 && g > 0.0 {
            let v2 = d.vx * d.vx + d.vy * d.vy;
            let cost = 2.0 * g * rise;
            if v2 >= cost {
                let f = ((v2 - cost) / v2).sqrt();
                d.vx *= f;
                d.vy *= f;
            } else {
                s = v2 / (2.0 * g * u[1]);
                d.vx = 0.0;
                d.vy = 0.0;
            }
        }
        d.x += s * u[0];
        d.y += s * u[1];
        self.moved(k);
        let partner_id = match partner {
            Partner::Disk(j) => j,
            _ => k,
        };
        self.slow_down(k, partner_id);
    }

    /// Whether the rules let the speed or rate criterion stop moving disk `k` where it is:
    /// always, or (`stop_support = contacts`) only when it touches the floor, or two stopped
    /// disks or side walls within [`SUPPORT_CUTOFF`]·d ([`super::packing::supported`]). A
    /// refused disk keeps moving, and may still be lifted.
    fn may_stop(&mut self, k: usize) -> bool {
        if self.rules.stop_support == StopSupport::Any {
            return true;
        }
        self.advance(k);
        let (x, y) = (self.disks[k].x, self.disks[k].y);
        let dia = self.cfg.diameter;
        let mut below = Vec::new();
        self.for_neighbours(self.disks[k].cell, 2, |j| {
            let dj = &self.disks[j as usize];
            if dj.stopped && j as usize != k {
                below.push([dj.x, dj.y]);
            }
        });
        let supported = super::packing::supported(
            [x, y],
            below.into_iter(),
            dia,
            self.cfg.width,
            SUPPORT_CUTOFF,
            false,
        );
        if !supported {
            self.counters.stops_refused += 1;
        }
        supported
    }

    /// Whether the rules allow lifting a disk off `partner`.
    fn may_lift_off(&self, partner: Partner) -> bool {
        match self.rules.lift_off {
            LiftOff::Any => true,
            LiftOff::Stopped => {
                matches!(partner, Partner::Disk(j) if self.disks[j as usize].stopped)
            }
        }
    }

    /// Bookkeeping after disk `k` was moved by a lift: its event counter, its cell, the lift
    /// counters.
    fn moved(&mut self, k: u32) {
        let ku = k as usize;
        self.disks[ku].count += 1;
        self.counters.lifts += 1;
        self.lifted[ku] = true;
        let from = self.disks[ku].cell as usize;
        self.disks[ku].cell = self.cell_of(self.disks[ku].x, self.disks[ku].y);
        self.relink(k, from, self.disks[ku].cell as usize);
    }

    /// The time scale a lifted disk's next collision must not come within `1/slow_factor` of:
    /// the longer of the mean time between collisions and the next event of any disk but `k`
    /// and `partner_id`; and `k`'s next event within it.
    fn lift_horizon(&self, k: u32, partner_id: u32) -> (f64, f64, Partner) {
        let mean = self.now / self.counters.collisions.max(1) as f64;
        let others = self.queue.earliest_excluding(k, partner_id) - self.now;
        let limit = mean.max(others);
        let (dt, p) = self.earliest(k, false, 2, limit);
        (limit, dt, p)
    }

    /// Slows lifted disk `k` down by factors of `slow_factor` until its next collision is not
    /// imminent; stops it ("lift failure") if it collides at once or that takes more than
    /// `slow_steps_max` slow-downs.
    fn slow_down(&mut self, k: u32, partner_id: u32) {
        let ku = k as usize;
        let (limit, mut dt, mut p) = self.lift_horizon(k, partner_id);
        let factor = self.rules.slow_factor;
        let mut steps = 0;
        while p != Partner::Nothing && dt * factor < limit {
            let d = &mut self.disks[ku];
            if dt == 0.0 || steps >= self.rules.slow_steps_max || (d.vx == 0.0 && d.vy == 0.0) {
                self.stop(k, StopCause::Lift, true);
                return;
            }
            d.vx /= factor;
            d.vy /= factor;
            steps += 1;
            (dt, p) = self.earliest(k, false, 2, limit);
        }
        // Moving neighbours may now meet k earlier than they predicted: k's own prediction
        // (made by the caller) covers every pair involving k.
    }

    /// The largest move `s ≤ max` of disk `ku` along the unit vector `u` that leaves every
    /// disk the move brings closer at least `s` away (the engine's clearance). A move by `s`
    /// brings a disk closer only if its centre lies more than `s/2` ahead along `u`; the
    /// program checks the disks more than `max/2` ahead, which lets a move cut short by one
    /// disk run into another: here the check is repeated with the shorter move until no new
    /// disk comes into it (the set only grows, so this ends), and no move makes an overlap.
    fn clearance(&self, ku: usize, u: [f64; 2], max: f64) -> f64 {
        let dia = self.cfg.diameter;
        let (x, y) = (self.disks[ku].x, self.disks[ku].y);
        let now = self.now;
        let mut s = max.max(0.0);
        loop {
            let mut next = s;
            self.for_neighbours(self.disks[ku].cell, 2, |m| {
                if m as usize == ku {
                    return;
                }
                let (xm, ym, _, _) = self.at(m as usize, now);
                let w = [x - xm, y - ym];
                let ahead = -(w[0] * u[0] + w[1] * u[1]);
                if ahead > 0.5 * s {
                    let a = w[0] * w[0] + w[1] * w[1] - dia * dia;
                    next = next.min(0.5 * a / (dia + ahead));
                }
            });
            let next = next.max(0.0);
            if next >= s {
                return s;
            }
            s = next;
        }
    }

    /// The program's lifting of disk `k`, which hit `partner` `history` times in a row: never
    /// off a side wall (or the ceiling); off the floor a vertical lift by up to d/2; off a disk,
    /// each moving disk of the pair is shoved horizontally away from the other by
    /// `PROGRAM_SHOVE·(d − 0.9|Δx|)` (at most half its gap to the wall on that side), and if
    /// its next collision is still imminent, lifted by up to `PROGRAM_LIFT·d` and slowed
    /// down.
    fn lift_program(&mut self, k: u32, partner: Partner) {
        let dia = self.cfg.diameter;
        match partner {
            Partner::Floor => {
                self.advance(k as usize);
                self.raise(k, PROGRAM_FLOOR_LIFT * dia);
                self.slow_down(k, k);
            }
            Partner::Disk(j) => {
                self.advance(k as usize);
                self.advance(j as usize);
                let (xk, xj) = (self.disks[k as usize].x, self.disks[j as usize].x);
                let (left, right) = if xk <= xj { (k, j) } else { (j, k) };
                let shove = PROGRAM_SHOVE * (dia - PROGRAM_SHOVE_OVERLAP * (xk - xj).abs());
                for (m, other, dir) in [(left, right, -1.0), (right, left, 1.0)] {
                    if !self.disks[m as usize].stopped {
                        self.shove(m, other, dir, shove);
                    }
                }
            }
            _ => {}
        }
    }

    /// The program's sideways shove of disk `m` (direction `dir` = ±1) away from `other`.
    fn shove(&mut self, m: u32, other: u32, dir: f64, max: f64) {
        let mu = m as usize;
        let r = self.radius;
        let x = self.disks[mu].x;
        let wall_gap = if dir < 0.0 {
            x - r
        } else {
            self.cfg.width - r - x
        };
        let s = self.clearance(mu, [dir, 0.0], max.min(0.5 * wall_gap));
        self.disks[mu].x += dir * s;
        self.moved(m);
        let (limit, dt, p) = self.lift_horizon(m, other);
        if p == Partner::Nothing || dt * self.rules.slow_factor >= limit {
            return;
        }
        self.raise(m, PROGRAM_LIFT * self.cfg.diameter);
        self.slow_down(m, other);
    }

    /// The program's vertical lift of disk `k` by up to `max`, checked against the disks above
    /// (and the ceiling) and no higher than the speed pays for; the height is paid from v_y²
    /// if it suffices (v_y becomes the positive root), else from the whole speed (v_y = 0, v_x
    /// the positive root; at rest if the lift took it all).
    fn raise(&mut self, k: u32, max: f64) {
        let ku = k as usize;
        let g = self.cfg.gravity;
        let mut room = match self.cfg.ceiling {
            Some(c) => max.min(0.5 * (c - self.radius - self.disks[ku].y)),
            None => max,
        };
        // no higher than the speed pays for (the clearance is then checked for the move made)
        let (vx, vy) = (self.disks[ku].vx, self.disks[ku].vy);
        if g > 0.0 {
            room = room.min((vx * vx + vy * vy) / (2.0 * g));
        }
        let mut s = self.clearance(ku, [0.0, 1.0], room);
        let cost = 2.0 * g * s;
        let d = &mut self.disks[ku];
        let vy2 = d.vy * d.vy;
        if vy2 >= cost {
            d.vy = (vy2 - cost).sqrt();
        } else {
            let rest = vy2 + d.vx * d.vx - cost;
            d.vy = 0.0;
            if rest >= 0.0 {
                d.vx = rest.sqrt();
            } else {
                // only by rounding: the move is no longer than the speed pays for
                s = (s + rest / (2.0 * g)).max(0.0);
                d.vx = 0.0;
            }
        }
        d.y += s;
        self.moved(k);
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
