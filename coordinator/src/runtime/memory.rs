//! The memory a run needs, estimated from its sizes, against the machine's: a run whose sizes
//! cannot fit in memory (`--disks 99999999999999`) is refused before any work starts, instead
//! of workers aborting on allocation one after another.
//!
//! The estimate adds, for each of the `--workers` workers, one realization of the largest
//! point ([`worker::models::Footprint::realization_bytes`]: each model's measured peak per
//! disk, site or bin, rounded up) and the digests of its leased units; and, for the
//! coordinator, [`COORDINATOR_BYTES_PER_BIN`] per bin of every point's observables (exact
//! sums of the ensemble and its 16 batches, the tables and sums written at the end) and
//! [`COORDINATOR_BYTES_PER_UNIT`] per work unit. The bound is the machine's whole memory
//! (`MemTotal` of `/proc/meminfo`): a run that needs more can never finish here. A run that
//! fits `MemTotal` but not the memory available now (`MemAvailable`) is only warned about (the
//! other processes may end). Without `/proc/meminfo` nothing is checked.

use runfile::domain::input::InputError;
use worker::models::Plan;

/// Coordinator bytes per bin of an observable (measured: 5.2 kB per bin, fractional at 4·10⁶
/// bins, one worker; the peak is the end of the run, when the tables and sums are written).
pub const COORDINATOR_BYTES_PER_BIN: u64 = 6 << 10;
/// Coordinator bytes per work unit (its ledger entry, state and queue slot).
pub const COORDINATOR_BYTES_PER_UNIT: u64 = 96;
/// Bytes per realization of a leased unit, in the coordinator and in the worker (digests).
const BYTES_PER_LEASED_REALIZATION: u64 = 32;
/// Leases a worker holds at once (the unit it computes and the one still in flight).
const LEASES_PER_WORKER: u64 = 2;

/// The machine's memory, from `/proc/meminfo`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MachineMemory {
    /// `MemTotal`, bytes.
    pub total: u64,
    /// `MemAvailable`, bytes (the total when the kernel does not report it).
    pub available: u64,
}

impl MachineMemory {
    /// Reads `/proc/meminfo`; `None` where there is none (not Linux) or it does not parse.
    pub fn read() -> Option<Self> {
        Self::parse(&std::fs::read_to_string("/proc/meminfo").ok()?)
    }

    /// Parses the text of `/proc/meminfo` (`MemTotal:  24683768 kB`).
    pub fn parse(text: &str) -> Option<Self> {
        let field = |name: &str| {
            text.lines().find_map(|l| {
                let rest = l.strip_prefix(name)?.strip_prefix(':')?;
                let kb: u64 = rest.trim().trim_end_matches("kB").trim().parse().ok()?;
                Some(kb.saturating_mul(1024))
            })
        };
        let total = field("MemTotal")?;
        Some(Self {
            total,
            available: field("MemAvailable").unwrap_or(total),
        })
    }
}

/// What a run needs, estimated from its sizes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Need {
    /// Bytes of one worker (one realization of the largest point and its leased units).
    pub per_worker: u64,
    /// Bytes of the coordinator.
    pub coordinator: u64,
    /// Workers.
    pub workers: u64,
    /// The size that sets `per_worker`, e.g. "99999999999999 disks (1 KiB each)".
    pub size: String,
}

impl Need {
    /// Estimates what `plan` needs with `workers` workers and units of `unit_size`
    /// realizations, of which this process runs `1/shards`.
    pub fn of(plan: &Plan, workers: u32, unit_size: u64, shards: u32) -> Self {
        let mut per_worker = 0;
        let mut size = String::new();
        let mut bins: u64 = 0;
        let mut units: u64 = 0;
        let unit_size = unit_size.max(1);
        for p in &plan.points {
            let f = p.model.footprint(p.bins.as_ref());
            let leased = p
                .realizations
                .min(unit_size)
                .saturating_mul(LEASES_PER_WORKER * BYTES_PER_LEASED_REALIZATION);
            let w = f.realization_bytes.saturating_add(leased);
            if w >= per_worker {
                per_worker = w;
                size = f.size;
            }
            bins = bins.saturating_add(f.bins);
            units = units
                .saturating_add((p.realizations / u64::from(shards.max(1))).div_ceil(unit_size));
        }
        let workers = u64::from(workers.max(1));
        let coordinator = bins
            .saturating_mul(COORDINATOR_BYTES_PER_BIN)
            .saturating_add(units.saturating_mul(COORDINATOR_BYTES_PER_UNIT))
            .saturating_add(
                workers
                    .saturating_mul(LEASES_PER_WORKER)
                    .saturating_mul(unit_size.saturating_mul(BYTES_PER_LEASED_REALIZATION)),
            );
        Self {
            per_worker,
            coordinator,
            workers,
            size,
        }
    }

