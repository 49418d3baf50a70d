//! The error of the run, resume, inspect and replay operations.

use crate::runtime::run_loop::RunError;
use crate::runtime::transport::TransportError;
use runfile::domain::input::InputError;
use runfile::error::McapLogError;
use std::path::PathBuf;
use worker::models::ModelError;

/// Errors of running, resuming, inspecting and replaying a run.
#[derive(Debug, thiserror::Error)]
pub enum OpError {
    /// Bad input (a missing file, a finished run to resume, a point or realization that does
    /// not exist): exit 2.
    #[error("{0}")]
    Input(#[from] InputError),
    /// Writing the run file failed.
    #[error(transparent)]
    Log(#[from] McapLogError),
    /// Reading a run file failed.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: McapLogError,
    },
    /// The run's services or workers could not be set up.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The run failed after it started; its file holds the committed units.
    #[error(
        "run failed: {source}\nThe committed units are kept in {file}: once the cause is \
         fixed (a full disk: free space), `granular resume {file}` continues the run",
        file = path.display()
    )]
    RunFailed {
        /// The run file.
        path: PathBuf,
        /// The cause.
        source: RunError,
    },
    /// The run was stopped by a signal (SIGINT, SIGTERM): its file holds the committed units
    /// and resumes.
    #[error(
        "stopped by {}; the committed units are kept in {file}: `granular resume {file}` \
         continues the run",
        crate::runtime::transport::signal_name(*signal),
        file = path.display()
    )]
    Interrupted {
        /// The run file.
        path: PathBuf,
        /// The signal's number.
        signal: i32,
    },
    /// Writing the results of a finished run failed (a full disk); the file holds every
    /// committed unit.
    #[error(
        "writing the results to {file} failed: {source}\nEvery committed unit is kept in it: \
         once the cause is fixed (a full disk: free space), `granular resume {file}` writes the \
         results",
        file = path.display()
    )]
    Finishing {
        /// The run file.
        path: PathBuf,
        /// The cause.
        source: McapLogError,
    },
    /// A file operation failed (`what` names it and the file).
    #[error("{what}: {source}")]
    Io {
        /// What was done, e.g. `removing RUN.mcap`.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The run config in a file does not decode.
    #[error("{}: the run config holds no valid `{field}`: {source}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// The config field.
        field: &'static str,
        /// The cause.
        source: serde_json::Error,
    },
    /// The realization to replay is not among the file's committed units.
    #[error("realization {realization} of point {point} was not committed in this file")]
    NotCommitted {
        /// The point.
        point: u32,
        /// The realization.
        realization: u64,
    },
    /// Opening a run file failed.
    #[error(transparent)]
    View(#[from] runfile::view::ViewError),
    /// The model failed while replaying.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The run file's lock is held by another process (exit 2) or could not be taken.
    #[error(transparent)]
    Lock(#[from] runfile::lock::LockError),
    /// The file a resume was to finish changed under it (replaced or written by another
    /// program); the resumed run was left beside it.
    #[error(
        "{} changed while it was resumed (replaced or written by another program): it was left \
         as it is, and the resumed run is in {}; check which one to keep, then move it yourself",
        path.display(),
        resumed.display()
    )]
    Replaced {
        /// The run file.
        path: PathBuf,
        /// The finished resume's file.
        resumed: PathBuf,
    },
}

impl OpError {
    /// The signal that stopped the run, if one did.
    pub fn signal(&self) -> Option<i32> {
        match self {
            OpError::Interrupted { signal, .. } => Some(*signal),
            _ => None,
        }
    }

    /// Whether this is bad input (exit 2).
    pub fn is_input(&self) -> bool {
        match self {
            OpError::Input(_) => true,
            OpError::View(e) => e.is_input(),
            OpError::Lock(e) => matches!(e, runfile::lock::LockError::Held { .. }),
            _ => false,
        }
    }
}

pub(crate) fn io_err(what: String) -> impl FnOnce(std::io::Error) -> OpError {
    move |source| OpError::Io { what, source }
}
