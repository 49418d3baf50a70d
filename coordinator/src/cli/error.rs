//! The error of a subcommand and its exit code: bad input exits 2 (nothing written), every
//! other failure exits 1. Which one an error is follows from its type ([`AppError::exit_code`]
//! matches on the variants; nothing is downcast). It is the CLI's alone: each operation
//! returns its own typed error, and this maps them to exit codes.

use crate::ops::analyze::AnalyzeError;
use crate::ops::error::OpError;
use crate::ops::merge::MergeError;
use crate::ops::report::ReportError;
use runfile::domain::input::InputError;
use runfile::error::McapLogError;
use std::path::PathBuf;

/// Exit code of a usage or input error.
pub const EXIT_INPUT: u8 = 2;
/// Exit code of a runtime failure (or a replay mismatch).
pub const EXIT_FAILURE: u8 = 1;

/// An error of a subcommand, mapped to an exit code by [`AppError::exit_code`].
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Bad input: exit 2, nothing written.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A run, resume, inspect or replay failed (bad input when [`OpError::is_input`]).
    #[error(transparent)]
    Output(OpError),
    /// A merge failed (bad input when [`MergeError::is_input`]: the shards do not form one
    /// run).
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// Reading or writing a run file failed.
    #[error(transparent)]
    Log(#[from] McapLogError),
    /// Opening a run file failed (bad input when the file does not exist).
    #[error(transparent)]
    View(#[from] runfile::view::ViewError),
    /// `granular analyze` failed (bad input when [`AnalyzeError::is_input`]).
    #[error(transparent)]
    Analyze(#[from] AnalyzeError),
    /// `granular report` failed (bad input when [`ReportError::is_input`]).
    #[error(transparent)]
    Report(#[from] ReportError),
    /// `granular watch` failed (bad input when [`crate::ops::watch::WatchError::is_input`]).
    #[error(transparent)]
    Watch(#[from] crate::ops::watch::WatchError),
    /// Writing a chart or a report page failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// Encoding the `--json` output failed.
    #[error("encoding JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The worker executable is not beside this one (and `GRANULAR_WORKER` is not set).
    #[error(
        "cannot find the worker executable {} (build it with `cargo build --release`, or set \
         GRANULAR_WORKER)",
        .0.display()
    )]
    NoWorker(PathBuf),
    /// This executable's own path is unknown (needed to find the worker beside it).
    #[error("cannot locate this executable (to find the worker beside it): {0}")]
    CurrentExe(std::io::Error),
    /// Writing to standard output failed (a broken pipe is not reported: the CLI exits 0).
    #[error("writing to standard output: {0}")]
    Stdout(std::io::Error),
}

impl From<OpError> for AppError {
    fn from(e: OpError) -> Self {
        match e {
            OpError::Input(i) => AppError::Input(i),
            e => AppError::Output(e),
        }
    }
}

impl AppError {
    /// Whether the error is bad input (exit 2) rather than a failure (exit 1).
    pub fn is_input(&self) -> bool {
        match self {
            AppError::Input(_) => true,
            AppError::Output(e) => e.is_input(),
            AppError::Merge(e) => e.is_input(),
            AppError::View(e) => e.is_input(),
            AppError::Analyze(e) => e.is_input(),
            AppError::Report(e) => e.is_input(),
            AppError::Watch(e) => e.is_input(),
            AppError::Log(_)
            | AppError::Plot(_)
            | AppError::Json(_)
            | AppError::NoWorker(_)
            | AppError::CurrentExe(_)
            | AppError::Stdout(_) => false,
        }
    }

    /// The process exit code: [`EXIT_INPUT`] for bad input, 128 + the signal for a run stopped
    /// by SIGINT (130) or SIGTERM (143), else [`EXIT_FAILURE`].
    pub fn exit_code(&self) -> u8 {
        if let AppError::Output(e) = self
            && let Some(s) = e.signal()
        {
            return (128 + s).clamp(0, 255) as u8;
        }
        if self.is_input() {
            EXIT_INPUT
        } else {
            EXIT_FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_type_decides_the_exit_code() {
        let input = InputError("--gamma 0 is outside (0, ∞)".into());
        assert_eq!(AppError::from(input.clone()).exit_code(), EXIT_INPUT);
        // an input error found while running or reading a run is still input
        assert_eq!(
            AppError::from(OpError::Input(input.clone())).exit_code(),
            EXIT_INPUT
        );
        assert_eq!(
            AppError::Output(OpError::Input(input)).exit_code(),
            EXIT_INPUT
        );
        assert_eq!(
            AppError::from(MergeError::Invalid("a duplicate".into())).exit_code(),
            EXIT_INPUT
        );
        let failure = McapLogError::InvalidArgument("x".into());
        assert_eq!(AppError::from(failure).exit_code(), EXIT_FAILURE);
        assert_eq!(
            AppError::from(OpError::NotCommitted {
                point: 0,
                realization: 3
            })
            .exit_code(),
            EXIT_FAILURE
        );
        assert_eq!(
            AppError::NoWorker(PathBuf::from("granular-worker")).exit_code(),
            EXIT_FAILURE
        );
    }
}
