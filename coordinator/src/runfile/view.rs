//! A run file read back with the plan it was run with: what `inspect`, `replay`, `fit` and
//! `report` read.

use crate::runfile::config::StoredConfig;
use crate::runfile::error::McapLogError;
use crate::runfile::reader::{RunFile, read_run};
use crate::runfile::records::EnsembleSeries;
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

/// A run file opened for `inspect` and `replay`.
pub struct RunView {
    /// What the file holds.
    pub file: RunFile,
    /// The plan it was run with.
    pub plan: Plan,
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
        let plan = StoredConfig::read(&file.meta.config)
            .map_err(|source| ViewError::Config {
                path: path.to_owned(),
                field: "config",
                source,
            })?
            .plan;
        Ok(Self { file, plan })
    }

    /// The ensemble series of `observable` at `point`.
    pub fn series(&self, point: usize, observable: &str) -> Option<&EnsembleSeries> {
        self.file
            .ensembles
            .iter()
            .find(|e| e.point as usize == point && e.observable == observable)
    }
}
