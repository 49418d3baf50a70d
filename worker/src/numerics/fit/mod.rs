//! Weighted nonlinear least-squares fits of relaxation laws to ensemble curves
//! (docs/analyses.md#relaxation-law-fits, docs/analyses.md#fit-uncertainties-and-statuses).
//!
//! A curve is a set of points (tᵢ, yᵢ, σᵢ) with σᵢ the standard error of the ensemble mean in
//! bin i. Three laws are fitted, each with four parameters:
//!
//! | [`Law`] | ρ(t) | parameters (natural scale) |
//! |---|---|---|
//! | `MittagLeffler` | ρ∞ − Δρ·E_α(−(t/τ)^α) | ρ∞, Δρ, τ > 0, 0.02 ≤ α ≤ 1 |
//! | `Kww` | ρ∞ − Δρ·exp(−(t/τ)^α) | ρ∞, Δρ, τ > 0, 0.02 ≤ α ≤ `kww_alpha_max` |
//! | `InverseLog` | ρ∞ + (ρ₀ − ρ∞)/(1 + B ln(1 + t/τ)) | ρ∞, ρ₀, B > 0, τ > 0 |
//!
//! Method: χ² = Σ ((yᵢ − f(tᵢ))/σᵢ)² is minimised by Levenberg–Marquardt on an unconstrained
//! reparametrisation (ln τ, ln B), α bounded as a box constraint with an active set (a
//! parameter on its bound with the gradient pointing out is held there). Derivatives are
//! analytic for KWW and the inverse log law; for the Mittag-Leffler law they are central
//! differences of [`ml_neg`](crate::numerics::mittag_leffler::ml_neg) (relative step 10⁻⁵ in x,
//! absolute 10⁻⁵ in α, one-sided at α = 1), accurate to ~10⁻⁹ given an E_α accurate to ~10⁻¹⁴.
//!
//! Start values come from the data alone: every law is linear in its first two parameters, so
//! on a grid of the other two (τ three per decade from a hundredth of the first time to ten
//! times the last, α in steps of 0.1; for the inverse law B three per decade over 10⁻²…10²) the
//! linear pair is solved exactly (variable projection) on at most 64 of the points, and the
//! best grid point starts the iteration.
//!
//! Uncertainties: the covariance is C = (JᵀWJ)⁻¹ with J the Jacobian on the natural scale at
//! the minimum and W = diag(1/σᵢ²). It is **not** scaled by χ²/dof. A parameter that ends on
//! a bound of its box (α at 0.02 or at its upper bound, ln τ or ln B at the edge of its box) is
//! held there: it is marked [`Param::at_bound`], gets no covariance standard error (NaN), and C
//! is the covariance of the other parameters with it fixed (its row and column are zero).
//!
//! Fixed parameters ([`FitOptions::fixed`]) get a box of zero width and the solver holds them,
//! the start-value grid takes only their value, and they count neither in the degrees of
//! freedom nor in k of the AIC; the window is `from ≤ t ≤ to`.
//!
//! χ² and AIC: χ² = Σ rᵢ²/σᵢ² and AIC = χ² + 2k (k free parameters, 4 unless some are fixed)
//! treat the points as independent. That holds for independent points with known σᵢ (then
//! χ²/dof ≈ 1 ± √(2/dof) checks the law and
//! AIC compares laws on the same points). The bins of one **ensemble curve** are not
//! independent (every realization contributes to all of them), and there χ²/dof scatters far
//! more than √(2/dof) from run to run (0.5–2.1 measured for exact runs): it is the objective
//! the fit minimises, not a goodness of fit, and AIC differences are not likelihood ratios.
//!
//! Undetermined parameters: a curve that has not relaxed enough is reported, not fitted
//! silently. A parameter is marked undetermined (with a reason) when the covariance is
//! numerically singular (then all are), when its relative standard error exceeds
//! [`FitOptions::max_relative_stderr`], or, for the time scale, when the fitted law lies
//! beyond the data: τ > last time (Mittag-Leffler, KWW), or the time of half change
//! τ(e^{1/B} − 1) > last time (inverse log). [`FitResult::determined`] is false if any is.

// Index loops read like the formulas for 4×4 systems; negated comparisons are deliberate: a NaN
// must fail every acceptance test.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod law;
mod solver;

