//! A run file read back with the plan it was run with, and its state: what `inspect`,
//! `replay`, `fit`, `report` and `watch` read. A run not finished (running or interrupted,
//! [`crate::state`]) is shown with the curves of its committed units, marked partial.

use crate::config::StoredConfig;
use crate::domain::accumulate::BinSums;
use crate::error::McapLogError;
use crate::reader::{RunFile, read_run};
use crate::records::{EnsembleRow, EnsembleSeries};
use crate::state::{RunState, committed_units};
use std::path::{Path, PathBuf};
use worker::models::Plan;

/// Why a run file could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// There is no such file (bad input: exit 2).
    #[error("{} does not exist", .0.display())]
    Missing(PathBuf),
    /// Reading the file failed (bad input, exit 2, as in `resume` and `merge`: the file named
    /// is not a readable run file).
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: McapLogError,
    },
    /// The run config in the file does not decode.
    #[error("{}: the run config holds no valid `{field}`: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The config field.
        field: &'static str,
        /// The cause.
        source: serde_json::Error,
    },
}

impl ViewError {
    /// Whether this is bad input (exit 2).
    pub fn is_input(&self) -> bool {
        matches!(self, ViewError::Missing(_) | ViewError::Read { .. })
    }
}

/// A run file opened for the operations.
pub struct RunView {
    /// What the file holds; for a run not finished, `file.ensembles` are its committed units'
    /// curves ([`RunView::partial`]).
    pub file: RunFile,
    /// The plan it was run with.
    pub plan: Plan,
    /// Running, interrupted or finished.
    pub state: RunState,
    /// The pid of the process writing it (0 if it has not written its pid yet).
    pub holder: Option<u32>,
}

impl RunView {
    /// Reads a run file (also one cut short).
    pub fn open(path: &Path) -> Result<Self, ViewError> {
        if !path.exists() {
            return Err(ViewError::Missing(path.to_owned()));
        }
        let file = read_run(path).map_err(|source| ViewError::Read {
            path: path.to_owned(),
            source,
        })?;
        let holder = crate::lock::live_holder(path);
        let plan = StoredConfig::read(&file.meta.config)
            .map_err(|source| ViewError::Config {
                path: path.to_owned(),
                field: "config",
                source,
            })?
            .plan;
        Ok(Self::new(file, plan, holder))
    }

    /// The view of a file read, with the plan of its config and the holder of its lock.
    pub fn new(file: RunFile, plan: Plan, holder: Option<u32>) -> Self {
        let state = RunState::of(&file, holder.is_some());
        let mut view = Self {
            file,
            plan,
            state,
            holder,
        };
        if state.is_partial() {
            view.file.ensembles = committed_curves(&view.file, &view.plan);
        }
        view
    }

    /// Whether the curves are those of the committed units of a run not finished.
    pub fn partial(&self) -> bool {
        self.state.is_partial()
    }

    /// Realizations in the committed units, and planned, over all points.
    pub fn realizations(&self) -> (u64, u64) {
        let done = self.file.units.iter().map(|u| u.realizations).sum();
        let planned = self.plan.points.iter().map(|p| p.realizations).sum();
        (done, planned)
    }

    /// One line on the state, for the terminal: empty for a finished run.
    pub fn state_line(&self, path: &Path) -> String {
        let (done, planned) = self.realizations();
        match self.state {
            RunState::Finished | RunState::Damaged => String::new(),
            RunState::Running => format!(
                "RUNNING (process {}): the curves are those of its {} committed units ({done} \
                 of {planned} realizations), partial",
                self.holder.unwrap_or(0),
                self.file.units.len()
            ),
            RunState::Interrupted => format!(
                "INTERRUPTED: the curves are those of its {} committed units ({done} of \
                 {planned} realizations), partial; `granular resume {}` continues it",
                self.file.units.len(),
                path.display()
            ),
        }
    }

    /// The ensemble series of `observable` at `point`.
    pub fn series(&self, point: usize, observable: &str) -> Option<&EnsembleSeries> {
        self.file
            .ensembles
            .iter()
            .find(|e| e.point as usize == point && e.observable == observable)
    }
}

/// Per point and observable, the sum of the committed units' exact sums, through the
/// observable's quantum and offset (as `run` writes its ensembles at the end); observables no
/// unit has a value of are left out. Units whose sums do not fit the plan's shapes are
/// skipped.
fn committed_curves(file: &RunFile, plan: &Plan) -> Vec<EnsembleSeries> {
    let mut sums: Vec<Vec<BinSums>> = plan
        .points
        .iter()
        .map(|p| {
            worker::models::observables(p)
                .iter()
                .map(|o| BinSums::new(o.axis.len()))
                .collect()
        })
        .collect();
    let shape_fits = |u: &crate::records::UnitSumsRecord| {
        sums.get(u.point as usize).is_some_and(|s| {
            s.len() == u.sums.len()
                && s.iter()
                    .zip(&u.sums)
                    .all(|(e, parts)| parts.iter().flatten().all(|b| b.len() == e.len()))
        })
    };
    let units: Vec<_> = committed_units(file).filter(|u| shape_fits(u)).collect();
    for u in units {
        for (o, parts) in u.sums.iter().enumerate() {
            for b in parts.iter().flatten() {
                sums[u.point as usize][o].merge(b);
            }
        }
    }
    let mut ensembles = Vec::new();
    for (p, point) in plan.points.iter().enumerate() {
        for (o, obs) in worker::models::observables(point).iter().enumerate() {
            if sums[p][o].n.iter().all(|&n| n == 0) {
                continue;
            }
            let rows = crate::domain::curve::rows(obs, &sums[p][o])
                .into_iter()
                .map(EnsembleRow::from)
                .collect();
            ensembles.push(EnsembleSeries {
                point: p as u32,
                label: point.label.clone(),
                observable: obs.name.to_string(),
                axis_name: obs.axis_name.to_string(),
                rows,
            });
        }
    }
    ensembles.sort_by(|a, b| (a.point, &a.observable).cmp(&(b.point, &b.observable)));
    ensembles
}
