//! The tapping model on the seam: a replica is one realization, its steps are taps, and its
//! output is one value per tap index of every per-tap observable, streamed as each tap ends,
//! plus a snapshot of the disk centres every `snapshot_every` taps.
//!
//! Record 0 is the initial packing (RSA at ρ₀, one settle, one tap at the first intensity);
//! record k ≥ 1 is the packing after the k-th tap that follows it. With a switch ξ1 → ξ2 at
//! tap t_w, taps 1..=t_w use ξ1 and taps after t_w use ξ2.
//!
//! Quantisation (exact integer sums across replicas): counts (collisions, disks stopped by each
//! criterion, lifts, contacts) travel as integers; real values (density, height) as
//! round(value / 2^−40), i.e. to 9·10^−13, far below any statistical error of a tap ensemble.

use super::{Replica, TapParameters, TapRecord, validate_xi};
use crate::models::contract::{Footprint, Model, ModelError, Observable, Progress, SampleSink};
use crate::structure::{Disk, contacts};
use proto::LogBins;
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};

/// Fixed-point quantum of real-valued per-tap observables.
pub const REAL_QUANTUM: f64 = 1.0 / (1u64 << 40) as f64;

/// Largest coordination number counted in its own connectivity class; disks with more
/// contacts are counted in the last class (hard disks of one size have at most 6).
pub const MAX_CONTACTS: usize = 6;

/// A change of the tap intensity at tap `at_tap` (thesis ch. 6): ξ1 for taps 1..=`at_tap`,
/// `xi_to` afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct XiSwitch {
    /// ξ after the switch (a fraction, ≥ 0).
    pub xi_to: f64,
    /// Tap t_w after which ξ changes (≥ 1).
    pub at_tap: u64,
}

/// Parameters of a tapping point. `Default` is the thesis's type A disks at ξ = 3 %, 500 taps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TappingParams {
    /// The disks, their collision law and the stopping criteria. Default: type A, N = 1000.
    pub disks: TapParameters,
    /// Tap intensity ξ as a fraction of the height (0.03 for 3 %), ≥ 0. Default 0.03.
    pub xi: f64,
    /// Optional intensity switch. Default none.
    pub switch: Option<XiSwitch>,
    /// Taps after the initial packing (≥ 1). Default 500.
    pub taps: u64,
    /// Store the disk centres every this many taps (0: never; record 0 and the last tap are
    /// always stored when > 0). Default 0.
    pub snapshot_every: u64,
    /// Contact cutoff d_c/d of the coordination number (≥ 1). Default 1.04.
    pub contact_cutoff: f64,
    /// Also emit the diagnostic observables ([`DIAGNOSTICS`]: stopped while moving,
    /// unsupported, collisions by kind). They do not change the trajectory, so they are not
    /// part of the seed key. Default false. Must stay the last field but one (see
    /// [`Tapping`]'s `key_bytes`).
    #[serde(default)]
    pub diagnostics: bool,
    /// Which parameters the seed key holds ([`TapStream`]). Default `v2`; a plan written
    /// before versions existed reads as `v1`. Must stay the last field.
    #[serde(default = "TapStream::before_versions")]
    pub stream: TapStream,
}

/// The version of a tapping point's seed key, hence of its realizations' random streams.
/// Serialised as `v1`, `v2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TapStream {
    /// The key holds what observes the run as well: `snapshot_every` and `contact_cutoff`,
    /// so that adding snapshots gave another trajectory. Every plan before `v2`.
    V1,
    /// Observation is outside the key: the same seed gives the same replicas with or without
    /// snapshots, diagnostics, checkpoints, and whatever the coordination cutoff.
    #[default]
    V2,
}

impl TapStream {
    /// The version of a plan written before versions existed.
    pub fn before_versions() -> Self {
        TapStream::V1
    }
}