use crate::numerics::linalg::spd_inverse;
use crate::numerics::mittag_leffler::ml_neg;
pub use law::Law;
use law::{ALPHA_MIN, K, ML_ALPHA_MAX, Model};
use serde::Serialize;
use solver::{
    Iteration, Lm, Points, levenberg_marquardt, normal_equations, solver_bounds, start_values,
};

/// An ensemble curve: times tᵢ ≥ 0, mean values yᵢ and their standard errors σᵢ > 0, all of
/// the same length. Order does not matter.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    /// Times tᵢ (any unit; τ comes out in the same unit).
    pub t: &'a [f64],
    /// Ensemble means yᵢ.
    pub y: &'a [f64],
    /// Standard errors of the means σᵢ > 0 (the weights are 1/σᵢ²).
    pub sigma: &'a [f64],
}

/// The numerical knobs of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Fit window: only points with t ≥ `from` are used. Default 0 (all points).
    pub from: f64,
    /// … and t ≤ `to`. Default ∞ (all points).
    pub to: f64,
    /// Iteration limit of Levenberg–Marquardt. Default 200.
    pub max_iterations: usize,
    /// Convergence: the predicted decrease of χ² by a further Gauss–Newton step (the
    /// "estimated distance to minimum" gᵀA⁻¹g over the parameters not held on a bound) below
    /// this, or an accepted step that lowers χ² by less than a tenth of it. Default 10⁻⁸ (χ²
    /// units; a 1σ shift of one parameter changes χ² by 1).
    pub tolerance: f64,
    /// A parameter whose standard error exceeds this fraction of its magnitude is
    /// undetermined. Default 1.
    pub max_relative_stderr: f64,
    /// Upper bound of α for KWW (compressed exponentials have α > 1). Default 1.5.
    pub kww_alpha_max: f64,
    /// Start values on the natural scale, in the order of [`Law::param_names`], instead of the
    /// grid search. Default `None`.
    pub start: Option<[f64; 4]>,
    /// Parameters held at a given value (natural scale, order of [`Law::param_names`]) instead
    /// of fitted: `Some(v)` fixes that parameter at v. A fixed parameter has no standard error,
    /// is marked [`Param::fixed`], and does not count in the degrees of freedom or the AIC.
    /// Fixing α (or τ) and refitting traces the χ² profile along it, which shows how the
    /// fitted parameters trade off against each other. Default: none fixed.
    pub fixed: [Option<f64>; 4],
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            from: 0.0,
            to: f64::INFINITY,
            max_iterations: 200,
            tolerance: 1e-8,
            max_relative_stderr: 1.0,
            kww_alpha_max: 1.5,
            start: None,
            fixed: [None; 4],
        }
    }
}

/// One fitted parameter, on the natural scale.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Param {
    /// Name, as in [`Law::param_names`].
    pub name: &'static str,
    /// Best-fit value.
    pub value: f64,
    /// Standard error √C_jj from the unscaled covariance; NaN if the covariance is singular or
    /// the parameter is held on a bound.
    pub stderr: f64,
    /// The bound (natural scale) the parameter sits on, if the fit ended there; it then has no
    /// covariance standard error.
    pub at_bound: Option<f64>,
    /// Whether the parameter was held at a given value ([`FitOptions::fixed`]), not fitted; it
    /// then has no standard error.
    pub fixed: bool,
    /// False if the data do not determine this parameter (see the module documentation).
    pub determined: bool,
    /// Why the parameter is undetermined, or a remark (e.g. at its bound); `None` otherwise.
    pub reason: Option<String>,
}

/// The outcome of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitResult {
    /// The law fitted.
    pub law: Law,
    /// The four parameters, in the order of [`Law::param_names`].
    pub params: Vec<Param>,
    /// Covariance of the parameters (natural scale, unscaled), `None` if singular; rows and
    /// columns of parameters held on a bound are zero.
    pub covariance: Option<[[f64; 4]; 4]>,
    /// χ² = Σ ((yᵢ − f(tᵢ))/σᵢ)² at the minimum (the points taken as independent; see the
    /// module documentation: not a goodness of fit for the correlated bins of an ensemble).
    pub chi2: f64,
    /// Degrees of freedom: points minus free (not fixed) parameters.
    pub dof: usize,
    /// χ²/dof (≈ 1 ± √(2/dof) only for independent points with the right σᵢ).
    pub chi2_per_dof: f64,
    /// Akaike information criterion χ² + 2k, k the free parameters (4 unless some are fixed;
    /// same proviso as `chi2`).
    pub aic: f64,
    /// Whether the iteration met [`FitOptions::tolerance`] within the iteration limit.
    pub converged: bool,
    /// Levenberg–Marquardt iterations taken (Jacobian evaluations).
    pub iterations: usize,
    /// Points in the fit window.
    pub n_points: usize,
    /// Window actually used: first and last time.
    pub t_range: (f64, f64),
    /// True if every parameter is determined and the covariance is regular.
    pub determined: bool,
    /// Remarks: undetermined parameters and why, bounds reached, no convergence.
    pub notes: Vec<String>,
}

