//! `--target-sem S` or `--target-fit SPEC` (with `--target-observable NAME`): a run that stops
//! at a target precision (docs/guide.md#stopping-at-a-target-precision).

use crate::domain::input::{InputError, err};
use worker::numerics::fit::Law;

/// A run's stopping rule: per point, add units in realization order until the target holds on
/// the ensemble of `observable` — its largest standard error over the bins at most `sem`, or,
/// for a fit target, the intervals of the Mittag-Leffler law fitted to it as narrow as `fit`
/// asks — or the point's realizations (the cap) are done. Exactly one of `sem` and `fit` is
/// set. Stored in the run file's config (`target`), so `resume` continues to the same result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetSem {
    /// The target of `--target-sem`: the largest standard error over the observable's bins, in
    /// its physical unit; finite and > 0. `None` for a fit target.
    #[serde(default)]
    pub sem: Option<f64>,
    /// The observable it applies to (by default the model's first relaxing observable).
    pub observable: String,
    /// The target of `--target-fit`; `None` for a standard-error target (and in every run
    /// file written before fit targets existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitTarget>,
}

/// `--target-fit`: the Mittag-Leffler law (docs/analyses.md#relaxation-law-fits) fitted to the
/// ensemble curve over `from` ≤ t ≤ `to`, with the jackknife intervals over the run's batches
/// (docs/analyses.md#fit-uncertainties-and-statuses); the target holds when every parameter
/// named is determined (an estimate on a bound has only a one-sided interval) and its 68 %
/// interval's half-width is at most the one asked.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitTarget {
    /// The parameters' targets, in the order given.
    pub params: Vec<ParamTarget>,
    /// Start of the fit window (axis units; `None`: from the first bin).
    pub from: Option<f64>,
    /// End of the fit window (axis units; `None`: to the last bin).
    pub to: Option<f64>,
}

/// One parameter's target: the largest half-width of its 68 % interval, absolute or relative
/// to the estimate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParamTarget {
    /// The parameter's name ([`Law::param_names`] of the Mittag-Leffler law).
    pub name: String,
    /// The largest half-width: in the parameter's unit, or a fraction of its estimate.
    pub half_width: f64,
    /// Whether `half_width` is a fraction of the estimate (`tau=10%`).
    pub relative: bool,
}

impl ParamTarget {
    /// The half-width allowed for an estimate `value`.
    pub fn allowed(&self, value: f64) -> f64 {
        if self.relative {
            self.half_width * value.abs()
        } else {
            self.half_width
        }
    }
}

/// Reads a `--target-fit` value: comma-separated `NAME=WIDTH` (NAME one of the law's
/// parameters, WIDTH a number > 0, or a percentage of the estimate such as `10%`) and the
/// optional window `from=T`, `to=T`; e.g. `tau=10%,alpha=0.02,from=10`.
pub fn parse_fit_target(spec: &str) -> Result<FitTarget, InputError> {
    let names = Law::MittagLeffler.param_names();
    let mut target = FitTarget {
        params: Vec::new(),
        from: None,
        to: None,
    };
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((key, value)) = part.split_once('=') else {
            return err(format!(
                "--target-fit {spec}: `{part}` is not NAME=WIDTH (e.g. tau=10%,alpha=0.02)"
            ));
        };
        let (key, value) = (key.trim(), value.trim());
        let number = |text: &str| -> Result<f64, InputError> {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    InputError(format!("--target-fit {spec}: `{value}` is not a number"))
                })
        };
        match key {
            "from" => target.from = Some(number(value)?),
            "to" => target.to = Some(number(value)?),
            _ if names.contains(&key) => {
                if target.params.iter().any(|p| p.name == key) {
                    return err(format!("--target-fit {spec}: {key} is given twice"));
                }
                let (text, relative) = match value.strip_suffix('%') {
                    Some(t) => (t.trim(), true),
                    None => (value, false),
                };
                let mut half_width = number(text)?;
                if relative {
                    half_width /= 100.0;
                }
                if !(half_width > 0.0) {
                    return err(format!(
                        "--target-fit {spec}: the width of {key} must be > 0"
                    ));
                }
                target.params.push(ParamTarget {
                    name: key.to_string(),
                    half_width,
                    relative,
                });
            }
            _ => {
                return err(format!(
                    "--target-fit {spec}: unknown name `{key}` (allowed: {}, from, to)",
                    names.join(", ")
                ));
            }
        }
    }
    if target.params.is_empty() {
        return err(format!(
            "--target-fit {spec}: name at least one parameter (allowed: {})",
            names.join(", ")
        ));
    }
    if let (Some(from), Some(to)) = (target.from, target.to)
        && !(to > from)
    {
        return err(format!(
            "--target-fit {spec}: the window's end must lie after its start"
        ));
    }
    Ok(target)
}