    /// Bytes of the whole run: every worker and the coordinator.
    pub fn total(&self) -> u64 {
        self.per_worker
            .saturating_mul(self.workers)
            .saturating_add(self.coordinator)
    }

    /// Refuses (bad input) a run that needs more than the machine's whole memory, saying the
    /// estimate, the bound, and what to change. Returns whether it also exceeds the memory
    /// available now (for a warning).
    pub fn check(&self, machine: MachineMemory) -> Result<bool, InputError> {
        let total = self.total();
        if total <= machine.total {
            return Ok(total > machine.available);
        }
        let fewer = if self.per_worker.saturating_add(self.coordinator) <= machine.total {
            let fit = (machine.total - self.coordinator) / self.per_worker.max(1);
            format!("use --workers {fit} or fewer, or smaller sizes")
        } else {
            "it cannot run here even with one worker: use smaller sizes".to_string()
        };
        Err(InputError(format!(
            "this run needs about {} of memory, more than this machine's {} (MemTotal): {} \
             per worker × {} workers for one realization of {}, and {} for the coordinator's \
             sums over the run's bins and units; {fewer} (the bound: workers × per-worker + \
             coordinator ≤ MemTotal)",
            bytes(total),
            bytes(machine.total),
            bytes(self.per_worker),
            self.workers,
            self.size,
            bytes(self.coordinator),
        )))
    }
}

/// Refuses `plan` when its estimate exceeds this machine's memory ([`Need::check`]); warns
/// when it exceeds the memory available now. Checks nothing without `/proc/meminfo`.
pub fn check_plan(
    plan: &Plan,
    workers: u32,
    unit_size: u64,
    shards: u32,
) -> Result<(), InputError> {
    let Some(machine) = MachineMemory::read() else {
        return Ok(());
    };
    let need = Need::of(plan, workers, unit_size, shards);
    if need.check(machine)? {
        tracing::warn!(
            need = %bytes(need.total()),
            available = %bytes(machine.available),
            "this run may need more memory than is available now"
        );
    }
    Ok(())
}

/// `n` bytes for people: "93.1 TB", "512 MB", "800 B" (powers of 1000).
pub fn bytes(n: u64) -> String {
    const UNITS: [&str; 6] = ["kB", "MB", "GB", "TB", "PB", "EB"];
    if n < 1000 {
        return format!("{n} B");
    }
    let mut v = n as f64 / 1000.0;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

#[cfg(test)]
mod tests {
    use super::*;

    const GB: u64 = 1_000_000_000;

    fn need(per_worker: u64, coordinator: u64, workers: u64) -> Need {
        Need {
            per_worker,
            coordinator,
            workers,
            size: "x".into(),
        }
    }

    #[test]
    fn meminfo_parses() {
        let m = MachineMemory::parse(
            "MemTotal:       24683768 kB\nMemFree:        14818484 kB\nMemAvailable:   22754820 kB\n",
        )
        .unwrap();
        assert_eq!(m.total, 24_683_768 * 1024);
        assert_eq!(m.available, 22_754_820 * 1024);
        assert_eq!(MachineMemory::parse("nothing"), None);
    }

    #[test]
    fn the_bound_is_the_whole_memory_and_names_a_worker_count_that_fits() {
        let machine = MachineMemory {
            total: 24 * GB,
            available: 16 * GB,
        };
        // fits the available memory: no warning
        assert_eq!(need(GB, GB, 8).check(machine), Ok(false));
        // fits the total but not what is available now: a warning, not a refusal
        assert_eq!(need(2 * GB, GB, 8).check(machine), Ok(true));
        // 8 workers do not fit, 7 do
        let e = need(3 * GB, 2 * GB, 8).check(machine).unwrap_err();
        assert!(e.0.contains("--workers 7 or fewer"), "{e}");
        assert!(e.0.contains("26.0 GB") && e.0.contains("24.0 GB"), "{e}");
        // one worker does not fit either
        let e = need(30 * GB, GB, 1).check(machine).unwrap_err();
        assert!(e.0.contains("even with one worker"), "{e}");
    }

    #[test]
    fn bytes_read_as_people_write_them() {
        assert_eq!(bytes(800), "800 B");
        assert_eq!(bytes(1500), "1.5 kB");
        assert_eq!(bytes(102_399_999_999_998_976), "102.4 PB");
    }
}
