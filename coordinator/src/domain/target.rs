//! `--target-sem S [--target-observable NAME]`: a run that stops at a target precision.

/// A run's stopping rule: per point, add units in realization order until the largest standard
/// error over the bins of `observable` is at most `sem`, or the point's realizations (the cap)
/// are done. Stored in the run file's config (`target`), so `resume` continues to the same
/// result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetSem {
    /// The target: the largest standard error over the observable's bins, in its physical
    /// unit; finite and > 0.
    pub sem: f64,
    /// The observable it applies to (by default the model's first relaxing observable).
    pub observable: String,
}

/// Checks a target standard error: finite and > 0 (`field` is named in the error).
pub fn check_sem(field: &str, sem: f64) -> Result<f64, crate::domain::input::InputError> {
    if sem.is_finite() && sem > 0.0 {
        Ok(sem)
    } else {
        crate::domain::input::err(format!(
            "{field} = {sem} is not allowed (allowed: finite numbers > 0)"
        ))
    }
}