/// Checks a target standard error: finite and > 0 (`field` is named in the error).
pub fn check_sem(field: &str, sem: f64) -> Result<f64, InputError> {
    if sem.is_finite() && sem > 0.0 {
        Ok(sem)
    } else {
        err(format!(
            "{field} = {sem} is not allowed (allowed: finite numbers > 0)"
        ))
    }
}

impl TargetSem {
    /// The realizations a point of this run still needs after `done` of its `planned` (the
    /// cap), its largest standard error being `sem` now: a standard error falls as 1/√n, so
    /// the point needs about `done·(sem/S)²` in all. Never more than the cap leaves; the whole
    /// rest of the cap while the point has no standard error yet (`None`, or nothing done).
    /// The rule in words, for the terminal (`run`, `inspect`, `watch`).
    pub fn describe(&self) -> String {
        match (&self.fit, self.sem) {
            (Some(f), _) => {
                let widths: Vec<String> = f
                    .params
                    .iter()
                    .map(|p| {
                        if p.relative {
                            format!("{} ±{}%", p.name, p.half_width * 100.0)
                        } else {
                            format!("{} ±{}", p.name, p.half_width)
                        }
                    })
                    .collect();
                let window = match (f.from, f.to) {
                    (None, None) => String::new(),
                    (Some(a), None) => format!(", t ≥ {a}"),
                    (None, Some(b)) => format!(", t ≤ {b}"),
                    (Some(a), Some(b)) => format!(", {a} ≤ t ≤ {b}"),
                };
                format!(
                    "Mittag-Leffler fit of {}{window}: 68 % half-widths {}",
                    self.observable,
                    widths.join(", ")
                )
            }
            (None, sem) => format!(
                "largest sem of {} over its bins ≤ {}",
                self.observable,
                sem.map_or_else(|| "?".into(), |s| format!("{s:e}"))
            ),
        }
    }

    /// A fit target's need is not known ahead: the whole rest of the cap.
    pub fn remaining(&self, done: u64, planned: u64, sem: Option<f64>) -> u64 {
        let left = planned.saturating_sub(done);
        match (sem, self.sem) {
            (Some(s), Some(target)) if done > 0 && s.is_finite() => {
                let needed = (done as f64 * (s / target).powi(2)).ceil();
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
            sem: Some(1e-3),
            observable: "density".into(),
            fit: None,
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

    #[test]
    fn fit_targets_parse_widths_percentages_and_windows() {
        let t = parse_fit_target("tau=10%, alpha=0.02,from=10").unwrap();
        assert_eq!(t.from, Some(10.0));
        assert_eq!(t.to, None);
        assert_eq!(t.params.len(), 2);
        assert_eq!(t.params[0].name, "tau");
        assert!(t.params[0].relative && (t.params[0].half_width - 0.1).abs() < 1e-15);
        assert!((t.params[0].allowed(50.0) - 5.0).abs() < 1e-12);
        assert!(!t.params[1].relative && t.params[1].allowed(0.9) == 0.02);
        // the window survives the run file's JSON
        let json = serde_json::to_value(&t).unwrap();
        assert!(json["to"].is_null());
        let back: FitTarget = serde_json::from_value(json).unwrap();
        assert_eq!(back, t);
        for bad in [
            "",
            "from=10",
            "tau",
            "tau=0",
            "tau=-5%",
            "beta=0.1",
            "tau=1,tau=2",
            "alpha=x",
            "alpha=0.1,from=10,to=5",
        ] {
            assert!(parse_fit_target(bad).is_err(), "{bad:?} should be refused");
        }
        // a standard-error target of an old run file reads as such
        let old: TargetSem =
            serde_json::from_str(r#"{"sem":0.001,"observable":"density"}"#).unwrap();
        assert_eq!(old.sem, Some(0.001));
        assert!(old.fit.is_none());
    }
}
