//! Intervals for the parameters of a relaxation law fitted to an ensemble curve, that hold for
//! correlated bins and few realizations (docs/analyses.md#fit-uncertainties-and-statuses).
//!
//! The bins of an ensemble curve come from the same realizations, so the fit's own covariance
//! (which treats them as independent) understates the uncertainty, and a law fitted to one
//! noisy realization alone often runs to a bound or to infinity, so the spread of such fits
//! means nothing either. Here the ensemble is split into independent groups of realizations
//! (the run file's batches), and the **ensemble-mean curve is refitted with one group left
//! out** at a time (the delete-one-group jackknife). Each refit sees nearly the whole ensemble,
//! so it stays near the full fit, and the spread of the refits is the spread of the estimator.
//!
//! For n groups with leave-one-out estimates θ₍₋ₖ₎ (on the scale where the estimator is
//! closest to normal: ln τ and ln B for the time scales, the natural scale for the others),
//! the jackknife standard error is se = √((n − 1)/n · Σₖ (θ₍₋ₖ₎ − θ̄)²), and the intervals are
//! θ̂ ± t·se with Student's quantile at n − 3 degrees of freedom for 68.27 % and 95.45 % (one
//! and two σ), mapped back to the natural scale. (The jackknife's own n − 1 covered too little
//! at 8 groups, 89 % for the two-σ interval; n − 3 is the calibration measured.) Their coverage is measured on synthetic ensembles like the tapping
//! model's (`worker/tests/fit_coverage.rs`).
//!
//! Each parameter gets a [`Status`]:
//! - [`Status::Determined`]: the fit converged and the 95 % interval lies inside the range the
//!   data can resolve (for α its box; for a time scale τ or B·τ a decade either side of the
//!   fitted window: a relaxation slower than ten times the last time, or faster than a tenth of
//!   the first, is not measured by the curve);
//! - [`Status::AtBound`]: the estimate sits on a bound of its box (α = 1, say): the interval is
//!   one-sided, from the bound inwards (`α ≥ 0.97`);
//! - [`Status::Undetermined`]: the full fit failed or did not converge, too many refits failed,
//!   there are fewer than three groups, or the interval reaches the edge of the range; the
//!   reason is said. The interval is still given, clipped to the range, never wider than it.

use crate::numerics::fit::{Curve, FitOptions, FitResult, Law, fit};
use serde::Serialize;

/// Smallest α of the Mittag-Leffler and KWW laws' box (as in the fit).
const ALPHA_MIN: f64 = 0.02;

/// How far a parameter's value is settled by the data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Its 95 % interval lies inside the range the data resolve.
    Determined,
    /// The estimate sits on a bound of its box: a one-sided interval.
    AtBound,
    /// Not settled by the data (the reason is given).
    Undetermined,
}

impl Status {
    /// The word printed beside the value.
    pub fn word(self) -> &'static str {
        match self {
            Status::Determined => "determined",
            Status::AtBound => "at bound",
            Status::Undetermined => "undetermined",
        }
    }
}

/// One parameter's estimate, status and intervals (natural scale, clipped to its range).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamInterval {
    /// Name, as in [`Law::param_names`].
    pub name: &'static str,
    /// The fit of the full ensemble curve.
    pub value: f64,
    /// How far the data settle it.
    pub status: Status,
    /// The 68.27 % interval (one σ) `[lo, hi]`; for [`Status::AtBound`] one end is the bound.
    pub interval_68: [f64; 2],
    /// The 95.45 % interval (two σ).
    pub interval_95: [f64; 2],
    /// The range the data can resolve, `[lo, hi]` (±∞ for the densities).
    pub range: [f64; 2],
    /// The jackknife standard error on the interval's scale (ln τ for a time scale); `None`
    /// without refits.
    pub jackknife_se: Option<f64>,
    /// Held at a given value, not fitted (then the intervals are the value).
    pub fixed: bool,
    /// Why the parameter is undetermined or on a bound; `None` when determined.
    pub reason: Option<String>,
}

/// The intervals of one fitted law.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Intervals {
    /// The method, in words (for the output).
    pub method: String,
    /// Groups of realizations (the jackknife's n).
    pub groups: usize,
    /// Leave-one-out refits that failed or did not converge.
    pub refits_failed: usize,
    /// Per parameter, in the order of [`Law::param_names`].
    pub params: Vec<ParamInterval>,
}