/// The diagnostic observables, emitted after the connectivity fractions when
/// [`TappingParams::diagnostics`] is set.
pub const DIAGNOSTICS: [&str; 10] = [
    // disks stopped (by any criterion) while faster than the speed threshold
    "stopped_moving",
    // disks with fewer than two supporting contacts (see `packing::unsupported`)
    "unsupported",
    // collisions of two moving disks
    "collisions_moving",
    // collisions of a moving disk with a stopped one
    "collisions_stopped",
    // collisions with the floor
    "collisions_floor",
    // collisions with a side wall
    "collisions_wall",
    // collisions of disks lifted earlier in the settle
    "collisions_lifted",
    // stops refused for want of support (rule stop_support = contacts)
    "stops_refused",
    // collisions less than engine::ZERO_TIME after the previous one (pairs resting in contact)
    "collisions_zero_time",
    // collisions in the last 10 % of the settle's simulated time
    "collisions_late",
];

impl Default for TappingParams {
    fn default() -> Self {
        Self {
            disks: TapParameters::type_a(),
            xi: 0.03,
            switch: None,
            taps: 500,
            snapshot_every: 0,
            contact_cutoff: 1.04,
            diagnostics: false,
            stream: TapStream::default(),
        }
    }
}

impl TappingParams {
    /// The intensity of tap `k` (k ≥ 1; record 0's tap uses ξ1).
    pub fn xi_at(&self, k: u64) -> f64 {
        match self.switch {
            Some(s) if k > s.at_tap => s.xi_to,
            _ => self.xi,
        }
    }

    /// Whether record `k` carries a snapshot.
    pub fn snapshot_at(&self, k: u64) -> bool {
        self.snapshot_every > 0 && (k.is_multiple_of(self.snapshot_every) || k == self.taps)
    }
}

/// The per-tap observables, in index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TapObservable {
    /// Bulk packing density (see `packing::bulk_density`).
    Density,
    /// The thesis's density: the area of all disks over width × height.
    GlobalDensity,
    /// Mean height of the free surface.
    Height,
    /// Mean coordination number ⟨N_c⟩ at the contact cutoff (disk–disk contacts).
    Coordination,
    /// Collisions of the tap's settle.
    Collisions,
    /// Disks stopped by the speed criterion.
    StoppedBySpeed,
    /// Disks stopped by the collision-rate criterion.
    StoppedByRate,
    /// Disks stopped because lifting failed.
    StoppedByLift,
    /// Disks stopped by the collision cap.
    StoppedByCap,
    /// Lifts performed.
    Lifted,
}

impl TapObservable {
    /// Every scalar per-tap observable, in index order; the connectivity fractions N_c^(p),
    /// p = 0..=[`MAX_CONTACTS`], follow them.
    pub const ALL: [TapObservable; 10] = [
        TapObservable::Density,
        TapObservable::GlobalDensity,
        TapObservable::Height,
        TapObservable::Coordination,
        TapObservable::Collisions,
        TapObservable::StoppedBySpeed,
        TapObservable::StoppedByRate,
        TapObservable::StoppedByLift,
        TapObservable::StoppedByCap,
        TapObservable::Lifted,
    ];

    /// Its unit (see [`Observable::unit`]): lengths in box widths W (= 1).
    pub fn unit(self) -> &'static str {
        match self {
            TapObservable::Density | TapObservable::GlobalDensity => "1",
            TapObservable::Height => "W",
            TapObservable::Coordination => "contacts per disk",
            TapObservable::Collisions => "collisions",
            TapObservable::Lifted => "lifts",
            _ => "disks",
        }
    }

    /// What it is (see [`Observable::long_name`]).
    pub fn long_name(self) -> &'static str {
        match self {
            TapObservable::Density => "bulk packing density (Voronoi cells away from walls)",
            TapObservable::GlobalDensity => "packing density N pi d^2/4 / (W h)",
            TapObservable::Height => "mean height h of the free surface",
            TapObservable::Coordination => "mean coordination number <N_c>",
            TapObservable::Collisions => "collisions of the tap's settle",
            TapObservable::StoppedBySpeed => "disks stopped by the speed criterion",
            TapObservable::StoppedByRate => "disks stopped by the collision-rate criterion",
            TapObservable::StoppedByLift => "disks stopped because lifting failed",
            TapObservable::StoppedByCap => "disks stopped by the collision cap",
            TapObservable::Lifted => "lifts performed in the settle",
        }
    }

    /// Channel name.
    pub fn name(self) -> &'static str {
        match self {
            TapObservable::Density => "density",
            TapObservable::GlobalDensity => "global_density",
            TapObservable::Height => "height",
            TapObservable::Coordination => "coordination",
            TapObservable::Collisions => "collisions",
            TapObservable::StoppedBySpeed => "stopped_by_speed",
            TapObservable::StoppedByRate => "stopped_by_rate",
            TapObservable::StoppedByLift => "stopped_by_lift",
            TapObservable::StoppedByCap => "stopped_by_cap",
            TapObservable::Lifted => "lifted",
        }
    }
}