impl FitResult {
    /// The parameter values in the order of [`Law::param_names`].
    pub fn values(&self) -> [f64; 4] {
        std::array::from_fn(|j| self.params[j].value)
    }

    /// The parameter called `name`, if the law has one.
    pub fn param(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The fitted law at time t.
    pub fn evaluate(&self, t: f64) -> f64 {
        evaluate(self.law, &self.values(), t)
    }
}

/// Why a curve cannot be fitted at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// t, y and σ differ in length.
    #[error("curve arrays differ in length: t {t}, y {y}, sigma {sigma}")]
    LengthMismatch {
        /// Length of t.
        t: usize,
        /// Length of y.
        y: usize,
        /// Length of σ.
        sigma: usize,
    },
    /// A point has a non-finite or negative time, a non-finite value, or σ not positive.
    #[error("point {index} is invalid: t = {t}, y = {y}, sigma = {sigma}")]
    InvalidPoint {
        /// Index of the point in the curve.
        index: usize,
        /// Its time.
        t: f64,
        /// Its value.
        y: f64,
        /// Its standard error.
        sigma: f64,
    },
    /// Fewer than 5 points in the fit window (4 parameters need at least one dof).
    #[error("{n} points in the fit window ({from} ≤ t ≤ {to}); at least 5 are needed")]
    TooFewPoints {
        /// Points in the window.
        n: usize,
        /// The window's start.
        from: f64,
        /// The window's end.
        to: f64,
    },
    /// The window holds no positive time (a time scale cannot be fitted).
    #[error("no positive time in the fit window")]
    NoPositiveTime,
    /// No start value gave a finite χ² (e.g. the E_α(−x) evaluator returned NaN).
    #[error("no start value gives a finite chi2")]
    NoStart,
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOptions(String),
}

/// The law with natural parameters `params` (order of [`Law::param_names`]) at time t ≥ 0.
pub fn evaluate(law: Law, params: &[f64; 4], t: f64) -> f64 {
    let model = Model {
        law,
        alpha_max: f64::INFINITY,
        ml: &ml_neg,
    };
    model.value(params, t)
}

/// Fit `law` to `curve` by weighted least squares; E_α(−x) from
/// [`ml_neg`](crate::numerics::mittag_leffler::ml_neg).
pub fn fit(law: Law, curve: &Curve, options: &FitOptions) -> Result<FitResult, FitError> {
    fit_with_ml(law, curve, options, &ml_neg)
}

/// [`fit`] with a caller-supplied evaluator `ml(α, x)` = E_α(−x) (0 < α ≤ 1, x ≥ 0), for
/// cross-checks against a reference implementation. Only the Mittag-Leffler law uses it.
pub fn fit_with_ml(
    law: Law,
    curve: &Curve,
    options: &FitOptions,
    ml: &dyn Fn(f64, f64) -> f64,
) -> Result<FitResult, FitError> {
    let points = window(curve, options)?;
    check_options(law, options)?;
    let model = Model {
        law,
        alpha_max: alpha_max(law, options),
        ml,
    };
    let mut q_start = match options.start {
        Some(q) => q,
        None => start_values(&model, &points, &options.fixed).ok_or(FitError::NoStart)?,
    };
    let (t_lo, t_hi) = points.positive_range();
    let mut bounds = solver_bounds(&model, t_lo, t_hi);
    for (j, v) in options.fixed.iter().enumerate() {
        if let Some(v) = *v {
            q_start[j] = v;
            // a box of zero width; the solver also holds it out of every step
            let s = model.solver(&q_start)[j];
            bounds[j] = (s, s);
        }
    }
    let mut p = model.solver(&q_start);
    for j in 0..K {
        p[j] = p[j].clamp(bounds[j].0, bounds[j].1);
    }
    let iteration = Iteration {
        fixed: options.fixed,
        max_iterations: options.max_iterations,
        tolerance: options.tolerance,
    };
    let lm = levenberg_marquardt(&model, &points, p, &bounds, &iteration);
    if !lm.chi2.is_finite() {
        return Err(FitError::NoStart);
    }
    Ok(assess(&model, &points, &lm, &bounds, options))
}

