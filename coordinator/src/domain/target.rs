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

impl TargetSem {
    /// The realizations a point of this run still needs after `done` of its `planned` (the
    /// cap), its largest standard error being `sem` now: a standard error falls as 1/√n, so
    /// the point needs about `done·(sem/S)²` in all. Never more than the cap leaves; the whole
    /// rest of the cap while the point has no standard error yet (`None`, or nothing done).
    pub fn remaining(&self, done: u64, planned: u64, sem: Option<f64>) -> u64 {
        let left = planned.saturating_sub(done);
        match sem {
            Some(s) if done > 0 && s.is_finite() => {
                let needed = (done as f64 * (s / self.sem).powi(2)).ceil();
                if needed >= planned as f64 {
                    left
                } else {
                    (needed as u64).saturating_sub(done)
                }
            }
            _ => left,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remaining_follows_the_square_of_the_error_ratio_within_the_cap() {
        let t = TargetSem {
            sem: 1e-3,
            observable: "density".into(),
        };
        // twice the target's error after 100: 400 in all, 300 to go
        assert_eq!(t.remaining(100, 10_000, Some(2e-3)), 300);
        // at or below the target: nothing
        assert_eq!(t.remaining(100, 10_000, Some(1e-3)), 0);
        assert_eq!(t.remaining(100, 10_000, Some(5e-4)), 0);
        // more than the cap allows: the rest of the cap
        assert_eq!(t.remaining(100, 1000, Some(1e-2)), 900);
        // no error yet: the rest of the cap
        assert_eq!(t.remaining(0, 1000, Some(1e-2)), 1000);
        assert_eq!(t.remaining(10, 1000, None), 990);
    }
}