/// Names of the connectivity fractions N_c^(p).
const CONNECTIVITY: [&str; MAX_CONTACTS + 1] = [
    "connectivity_0",
    "connectivity_1",
    "connectivity_2",
    "connectivity_3",
    "connectivity_4",
    "connectivity_5",
    "connectivity_6",
];

/// A packing snapshot as stored in the run file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(title = "granular tapping snapshot")]
pub struct Snapshot {
    /// Record index (0: the initial packing).
    pub tap: u64,
    /// Disk diameter.
    pub diameter: f64,
    /// Box width.
    pub width: f64,
    /// Disk centres.
    pub centres: Vec<[f64; 2]>,
}

/// A replica between taps: the packing, the random stream, and the next record to produce.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TappingState {
    replica: Option<Replica>,
    rng: ChaCha20Rng,
    next: u64,
}

impl TappingState {
    /// The packing so far (`None` before the initial packing).
    pub fn replica(&self) -> Option<&Replica> {
        self.replica.as_ref()
    }

    /// Records produced so far.
    pub fn records(&self) -> u64 {
        self.next
    }
}

/// The tapping model.
pub struct Tapping;

/// Quanta of a real observable; a value that is not defined (NaN: the bulk window of a packing
/// of very few disks holds no disk) is [`proto::wire::ABSENT`], so it is left out of the
/// ensemble rather than counted as 0.
fn quantise(x: f64) -> i64 {
    if x.is_finite() {
        (x / REAL_QUANTUM).round() as i64
    } else {
        proto::wire::ABSENT
    }
}

fn emit(
    p: &TappingParams,
    k: u64,
    record: &TapRecord,
    replica: &Replica,
    sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    let centres = replica.disks();
    let d = replica.diameter();
    let disks: Vec<Disk> = centres
        .iter()
        .map(|c| Disk {
            x: c[0],
            y: c[1],
            d,
        })
        .collect();
    let counts = contacts::count_contacts(&disks, &[p.contact_cutoff]).remove(0);
    let total: u64 = counts.iter().map(|&c| u64::from(c)).sum();
    let mut classes = [0i64; MAX_CONTACTS + 1];
    for &c in &counts {
        classes[(c as usize).min(MAX_CONTACTS)] += 1;
    }
    let bin =
        u32::try_from(k).map_err(|_| ModelError::InvalidParameters("too many taps".into()))?;
    for (i, o) in TapObservable::ALL.iter().enumerate() {
        let v = match o {
            TapObservable::Density => quantise(record.density),
            TapObservable::GlobalDensity => quantise(record.global_density),
            TapObservable::Height => quantise(record.height),
            TapObservable::Coordination => total as i64,
            TapObservable::Collisions => record.counters.collisions as i64,
            TapObservable::StoppedBySpeed => record.counters.stopped_by_speed as i64,
            TapObservable::StoppedByRate => record.counters.stopped_by_rate as i64,
            TapObservable::StoppedByLift => record.counters.stopped_by_lift as i64,
            TapObservable::StoppedByCap => record.counters.stopped_by_cap as i64,
            TapObservable::Lifted => record.counters.lifts as i64,
        };
        sink.samples(i as u32, bin, &[v]);
    }
    let first = TapObservable::ALL.len() as u32;
    for (c, &n) in classes.iter().enumerate() {
        sink.samples(first + c as u32, bin, &[n]);
    }
    if p.diagnostics {
        let unsupported = super::packing::unsupported(centres, d, super::WIDTH, p.contact_cutoff);
        let values = [
            record.counters.stopped_moving,
            unsupported as u64,
            record.counters.collisions_moving,
            record.counters.collisions_stopped,
            record.counters.collisions_floor,
            record.counters.collisions_wall,
            record.counters.collisions_lifted,
            record.counters.stops_refused,
            record.counters.collisions_zero_time,
            record.counters.collisions_late,
        ];
        let first = first + CONNECTIVITY.len() as u32;
        for (c, &v) in values.iter().enumerate() {
            sink.samples(first + c as u32, bin, &[v as i64]);
        }
    }
    if p.snapshot_at(k) {
        let snapshot = Snapshot {
            tap: k,
            diameter: d,
            width: super::WIDTH,
            centres: centres.to_vec(),
        };
        let bytes = postcard::to_allocvec(&snapshot)
            .map_err(|e| ModelError::Failed(format!("snapshot: {e}")))?;
        sink.blob(k, &bytes);
    }
    Ok(())
}

