//! Stall detection: a worker that owes the run something (it was started, or holds a unit)
//! and has said nothing — no sample, no checkpoint, no request — for longer than the stall
//! limit is *stalled*. The run loop reports it, kills it and starts a replacement; its unit
//! goes back to the queue and continues from its last checkpoint on another worker (the path
//! of a worker that died), so the finished file is the one an uninterrupted run writes.
//!
//! A stopped process (`SIGSTOP`, a swapped-out or NFS-blocked one) and a livelocked model look
//! the same from here: silence. The limit comes from the run's own pace (see
//! [`StallLimit::Auto`]) unless set (`--stall-timeout`).

use std::collections::HashMap;
use std::time::{Duration, Instant};

/// The shortest automatic stall limit: long enough that a worker starved of CPU on an
/// oversubscribed machine (256 workers on 2 cores) is not taken for a stopped one.
pub const AUTO_FLOOR: Duration = Duration::from_secs(600);
/// The automatic limit is this many times the longest silence seen so far in the run.
pub const AUTO_FACTOR: u32 = 20;
/// A turn of the run loop this much later than the one before means the coordinator itself
/// was not running (stopped, suspended): the silence it saw then is not the workers'.
pub const PAUSE: Duration = Duration::from_secs(2);

/// When a silent worker counts as stalled.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum StallLimit {
    /// max([`AUTO_FLOOR`], [`AUTO_FACTOR`] × the longest silence of a working worker seen so
    /// far in this run), doubled after each stall, so that work slower than the guess is
    /// retried with more patience rather than lost again. Off until the run has a pace: until
    /// a worker has sent a sample after a silence (a model that sends a realization's samples
    /// at its end, as RSA does, is not judged before its first realization is in).
    #[default]
    Auto,
    /// After this long, whatever the pace.
    After(Duration),
    /// Never: a stopped worker waits for as long as it is stopped.
    Off,
}

impl std::fmt::Display for StallLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Auto => f.write_str("auto"),
            Self::Off => f.write_str("off"),
            Self::After(d) => write!(f, "{}", d.as_secs_f64()),
        }
    }
}

/// A [`StallLimit`] that does not parse.
#[derive(Debug, thiserror::Error)]
#[error("{0:?} is not a stall limit (allowed: `auto`, `off`, or seconds > 0, e.g. 300 or 2.5)")]
pub struct BadStallLimit(pub String);

impl std::str::FromStr for StallLimit {
    type Err = BadStallLimit;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "auto" => Ok(Self::Auto),
            "off" | "0" => Ok(Self::Off),
            v => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 && x < 1e9 => {
                    Ok(Self::After(Duration::from_secs_f64(x)))
                }
                _ => Err(BadStallLimit(s.to_string())),
            },
        }
    }
}

/// A worker found stalled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stall {
    /// The worker.
    pub worker: u32,
    /// How long it had been silent.
    pub silent: Duration,
    /// The limit it passed.
    pub limit: Duration,
}

/// Who owes the run a message, since when; and the run's pace.
#[derive(Debug)]
pub struct Watchdog {
    limit: StallLimit,
    /// Stalls found so far (each doubles an automatic limit).
    stalls: u32,
    /// The longest silence before a sample of a worker that owed one.
    longest: Duration,
    /// Whether `longest` measures the run's pace (a sample has ended a silence).
    paced: bool,
    /// Workers that owe a message: when each was last heard from (or started).
    owing: HashMap<u32, Instant>,
    last_turn: Option<Instant>,
}

impl Watchdog {
    /// A watchdog with `limit`.
    pub fn new(limit: StallLimit) -> Self {
        Self {
            limit,
            stalls: 0,
            longest: Duration::ZERO,
            paced: false,
            owing: HashMap::new(),
            last_turn: None,
        }
    }

    /// Worker `worker` was started: it owes a hello.
    pub fn started(&mut self, worker: u32, now: Instant) {
        self.owing.insert(worker, now);
    }

    /// Worker `worker` sent a sample batch of a unit it holds: it is working, and still owes
    /// the rest. The silence it ends measures the run's pace.
    pub fn sampled(&mut self, worker: u32, now: Instant) {
        if let Some(before) = self.owing.insert(worker, now) {
            self.longest = self.longest.max(now.saturating_duration_since(before));
            self.paced = true;
        }
    }

    /// Worker `worker` sent a request (its hello, a checkpoint's piece): alive, and still
    /// owing what it owed.
    pub fn heard(&mut self, worker: u32, now: Instant) {
        if let Some(t) = self.owing.get_mut(&worker) {
            *t = now;
        }
    }

    /// Worker `worker` was given a unit: it owes its samples (counted from now, if it owed
    /// nothing before).
    pub fn leased(&mut self, worker: u32, now: Instant) {
        self.owing.entry(worker).or_insert(now);
    }

    /// Worker `worker` holds nothing and waits for work, or has exited: it owes nothing.
    pub fn released(&mut self, worker: u32) {
        self.owing.remove(&worker);
    }

