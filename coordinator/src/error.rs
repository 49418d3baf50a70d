//! The error of a subcommand and its exit code: input errors exit 2 (nothing written), every
//! other failure exits 1. Shared by the subcommand modules (`app`, `fitcmd`, `analyze`), so
//! none of them depends on another.

use crate::settings::InputError;

/// Exit code of a usage or input error.
pub const EXIT_INPUT: u8 = 2;
/// Exit code of a runtime failure (or a replay mismatch).
pub const EXIT_FAILURE: u8 = 1;

/// An error of a subcommand, mapped to an exit code.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// Bad input: exit 2, nothing written.
    #[error("{0}")]
    Input(#[from] InputError),
    /// Anything else: exit 1.
    #[error("{0:#}")]
    Failure(#[from] anyhow::Error),
}

impl From<serde_json::Error> for AppError {
    fn from(e: serde_json::Error) -> Self {
        AppError::Failure(e.into())
    }
}