impl Model for Tapping {
    const NAME: &'static str = "tapping";
    type Params = TappingParams;
    type State = TappingState;

    const STEP_RECORDS: bool = true;

    /// Every 20 taps: a few seconds of a thesis-sized replica (N = 1000), a ~16 KB state
    /// (the centres and the random stream); a killed replica loses at most that.
    const CHECKPOINT_EVERY: u64 = 20;

    fn blob_json(bytes: &[u8]) -> Result<serde_json::Value, ModelError> {
        let s: Snapshot = postcard::from_bytes(bytes)
            .map_err(|e| ModelError::Failed(format!("snapshot: {e}")))?;
        serde_json::to_value(&s).map_err(|e| ModelError::Failed(format!("snapshot: {e}")))
    }

    fn blob_schema() -> Option<schemars::Schema> {
        Some(schemars::schema_for!(Snapshot))
    }

    fn validate(p: &TappingParams, _bins: Option<&LogBins>) -> Result<(), String> {
        p.disks.validate().map_err(|e| e.to_string())?;
        validate_xi(p.xi).map_err(|e| e.to_string())?;
        if let Some(s) = p.switch {
            validate_xi(s.xi_to).map_err(|e| format!("switch: {e}"))?;
            if s.at_tap == 0 || s.at_tap >= p.taps {
                return Err(format!(
                    "switch at tap {} must lie in 1..{} (the taps of the run)",
                    s.at_tap, p.taps
                ));
            }
        }
        if p.taps == 0 || p.taps >= u64::from(u32::MAX) {
            return Err(format!("taps = {} is outside 1..2^32 − 1", p.taps));
        }
        if !(p.contact_cutoff >= 1.0 && p.contact_cutoff <= 2.0) {
            return Err(format!(
                "contact cutoff {} (in diameters) is outside [1, 2]",
                p.contact_cutoff
            ));
        }
        Ok(())
    }

    /// A replica holds its disks with their event queue, cell grid and contact lists
    /// (measured: 820 bytes per disk between 2·10⁴ and 6·10⁴ disks; estimated at 1 KiB), and
    /// one value per tap of each observable (estimated at 64 bytes).
    fn footprint(p: &TappingParams, _bins: Option<&LogBins>) -> Footprint {
        let observables = (TapObservable::ALL.len()
            + CONNECTIVITY.len()
            + if p.diagnostics { DIAGNOSTICS.len() } else { 0 }) as u64;
        let bins = p.taps.saturating_add(1).saturating_mul(observables);
        let disks = p.disks.disks as u64;
        Footprint {
            realization_bytes: disks
                .saturating_mul(1024)
                .saturating_add(bins.saturating_mul(64)),
            bins,
            size: format!("{disks} disks (1 KiB each)"),
        }
    }

    fn observables(p: &TappingParams, _bins: Option<&LogBins>) -> Vec<Observable> {
        let axis: Vec<f64> = (0..=p.taps).map(|k| k as f64).collect();
        let n = p.disks.disks.max(1) as f64;
        let mut v: Vec<Observable> = TapObservable::ALL
            .iter()
            .map(|o| Observable {
                name: o.name(),
                axis_name: "tap",
                axis: axis.clone(),
                quantum: match o {
                    TapObservable::Density
                    | TapObservable::GlobalDensity
                    | TapObservable::Height => REAL_QUANTUM,
                    // Σ_i N_c(i) over the disks: ⟨N_c⟩ = sum / N
                    TapObservable::Coordination => 1.0 / n,
                    _ => 1.0,
                },
                offset: 0.0,
                relaxes: matches!(o, TapObservable::Density | TapObservable::GlobalDensity),
                unit: o.unit(),
                long_name: o.long_name(),
                edges: Vec::new(),
            })
            .collect();
        v.extend(CONNECTIVITY.iter().map(|name| Observable {
            name,
            axis_name: "tap",
            axis: axis.clone(),
            quantum: 1.0 / n,
            offset: 0.0,
            relaxes: false,
            unit: "1",
            long_name: "fraction of disks with this many contacts (the last class: or more)",
            edges: Vec::new(),
        }));
        if p.diagnostics {
            v.extend(DIAGNOSTICS.iter().map(|name| Observable {
                name,
                axis_name: "tap",
                axis: axis.clone(),
                quantum: 1.0,
                offset: 0.0,
                relaxes: false,
                unit: if name.starts_with("collisions") {
                    "collisions"
                } else {
                    "disks"
                },
                long_name: "diagnostic counter of the tap's settle (docs/tapping.md)",
                edges: Vec::new(),
            }));
        }
        v
    }

