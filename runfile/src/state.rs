//! A run's state — running, interrupted, finished or damaged — decided in one place for every
//! reader (`inspect`, `watch`, `fit`, `report`, `resume`, and the Python package, which
//! follows the same rule: `python/granular/run.py`).
//!
//! - **finished**: the file ends properly and holds its results (`/sums`): written by a run or
//!   resume that completed, or by a merge;
//! - **running**: not finished, and a process holds the file's lock ([`super::lock::holder`]):
//!   a run, resume or merge is writing it;
//! - **interrupted**: not finished and nobody holds the lock — stopped by a signal, killed, or
//!   failed (a full disk); `granular resume` continues it, and every reader shows its committed
//!   units' curves, marked partial;
//! - **damaged**: the file does not read as a run file (readers say why and exit 2).

use super::reader::RunFile;
use super::records::UnitSumsRecord;
use serde::Serialize;

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunState {
    /// A run, resume or merge is writing it.
    Running,
    /// Stopped before its end and not being written: `granular resume` continues it.
    Interrupted,
    /// Ended, with its results.
    Finished,
    /// Not readable as a run file.
    Damaged,
}

impl RunState {
    /// The state of a readable `file` whose lock is held (`held`) or not.
    pub fn of(file: &RunFile, held: bool) -> RunState {
        if finished(file) {
            RunState::Finished
        } else if held {
            RunState::Running
        } else {
            RunState::Interrupted
        }
    }

    /// Whether its curves are those of the committed units only.
    pub fn is_partial(self) -> bool {
        matches!(self, RunState::Running | RunState::Interrupted)
    }

    /// The word readers print.
    pub fn word(self) -> &'static str {
        match self {
            RunState::Running => "running",
            RunState::Interrupted => "interrupted",
            RunState::Finished => "finished",
            RunState::Damaged => "damaged",
        }
    }
}

impl std::fmt::Display for RunState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.word())
    }
}

/// Whether `file` is a finished run: it ends properly and holds its `/sums`.
pub fn finished(file: &RunFile) -> bool {
    file.complete && !file.sums.is_empty()
}

/// The committed units of a file: those whose `/unit_sums` and `/units` records are both in
/// it (what `resume` keeps), with their sums.
pub fn committed_units(file: &RunFile) -> impl Iterator<Item = &UnitSumsRecord> {
    file.unit_sums.iter().filter(|s| {
        file.units.iter().any(|u| {
            u.point == s.point
                && u.first_realization == s.first_realization
                && u.realizations == s.realizations
        })
    })
}