fn window(curve: &Curve, options: &FitOptions) -> Result<Points, FitError> {
    let (t, y, s) = (curve.t, curve.y, curve.sigma);
    if t.len() != y.len() || t.len() != s.len() {
        return Err(FitError::LengthMismatch {
            t: t.len(),
            y: y.len(),
            sigma: s.len(),
        });
    }
    if !options.from.is_finite() {
        return Err(FitError::InvalidOptions("from must be finite".into()));
    }
    if !(options.to >= options.from) {
        return Err(FitError::InvalidOptions("to must not be below from".into()));
    }
    let mut points = Points {
        t: Vec::new(),
        y: Vec::new(),
        w: Vec::new(),
    };
    for i in 0..t.len() {
        let ok = t[i].is_finite() && t[i] >= 0.0 && y[i].is_finite();
        let ok = ok && s[i].is_finite() && s[i] > 0.0;
        if !ok {
            return Err(FitError::InvalidPoint {
                index: i,
                t: t[i],
                y: y[i],
                sigma: s[i],
            });
        }
        if t[i] >= options.from && t[i] <= options.to {
            points.t.push(t[i]);
            points.y.push(y[i]);
            points.w.push(1.0 / s[i]);
        }
    }
    if points.len() < K + 1 {
        return Err(FitError::TooFewPoints {
            n: points.len(),
            from: options.from,
            to: options.to,
        });
    }
    if !points.t.iter().any(|&t| t > 0.0) {
        return Err(FitError::NoPositiveTime);
    }
    Ok(points)
}

/// The upper bound of α for `law`.
fn alpha_max(law: Law, options: &FitOptions) -> f64 {
    match law {
        Law::Kww => options.kww_alpha_max,
        _ => ML_ALPHA_MAX,
    }
}

/// Whether `options` are valid for fitting `law` (what [`fit`] checks before it starts):
/// `kww_alpha_max` above 0.02, a positive tolerance, and fixed values inside the law's
/// domain — finite, τ and B positive, α within [0.02, the law's upper bound].
pub fn check_options(law: Law, options: &FitOptions) -> Result<(), FitError> {
    if !(options.kww_alpha_max > ALPHA_MIN && options.kww_alpha_max.is_finite()) {
        return Err(FitError::InvalidOptions(
            "kww_alpha_max must exceed 0.02".into(),
        ));
    }
    if !(options.tolerance > 0.0) {
        return Err(FitError::InvalidOptions(
            "tolerance must be positive".into(),
        ));
    }
    let alpha_max = alpha_max(law, options);
    for (j, v) in options.fixed.iter().enumerate() {
        let Some(v) = *v else { continue };
        if !v.is_finite() {
            return Err(FitError::InvalidOptions(
                "a fixed parameter must be finite".into(),
            ));
        }
        let positive = match law {
            Law::MittagLeffler | Law::Kww => j == 2,
            Law::InverseLog => j >= 2,
        };
        if positive && v <= 0.0 {
            return Err(FitError::InvalidOptions(format!(
                "a fixed {} = {v} is not positive (it must be > 0)",
                law.param_names()[j]
            )));
        }
        let is_alpha = matches!(law, Law::MittagLeffler | Law::Kww) && j == 3;
        if is_alpha && !(ALPHA_MIN..=alpha_max).contains(&v) {
            return Err(FitError::InvalidOptions(format!(
                "a fixed alpha = {v} lies outside this law's range of alpha, [{ALPHA_MIN}, {alpha_max}]"
            )));
        }
    }
    Ok(())
}