/// One group of realizations over the bins of the curve: its mean curve and, per bin, its
/// realization count (NaN mean or 0 count where the group has no value in a bin).
#[derive(Debug, Clone, Copy)]
pub struct Group<'a> {
    /// The group's mean value in each bin.
    pub mean: &'a [f64],
    /// The group's realizations in each bin.
    pub count: &'a [f64],
}

/// Student's t quantile for `dof` degrees of freedom at the two-sided coverage of one σ
/// (`two = false`, 68.27 %) or two σ (`two = true`, 95.45 %), by bisection of the
/// regularized incomplete beta function (accurate to 1e-10).
pub fn student_t(dof: usize, two: bool) -> f64 {
    let p = if two {
        0.954_499_736_103_641_6
    } else {
        0.682_689_492_137_085_9
    };
    let nu = dof.max(1) as f64;
    // P(|T| ≤ x) = 1 − I_{ν/(ν+x²)}(ν/2, 1/2)
    let coverage = |x: f64| 1.0 - incomplete_beta(nu / (nu + x * x), nu / 2.0, 0.5);
    let (mut lo, mut hi) = (0.0, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if coverage(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The regularized incomplete beta function I_x(a, b) by its continued fraction (Lentz).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let tiny = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    d = if d.abs() < tiny { tiny } else { d };
    d = 1.0 / d;
    let mut f = d;
    for m in 1..400 {
        let m = f64::from(m);
        for step in 0..2 {
            let num = if step == 0 {
                m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
            } else {
                -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0))
            };
            d = 1.0 + num * d;
            d = if d.abs() < tiny { tiny } else { d };
            c = 1.0 + num / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    ln_front.exp() * f / a
}

/// ln Γ(x), x > 0 (Lanczos, g = 7; relative error ~1e-15). Not `mittag_leffler::gamma`:
/// the quantile needs Γ of ν/2 for any ν, and Γ itself overflows beyond x ≈ 171.
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = C[0];
    for (k, &c) in C.iter().enumerate().skip(1) {
        s += c / (x + k as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Whether parameter `name` of `law` is a time scale (its interval is taken on ln).
fn is_time_scale(law: Law, name: &str) -> bool {
    match law {
        Law::MittagLeffler | Law::Kww => name == "tau",
        Law::InverseLog => name == "tau" || name == "B",
    }
}

/// The range the data resolve for parameter `name`, given the fitted window `(t_first,
/// t_last)` and the fit's options.
fn resolvable_range(law: Law, name: &str, window: (f64, f64), options: &FitOptions) -> [f64; 2] {
    match (law, name) {
        (_, "tau") => [window.0 / 10.0, 10.0 * window.1],
        (Law::InverseLog, "B") => [1e-3, 1e3],
        (Law::MittagLeffler, "alpha") => [ALPHA_MIN, 1.0],
        (Law::Kww, "alpha") => [ALPHA_MIN, options.kww_alpha_max],
        _ => [f64::NEG_INFINITY, f64::INFINITY],
    }
}

/// The intervals of the parameters of `full` (the fit of `curve` with `options`), by the
/// delete-one-group jackknife over `groups` (see the module documentation). Groups without
/// any value are ignored. Bins are matched by index: every group's arrays have the curve's
/// length.
pub fn jackknife(
    law: Law,
    curve: &Curve,
    groups: &[Group],
    options: &FitOptions,
    full: &FitResult,
) -> Intervals {
    let groups: Vec<&Group> = groups
        .iter()
        .filter(|g| {
            g.mean
                .iter()
                .zip(g.count)
                .any(|(m, c)| m.is_finite() && *c > 0.0)
        })
        .collect();
    let n = groups.len();
    let names = law.param_names();
    let scale = |j: usize, v: f64| {
        if is_time_scale(law, names[j]) {
            v.ln()
        } else {
            v
        }
    };
    let unscale = |j: usize, v: f64| {
        if is_time_scale(law, names[j]) {
            v.exp()
        } else {
            v
        }
    };
    // the leave-one-out refits
    let mut refits: Vec<[f64; 4]> = Vec::new();
    let mut failed = 0;
    if n >= 3 && full.converged {
        let bins = curve.t.len();
        let total: Vec<(f64, f64)> = (0..bins)
            .map(|i| {
                groups.iter().fold((0.0, 0.0), |(s, w), g| {
                    if g.mean[i].is_finite() && g.count[i] > 0.0 {
                        (s + g.count[i] * g.mean[i], w + g.count[i])
                    } else {
                        (s, w)
                    }
                })
            })
            .collect();
        for k in 0..n {
            let (mut t, mut y, mut s) = (Vec::new(), Vec::new(), Vec::new());
            for i in 0..bins {
                let g = groups[k];
                let (sum, w) = if g.mean[i].is_finite() && g.count[i] > 0.0 {
                    (total[i].0 - g.count[i] * g.mean[i], total[i].1 - g.count[i])
                } else {
                    total[i]
                };
                if w > 0.0 && curve.sigma[i] > 0.0 && total[i].1 > 0.0 {
                    t.push(curve.t[i]);
                    y.push(sum / w);
                    // the standard error of a mean of w of the total[i].1 realizations
                    s.push(curve.sigma[i] * (total[i].1 / w).sqrt());
                }
            }
            let c = Curve {
                t: &t,
                y: &y,
                sigma: &s,
            };
            let o = FitOptions {
                start: Some(full.values()),
                ..options.clone()
            };
            match fit(law, &c, &o) {
                Ok(f) if f.converged => refits.push(f.values()),
                _ => failed += 1,
            }
        }
    }
    let m = refits.len();
    // n − 3 degrees of freedom: the jackknife's n − 1 less two, calibrated on synthetic
    // ensembles (worker/tests/fit_coverage.rs): at 8 groups the two-σ interval with n − 1
    // covered 89 %, with n − 3 91 %; at 16 groups both 95–96 %
    let dof = n.saturating_sub(3).max(1);
    let (t68, t95) = (student_t(dof, false), student_t(dof, true));
    let window = full.t_range;
    let too_many_failed = failed * 4 > n;
    let params = (0..4)
        .map(|j| {
            let p = &full.params[j];
            let range = resolvable_range(law, names[j], window, options);
            let clip = |v: f64| v.clamp(range[0], range[1]);
            if p.fixed {
                return ParamInterval {
                    name: names[j],
                    value: p.value,
                    status: Status::Determined,
                    interval_68: [p.value; 2],
                    interval_95: [p.value; 2],
                    range,
                    jackknife_se: None,
                    fixed: true,
                    reason: Some("held at the given value".into()),
                };
            }
            let se = (m >= 2).then(|| {
                let v: Vec<f64> = refits.iter().map(|r| scale(j, r[j])).collect();
                let mean = v.iter().sum::<f64>() / m as f64;
                ((m as f64 - 1.0) / m as f64 * v.iter().map(|x| (x - mean).powi(2)).sum::<f64>())
                    .sqrt()
            });
            // centred at the full fit (centring at the jackknife's bias-corrected estimate
            // covered less: 84 % for 95.45 % at 8 groups)
            let centre = scale(j, p.value);
            let two_sided = |q: f64| match se {
                Some(se) if se.is_finite() && centre.is_finite() => [
                    clip(unscale(j, centre - q * se)),
                    clip(unscale(j, centre + q * se)),
                ],
                _ => [range[0], range[1]],
            };
            let (mut i68, mut i95) = (two_sided(t68), two_sided(t95));
            let undetermined = |why: String, i68, i95| ParamInterval {
                name: names[j],
                value: p.value,
                status: Status::Undetermined,
                interval_68: i68,
                interval_95: i95,
                range,
                jackknife_se: se,
                fixed: false,
                reason: Some(why),
            };
            if !full.converged {
                return undetermined("the fit did not converge".into(), i68, i95);
            }
            if n < 3 {
                return undetermined(
                    format!("{n} group(s) of realizations: at least 3 are needed for an interval"),
                    [range[0], range[1]],
                    [range[0], range[1]],
                );
            }
            if too_many_failed || se.is_none() {
                return undetermined(
                    format!("{failed} of {n} leave-one-out refits failed"),
                    [range[0], range[1]],
                    [range[0], range[1]],
                );
            }
            if !p.value.is_finite() {
                return undetermined("the estimate is not finite".into(), i68, i95);
            }
            if !p.determined && p.at_bound.is_none() {
                // the fit's own verdict (a time scale beyond the data, a singular covariance)
                return undetermined(
                    p.reason
                        .clone()
                        .unwrap_or_else(|| "the fit leaves it undetermined".into()),
                    i68,
                    i95,
                );
            }
            if let Some(bound) = p.at_bound {
                // one-sided: from the bound inwards
                let upper = bound >= p.value - 1e-12
                    && (bound - range[1]).abs() <= (bound - range[0]).abs();
                if upper {
                    i68[1] = bound;
                    i95[1] = bound;
                } else {
                    i68[0] = bound;
                    i95[0] = bound;
                }
                let far = if upper { i95[0] } else { i95[1] };
                if far <= range[0] || far >= range[1] {
                    return undetermined(
                        format!(
                            "on its bound {bound}, and the interval reaches the other end of \
                             the range [{}, {}]",
                            range[0], range[1]
                        ),
                        i68,
                        i95,
                    );
                }
                return ParamInterval {
                    name: names[j],
                    value: p.value,
                    status: Status::AtBound,
                    interval_68: i68,
                    interval_95: i95,
                    range,
                    jackknife_se: se,
                    fixed: false,
                    reason: Some(format!(
                        "the estimate is on the bound {bound}: a one-sided interval"
                    )),
                };
            }
            // a two-sided interval that reaches an edge of the resolvable range (the upper
            // end of α's box is a value like any other: α = 1 is the exponential)
            let alpha_top = names[j] == "alpha" && law != Law::InverseLog;
            let reaches_low = i95[0] <= range[0];
            let reaches_high = i95[1] >= range[1] && !alpha_top;
            if reaches_low || reaches_high {
                return undetermined(
                    format!(
                        "the 95 % interval reaches the edge of the range the data resolve \
                         [{:.4}, {:.4}]",
                        range[0], range[1]
                    ),
                    i68,
                    i95,
                );
            }
            ParamInterval {
                name: names[j],
                value: p.value,
                status: Status::Determined,
                interval_68: i68,
                interval_95: i95,
                range,
                jackknife_se: se,
                fixed: false,
                reason: None,
            }
        })
        .collect();
    Intervals {
        method: format!(
            "jackknife over {n} groups of realizations: the ensemble-mean curve refitted with \
             one group left out"
        ),
        groups: n,
        refits_failed: failed,
        params,
    }
}

/// `name = value [lo, hi] (68 %), [lo, hi] (95 %)` with the status's word where it is not
/// "determined", to the digits the 68 % interval supports: the text form of one parameter.
pub fn describe(p: &ParamInterval) -> String {
    let [lo, hi] = p.interval_68;
    let [lo2, hi2] = p.interval_95;
    let width = (hi - lo).abs();
    let digits = if width.is_finite() && width > 0.0 {
        (1 - (width / 2.0).log10().floor() as i32).clamp(0, 10) as usize
    } else {
        4
    };
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        }
    };
    match p.status {
        _ if p.fixed => format!("{} = {} (fixed)", p.name, f(p.value)),
        Status::Determined => format!(
            "{} = {} [{}, {}] (68 %), [{}, {}] (95 %)",
            p.name,
            f(p.value),
            f(lo),
            f(hi),
            f(lo2),
            f(hi2)
        ),
        Status::AtBound => {
            if (hi - p.value).abs() <= (p.value - lo).abs() {
                format!(
                    "{} ≥ {} (68 %), ≥ {} (95 %) (at bound {})",
                    p.name,
                    f(lo),
                    f(lo2),
                    f(p.value)
                )
            } else {
                format!(
                    "{} ≤ {} (68 %), ≤ {} (95 %) (at bound {})",
                    p.name,
                    f(hi),
                    f(hi2),
                    f(p.value)
                )
            }
        }
        Status::Undetermined => format!(
            "{} undetermined ({}; fit {}, 95 % [{}, {}])",
            p.name,
            p.reason.as_deref().unwrap_or("not settled by the data"),
            significant(p.value),
            significant(lo2),
            significant(hi2)
        ),
    }
}

/// `v` to four significant digits (±∞ as such).
fn significant(v: f64) -> String {
    if !v.is_finite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    if v.abs() >= 1e6 || v.abs() < 1e-4 {
        format!("{v:.3e}")
    } else {
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_quantiles_match_the_tables() {
        // two-sided 95.45 % and 68.27 % quantiles (one and two σ of the normal for large ν)
        assert!((student_t(1_000_000, true) - 2.0).abs() < 1e-3);
        assert!((student_t(1_000_000, false) - 1.0).abs() < 1e-3);
        // ν = 1 is Cauchy: P(|T| ≤ x) = 2 atan(x)/π
        let x = student_t(1, false);
        assert!((2.0 * x.atan() / std::f64::consts::PI - 0.682_689_492).abs() < 1e-8);
        // ν = 7, 95 % two-sided of the tables is 2.365; ours is at 95.45 %: a little above
        let x = student_t(7, true);
        assert!(x > 2.365 && x < 2.55, "{x}");
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
    }
}