    /// The seed key's bytes leave out what points written before a field existed did not
    /// have: the rules when they are the engine's ([`TapParameters::rules`], the last field of
    /// the disk parameters but one, which come first), the powers, the diagnostics flag and the
    /// stream version (which do not change the trajectory, or say how the key is made). A `v1`
    /// key then holds every other field; a `v2` key leaves out `snapshot_every` and
    /// `contact_cutoff` too (observation) and ends with its version's byte. Non-default rules
    /// are appended after those bytes, so the key stays injective (a postcard encoding is never
    /// a prefix of another of its type).
    fn with_snapshots(p: &TappingParams, every: u64) -> Result<TappingParams, String> {
        match p.stream {
            TapStream::V2 => Ok(TappingParams {
                snapshot_every: every,
                ..p.clone()
            }),
            TapStream::V1 => Err(
                "the run's tapping stream is v1, whose seed holds --snapshot-every: a replay \
                 with other snapshots would be another replica (runs of stream v2, the default \
                 since it existed, can add them)"
                    .into(),
            ),
        }
    }

    fn key_bytes(p: &TappingParams) -> Vec<u8> {
        fn enc<T: Serialize>(v: &T) -> Vec<u8> {
            postcard::to_allocvec(v).expect("parameters always serialise")
        }
        let all = enc(p);
        let disks = enc(&p.disks);
        let rules = enc(&p.disks.rules);
        let powers = enc(&p.disks.powers);
        let tail = enc(&p.diagnostics).len() + enc(&p.stream).len();
        // the disk parameters without their last two fields, the rules and the powers
        let mut key = disks[..disks.len() - rules.len() - powers.len()].to_vec();
        match p.stream {
            TapStream::V1 => key.extend_from_slice(&all[disks.len()..all.len() - tail]),
            TapStream::V2 => {
                key.extend(enc(&p.xi));
                key.extend(enc(&p.switch));
                key.extend(enc(&p.taps));
                key.extend(enc(&p.stream));
            }
        }
        if p.disks.rules != super::rules::TapRules::default() {
            key.extend_from_slice(&p.disks.rules.key_bytes());
        }
        key
    }

    fn start(
        _p: &TappingParams,
        _bins: Option<&LogBins>,
        rng: ChaCha20Rng,
    ) -> Result<TappingState, ModelError> {
        Ok(TappingState {
            replica: None,
            rng,
            next: 0,
        })
    }

    fn advance(
        p: &TappingParams,
        _bins: Option<&LogBins>,
        state: &mut TappingState,
        budget: u64,
        sink: &mut dyn SampleSink,
    ) -> Result<Progress, ModelError> {
        let fail = |e: super::TapError| ModelError::InvalidParameters(e.to_string());
        let mut left = budget;
        while left > 0 && state.next <= p.taps {
            let k = state.next;
            let record = match &mut state.replica {
                None => {
                    let (replica, record) =
                        Replica::new(&p.disks, p.xi, &mut state.rng).map_err(fail)?;
                    state.replica = Some(replica);
                    record
                }
                Some(replica) => replica
                    .tap(&p.disks, p.xi_at(k), &mut state.rng)
                    .map_err(fail)?,
            };
            let replica = state.replica.as_ref().expect("set above");
            emit(p, k, &record, replica, sink)?;
            state.next += 1;
            left -= 1;
        }
        Ok(if state.next > p.taps {
            Progress::Done
        } else {
            Progress::More
        })
    }
}