    /// The limit in force now (None: off).
    pub fn limit(&self) -> Option<Duration> {
        match self.limit {
            StallLimit::Off => None,
            StallLimit::After(d) => Some(d),
            StallLimit::Auto if !self.paced => None,
            StallLimit::Auto => {
                let pace = self.longest.saturating_mul(AUTO_FACTOR).max(AUTO_FLOOR);
                Some(pace.saturating_mul(1u32 << self.stalls.min(16)))
            }
        }
    }

    /// One turn of the run loop at `now`: the workers silent past the limit, no longer owing
    /// (the caller kills them). A turn long after the previous one (the coordinator was not
    /// running, see [`PAUSE`]) first moves every worker's silence forward by the gap.
    pub fn turn(&mut self, now: Instant) -> Vec<Stall> {
        if let Some(last) = self.last_turn {
            let gap = now.saturating_duration_since(last);
            if gap >= PAUSE {
                for t in self.owing.values_mut() {
                    *t += gap;
                }
            }
        }
        self.last_turn = Some(now);
        let Some(limit) = self.limit() else {
            return Vec::new();
        };
        let mut stalled: Vec<Stall> = self
            .owing
            .iter()
            .filter_map(|(&worker, &t)| {
                let silent = now.saturating_duration_since(t);
                (silent > limit).then_some(Stall {
                    worker,
                    silent,
                    limit,
                })
            })
            .collect();
        stalled.sort_by_key(|s| s.worker);
        for s in &stalled {
            self.owing.remove(&s.worker);
        }
        if !stalled.is_empty() {
            self.stalls += 1;
        }
        stalled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: Duration = Duration::from_secs(1);

    #[test]
    fn a_silent_worker_that_owes_work_is_stalled_and_an_idle_one_is_not() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(StallLimit::After(5 * S));
        w.started(0, t0);
        w.started(1, t0);
        w.leased(0, t0);
        w.sampled(0, t0 + S);
        // worker 1 said hello, then waits for a unit it was not given
        w.heard(1, t0 + S);
        w.released(1);
        for k in 1..=6 {
            assert!(w.turn(t0 + k * S).is_empty(), "{k} s");
        }
        let s = w.turn(t0 + 6 * S + S / 2);
        assert_eq!(
            s,
            vec![Stall {
                worker: 0,
                silent: 5 * S + S / 2,
                limit: 5 * S
            }]
        );
        // reported once, then forgotten until heard from again
        assert!(w.turn(t0 + 60 * S).is_empty());
    }

    #[test]
    fn the_automatic_limit_follows_the_runs_pace_and_doubles_after_a_stall() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(StallLimit::Auto);
        // no pace yet (a hello is no sample): no limit, however long a worker is silent
        w.started(4, t0);
        w.heard(4, t0 + S);
        assert_eq!(w.limit(), None);
        assert!(w.turn(t0 + 10_000 * S).is_empty());
        // silences of 1 s, then 40 s before samples: the limit is 20 × 40 s
        let mut w = Watchdog::new(StallLimit::Auto);
        w.started(3, t0);
        w.sampled(3, t0);
        w.sampled(3, t0 + S);
        assert_eq!(w.limit(), Some(AUTO_FLOOR));
        w.sampled(3, t0 + 41 * S);
        assert_eq!(w.limit(), Some(AUTO_FLOOR.max(800 * S)));
        assert!(w.turn(t0 + 841 * S).is_empty());
        let s = w.turn(t0 + 842 * S);
        assert_eq!(s.len(), 1);
        assert_eq!(w.limit(), Some(1600 * S));
        // a fixed limit does not double
        let mut f = Watchdog::new(StallLimit::After(S));
        f.started(0, t0);
        assert_eq!(f.turn(t0 + 2 * S).len(), 1);
        assert_eq!(f.limit(), Some(S));
        let mut off = Watchdog::new(StallLimit::Off);
        off.started(0, t0);
        assert!(off.turn(t0 + 1_000_000 * S).is_empty());
    }

    #[test]
    fn a_pause_of_the_coordinator_itself_is_not_the_workers_silence() {
        let t0 = Instant::now();
        let mut w = Watchdog::new(StallLimit::After(5 * S));
        w.started(0, t0);
        assert!(w.turn(t0 + S).is_empty());
        // the coordinator was stopped for an hour: its next turn does not blame the worker
        assert!(w.turn(t0 + 3600 * S).is_empty());
        for k in 3601..=3604 {
            assert!(w.turn(t0 + k * S).is_empty(), "{k} s");
        }
        assert_eq!(w.turn(t0 + 3605 * S).len(), 1);
    }

    #[test]
    fn stall_limits_parse_and_bad_ones_say_what_is_allowed() {
        assert_eq!("auto".parse::<StallLimit>().unwrap(), StallLimit::Auto);
        assert_eq!("off".parse::<StallLimit>().unwrap(), StallLimit::Off);
        assert_eq!(
            "2.5".parse::<StallLimit>().unwrap(),
            StallLimit::After(Duration::from_millis(2500))
        );
        for bad in ["-1", "nan", "inf", "soon", ""] {
            let e = bad.parse::<StallLimit>().unwrap_err().to_string();
            assert!(e.contains("allowed"), "{bad}: {e}");
        }
        assert_eq!(
            StallLimit::After(Duration::from_millis(2500)).to_string(),
            "2.5"
        );
    }
}