/// Covariance, standard errors, and the undetermined checks.
fn assess(
    model: &Model,
    points: &Points,
    lm: &Lm,
    bounds: &[(f64, f64); K],
    options: &FitOptions,
) -> FitResult {
    let q = model.natural(&lm.p);
    let (mut a, _, chi2) = normal_equations(model, points, &q);
    let names = model.law.param_names();
    // parameters held on a bound of the box, or fixed by the caller: fixed for the covariance
    // of the others
    let fixed: [bool; K] = std::array::from_fn(|j| options.fixed[j].is_some());
    let held: [Option<f64>; K] = std::array::from_fn(|j| {
        let (lo, hi) = bounds[j];
        let tol = 1e-9 * (1.0 + lm.p[j].abs());
        let on = if lm.p[j] <= lo + tol {
            Some(lo)
        } else if lm.p[j] >= hi - tol {
            Some(hi)
        } else {
            None
        };
        on.map(|b| {
            let mut p = lm.p;
            p[j] = b;
            model.natural(&p)[j]
        })
    });
    for j in 0..K {
        if held[j].is_some() {
            for k in 0..K {
                a[j][k] = 0.0;
                a[k][j] = 0.0;
            }
            a[j][j] = 1.0;
        }
    }
    let covariance = spd_inverse(&a, 1e-13).map(|mut c| {
        for j in 0..K {
            if held[j].is_some() {
                c[j][j] = 0.0;
            }
        }
        c
    });
    let mut notes = Vec::new();
    let mut params: Vec<Param> = (0..K)
        .map(|j| Param {
            name: names[j],
            // a fixed value as given (exp(ln τ) may differ from τ in its last bit)
            value: if fixed[j] {
                options.fixed[j].unwrap_or(q[j])
            } else {
                q[j]
            },
            stderr: match (held[j], covariance) {
                (None, Some(c)) => c[j][j].max(0.0).sqrt(),
                _ => f64::NAN,
            },
            at_bound: if fixed[j] { None } else { held[j] },
            fixed: fixed[j],
            determined: true,
            reason: None,
        })
        .collect();
    let mut undetermined = |param: &mut Param, why: String| {
        if param.determined {
            param.determined = false;
            param.reason = Some(why.clone());
        }
        notes.push(format!("{} undetermined: {why}", param.name));
    };
    if covariance.is_none() {
        for param in &mut params {
            undetermined(
                param,
                "covariance matrix is singular (parameters degenerate)".into(),
            );
        }
    } else {
        for param in params
            .iter_mut()
            .filter(|p| p.at_bound.is_none() && !p.fixed)
        {
            let rel = param.stderr / param.value.abs();
            if !(rel <= options.max_relative_stderr) {
                let why = format!(
                    "relative standard error {rel:.3} exceeds {}",
                    options.max_relative_stderr
                );
                undetermined(param, why);
            }
        }
    }
    let (_, t_last) = points.positive_range();
    let it = model.tau_index();
    match model.law {
        _ if fixed[it] => {}
        Law::MittagLeffler | Law::Kww => {
            if q[it] > t_last {
                let why = format!("tau = {:.4e} lies beyond the last time {t_last:.4e}", q[it]);
                undetermined(&mut params[it], why);
            }
        }
        Law::InverseLog => {
            let half = model.half_time(&q);
            if !(half <= t_last) {
                let why = format!(
                    "the law's half change, at t = {half:.4e}, lies beyond the last time {t_last:.4e}"
                );
                undetermined(&mut params[it], why);
            }
        }
    }
    for param in &mut params {
        if param.fixed {
            let note = format!("{} fixed at {} (not fitted)", param.name, param.value);
            param.reason = Some(note.clone());
            notes.push(note);
        }
        if let Some(bound) = param.at_bound {
            let note = format!(
                "{} at its bound {bound} (held there: no covariance standard error)",
                param.name
            );
            if param.reason.is_none() {
                param.reason = Some(note.clone());
            }
            notes.push(note);
        }
    }
    if !lm.converged {
        notes.push(format!("not converged after {} iterations", lm.iterations));
    }
    let free = K - fixed.iter().filter(|&&f| f).count();
    let dof = points.len() - free;
    let determined = covariance.is_some() && params.iter().all(|p| p.determined);
    FitResult {
        law: model.law,
        params,
        covariance,
        chi2,
        dof,
        chi2_per_dof: chi2 / dof as f64,
        aic: chi2 + 2.0 * free as f64,
        converged: lm.converged,
        iterations: lm.iterations,
        n_points: points.len(),
        t_range: (
            points.t.iter().copied().fold(f64::INFINITY, f64::min),
            t_last,
        ),
        determined,
        notes,
    }
}
