//! `granular fit`. PLACEHOLDER until the fits land.

use crate::app::AppError;
use crate::cli::FitArgs;
use std::process::ExitCode;

/// Fits relaxation laws to the ensemble curves of a run.
pub fn cmd_fit(_args: FitArgs) -> Result<ExitCode, AppError> {
    Err(AppError::Failure(anyhow::anyhow!("fits are not built yet")))
}
