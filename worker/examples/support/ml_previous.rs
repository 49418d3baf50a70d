//! The previous version (commit 927d775) of `worker::numerics::mittag_leffler`, kept unchanged
//! for `ml_bench` only, to time the old and the new composite side by side in one run. Its
//! documentation below is that of the old code (its accuracy claims do not hold at the edges
//! of the domain: see the current module).
//!
//! The Mittag-Leffler function E_α(−x) on the negative real axis, 0 < α ≤ 1, x ≥ 0, and the
//! Mittag-Leffler waiting-time law built on it (survival, CDF, density).
//!
//! # Method
//!
//! With t = x^(1/α), three methods are combined by where each is accurate (the regions were
//! checked against 45-digit mpmath values, `worker/tests/data/ml_reference.csv`):
//!
//! * **power series** Σ_{k≥0} (−x)^k / Γ(αk + β). Its terms grow to ≈ e^t before they decay,
//!   so the rounding error is ≈ ε·E_α(x)/E_α(−x): used for t ≤ 1.6 (and x ≤ 0.55 when α < 1/2;
//!   the sum of the absolute
//!   values of the terms is tracked and the series is refused when it exceeds
//!   [`SERIES_MAX_GROWTH`] times the result), and only while ≤ [`SERIES_MAX_TERMS`] terms
//!   suffice (small α and x ≳ 0.5 would need hundreds).
//! * **asymptotic expansion** Σ_{k≥1} (−1)^(k+1) x^(−k) / Γ(β − αk), truncated once two
//!   consecutive terms are below 1e-17 of the sum. Its terms reach their smallest size
//!   ≈ e^(−t) at k ≈ t/α, so it is used for large t (t − ln(x·Γ(1−α)) ≥ ≈ 36, and x ≥ 1.8; see
//!   [`asymptotic_is_accurate`]) and only while ≤ [`ASYMP_MAX_TERMS`] terms suffice.
//! * **quadrature** in between, of the Laplace representation
//!   E_α(−t^α) = ∫_0^∞ e^(−rt) K_α(r) dr with the spectral density
//!   K_α(r) = (sin απ/π) r^(α−1)/(r^(2α) + 2r^α cos απ + 1), written in ζ = α ln r:
//!     E_α(−x) = ∫_{−∞}^{∞} exp(−e^((ζ + ln x)/α)) · (sin απ/(απ)) / (2 cosh ζ + 2 cos απ) dζ.
//!   All contributions are positive (no cancellation). Trapezoidal rule after a sinh map:
//!   for α < 0.78 centred on the cut-off ζ = −ln x with scale α (one exp per node, the
//!   cut-off factor tabulated), for α ≥ 0.78 centred on the kernel's peak ζ = 0 with scale
//!   π(1−α), because the kernel tends to δ(ζ) as α → 1 (its poles ζ = ±iπ(1−α) approach the
//!   axis). See [`methods::quadrature`].
//!
//! α = 1 is e^(−x) exactly. For x = 0 the value is 1. The result is clamped to [0, 1].
//!
//! E_{α,α}(−x) = −α·dE_α(−x)/dx (for the density) uses the same three methods, the
//! quadrature as E_{α,α}(−x) = (1/x)∫_0^1 y e^(−y) dv.

use std::f64::consts::PI;
use std::sync::LazyLock;

/// Largest number of terms the power series may use before it is refused.
pub const SERIES_MAX_TERMS: usize = 64;
/// The series is refused when Σ|terms| exceeds this multiple of |sum| (cancellation).
pub const SERIES_MAX_GROWTH: f64 = 20.0;
/// Largest number of terms the asymptotic expansion may use before it is refused.
pub const ASYMP_MAX_TERMS: usize = 64;

// ------------------------------------------------------------------------------------------
// Gamma function
// ------------------------------------------------------------------------------------------

/// Taylor coefficients of 1/Γ(1+f) about f = 0 (used on |f| ≤ 1/2; the omitted terms are
/// below 3e-22 there).
const RG1: [f64; 23] = [
    1.0,
    0.577_215_664_901_532_9,
    -0.655_878_071_520_253_9,
    -0.042_002_635_034_095_24,
    0.166_538_611_382_291_48,
    -0.042_197_734_555_544_33,
    -0.009_621_971_527_876_973,
    0.007_218_943_246_663_1,
    -0.001_165_167_591_859_065_2,
    -0.000_215_241_674_114_950_98,
    0.000_128_050_282_388_116_2,
    -2.013_485_478_078_824e-5,
    -1.250_493_482_142_670_6e-6,
    1.133_027_231_981_696e-6,
    -2.056_338_416_977_607e-7,
    6.116_095_104_481_416e-9,
    5.002_007_644_469_223e-9,
    -1.181_274_570_487_02e-9,
    1.043_426_711_691_100_5e-10,
    7.782_263_439_905_071e-12,
    -3.696_805_618_642_206e-12,
    5.100_370_287_454_476e-13,
    -2.058_326_053_566_506_6e-14,
];

/// 1/Γ(1+f) for |f| ≤ 1/2 (Estrin's scheme: short dependency chains).
#[inline(always)]
fn rgamma1p_small(f: f64) -> f64 {
    let c = &RG1;
    let f2 = f * f;
    let f4 = f2 * f2;
    let f8 = f4 * f4;
    let f16 = f8 * f8;
    let p = |i: usize| c[i + 1] * f + c[i];
    let q0 = p(2) * f2 + p(0);
    let q1 = p(6) * f2 + p(4);
    let q2 = p(10) * f2 + p(8);
    let q3 = p(14) * f2 + p(12);
    let q4 = p(18) * f2 + p(16);
    let q5 = c[22] * f2 + p(20);
    let r0 = q1 * f4 + q0;
    let r1 = q3 * f4 + q2;
    let r2 = q5 * f4 + q4;
    let s0 = r1 * f8 + r0;
    r2 * f16 + s0
}

/// B_2n / (2n(2n−1)), n = 1..8 (Stirling series of ln Γ).
const STIRLING: [f64; 8] = [
    0.083_333_333_333_333_33,
    -0.002_777_777_777_777_778,
    0.000_793_650_793_650_793_7,
    -0.000_595_238_095_238_095_3,
    0.000_841_750_841_750_841_7,
    -0.001_917_526_917_526_917_6,
    0.006_410_256_410_256_41,
    -0.029_550_653_594_771_242,
];

/// Γ(z) for z ≥ 15 by Stirling's series (relative error a few ulp; ∞ beyond ≈ 171.6).
fn gamma_stirling(z: f64) -> f64 {
    let r = 1.0 / z;
    let r2 = r * r;
    let mut s = STIRLING[7];
    for c in STIRLING[..7].iter().rev() {
        s = s * r2 + *c;
    }
    s *= r;
    // z^(z−1/2) e^(−z), split in two halves so that it does not overflow before Γ does.
    let p = z.powf(0.5 * (z - 0.5));
    (2.0 * PI).sqrt() * p * (p * (-z).exp()) * s.exp()
}

/// Number of factors above which [`rgamma`] switches from the recurrence to Stirling.
const RECURRENCE_MAX: i64 = 14;

/// 1/Γ(z) for real z (an entire function: 0 at z = 0, −1, −2, …). Relative error ≲ 1e-15
/// for |z| ≲ 15 (recurrence from a Taylor polynomial on [1/2, 3/2]) and a few ulp beyond
/// (Stirling's series, with reflection for z < 0).
#[inline]
pub fn rgamma(z: f64) -> f64 {
    let n = z.round();
    let f = z - n; // |f| ≤ 1/2, z = 1 + f + (n − 1)
    let m = n as i64 - 1;
    if m >= 0 {
        if m <= RECURRENCE_MAX {
            // Γ(1+f+m) = Γ(1+f) (1+f)(2+f)…(m+f)
            let mut prod = 1.0;
            let mut j = 1.0;
            for _ in 0..m {
                prod *= j + f;
                j += 1.0;
            }
            rgamma1p_small(f) / prod
        } else {
            1.0 / gamma_stirling(z)
        }
    } else {
        let m = -m; // z = 1 + f − m, m ≥ 1
        if m <= RECURRENCE_MAX {
            // 1/Γ(1+f−m) = f(f−1)…(f−m+1) / Γ(1+f)
            let mut prod = f;
            let mut j = 1.0;
            for _ in 1..m {
                prod *= f - j;
                j += 1.0;
            }
            rgamma1p_small(f) * prod
        } else {
            // 1/Γ(z) = Γ(1−z) sin(πz)/π, sin(πz) = (−1)^n sin(πf)
            let s = (PI * f).sin();
            let s = if (n as i64) & 1 == 0 { s } else { -s };
            gamma_stirling(1.0 - z) * s / PI
        }
    }
}

/// Γ(z) for real z (±∞ at the poles z = 0, −1, −2, …; ∞ beyond ≈ 171.6). Relative error
/// ≲ 1e-15 for |z| ≤ 15, a few ulp (Stirling's series) for larger z.
pub fn gamma(z: f64) -> f64 {
    if z >= 15.0 {
        gamma_stirling(z)
    } else {
        1.0 / rgamma(z)
    }
}

// ------------------------------------------------------------------------------------------
// Individual methods
// ------------------------------------------------------------------------------------------

/// The individual methods the composite [`ml_neg`] is made of, each usable alone (for
/// speed/accuracy comparisons). Each returns `None` where it knows itself to be inaccurate
/// (see the module documentation), except [`methods::quadrature`], which always answers.
pub mod methods {
    use super::*;

    /// Power series of E_α(−x) = Σ_{k≥0} (−x)^k/Γ(αk+1); `None` when it needs more than
    /// [`SERIES_MAX_TERMS`] terms or cancels by more than [`SERIES_MAX_GROWTH`].
    pub fn series(alpha: f64, x: f64) -> Option<f64> {
        series_beta(alpha, 1.0, x, SERIES_MAX_TERMS, SERIES_MAX_GROWTH)
    }

    /// Power series with no limit on growth (up to 400 terms): shows where cancellation
    /// ruins it. `None` only when 400 terms do not converge.
    pub fn series_unchecked(alpha: f64, x: f64) -> Option<f64> {
        series_beta(alpha, 1.0, x, 400, f64::INFINITY)
    }

    /// Asymptotic expansion E_α(−x) ≈ Σ_{k≥1} (−1)^(k+1) x^(−k)/Γ(1−αk); `None` when its
    /// optimally truncated remainder may exceed ≈ 1e-16 relative or more than
    /// [`ASYMP_MAX_TERMS`] terms are needed.
    pub fn asymptotic(alpha: f64, x: f64) -> Option<f64> {
        if !asymptotic_is_accurate(alpha, x) {
            return None;
        }
        asymptotic_beta(alpha, 1.0, x, ASYMP_MAX_TERMS)
    }

    /// Asymptotic expansion summed up to its smallest term (at most 400 terms) without the
    /// accuracy check: shows where it fails.
    pub fn asymptotic_unchecked(alpha: f64, x: f64) -> Option<f64> {
        asymptotic_beta(alpha, 1.0, x, 400)
    }

    /// Quadrature of the Laplace representation (see the module documentation); meant for
    /// the middle region, valid for 0 < α < 1 and 1e-3 ≲ x ≲ 1e4.
    pub fn quadrature(alpha: f64, x: f64) -> Option<f64> {
        if !(x > 0.0) {
            return Some(1.0);
        }
        if alpha >= 1.0 {
            return Some((-x).exp());
        }
        Some(quadrature_core(alpha, x).0)
    }
}

/// Power series Σ_{k≥0} (−x)^k/Γ(αk+β).
#[inline]
fn series_beta(alpha: f64, beta: f64, x: f64, max_terms: usize, max_growth: f64) -> Option<f64> {
    let c0 = rgamma(beta);
    let mut sum = c0;
    let mut abs_sum = c0.abs();
    let mut p = 1.0;
    let mut prev = c0.abs();
    let mut k = 1usize;
    let mut z = beta;
    loop {
        p *= -x;
        z += alpha;
        let term = p * rgamma(z);
        sum += term;
        let a = term.abs();
        abs_sum += a;
        if a <= 1e-17 * sum.abs() && a <= prev {
            break;
        }
        prev = a;
        k += 1;
        if k > max_terms {
            return None;
        }
    }
    if abs_sum > max_growth * sum.abs() {
        return None;
    }
    Some(sum)
}

/// Whether the optimally truncated asymptotic expansion of E_α(−x) is accurate to ≈ 2e-16
/// relative: its smallest term, ≈ e^(−t)·√(2/(πt)) at k ≈ t/α (t = x^(1/α)), must be below
/// e^(−36) ≈ 2e-16 of the leading term x^(−1)/Γ(1−α).
#[inline]
pub fn asymptotic_is_accurate(alpha: f64, x: f64) -> bool {
    asymptotic_accurate_lx(alpha, x.ln())
}

#[inline]
fn asymptotic_accurate_lx(alpha: f64, lx: f64) -> bool {
    if alpha >= 1.0 {
        return false;
    }
    let lt = lx / alpha;
    if lt > 6.0 {
        return true; // t > 400: e^(−t) is far below anything representable relative
    }
    let t = lt.exp();
    // ln Γ(1−α) ≈ −ln(1−α) for α → 1; for smaller α it is < 1.
    let lg = -rgamma(1.0 - alpha).ln();
    t - lx - lg - 0.5 * (2.0 / (PI * t)).ln() >= 36.0
}

/// Asymptotic expansion Σ_{k≥1} (−1)^(k+1) x^(−k)/Γ(β−αk).
#[inline]
fn asymptotic_beta(alpha: f64, beta: f64, x: f64, max_terms: usize) -> Option<f64> {
    let r = 1.0 / x;
    let mut p = -1.0;
    let mut sum = 0.0;
    let mut small = 0;
    let mut z = beta;
    for _ in 0..max_terms {
        p *= -r;
        z -= alpha;
        let term = p * rgamma(z);
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            small += 1;
            if small == 2 {
                return Some(sum);
            }
        } else {
            small = 0;
        }
        if p == 0.0 {
            return Some(sum);
        }
    }
    None
}

// ------------------------------------------------------------------------------------------
// Quadrature
// ------------------------------------------------------------------------------------------

/// α below which the quadrature uses the map centred on the cut-off ([`quadrature_centred`]),
/// at and above which the map centred on the kernel's peak ([`quadrature_peak`]).
const QUAD_ALPHA_SWITCH: f64 = 0.78;

/// Step of the trapezoidal rule in σ for the centred map, and the table's σ range.
const QC_H: f64 = 0.065;
const QC_SIGMA_MIN: f64 = -8.0;
const QC_SIGMA_MAX: f64 = 2.2;

/// Nodes of the centred map: (sinh σ, h cosh σ, e^(−y), y e^(−y)) with y = exp(sinh σ).
static QC_NODES: LazyLock<Vec<[f64; 4]>> = LazyLock::new(|| {
    let j0 = (QC_SIGMA_MIN / QC_H).floor() as i64;
    let j1 = (QC_SIGMA_MAX / QC_H).ceil() as i64;
    (j0..=j1)
        .map(|j| {
            let s = j as f64 * QC_H;
            let y = s.sinh().exp();
            let e = (-y).exp();
            [s.sinh(), QC_H * s.cosh(), e, y * e]
        })
        .collect()
});

/// Step of the trapezoidal rule in σ for the peak map, and the table's half-range in steps.
const QP_H: f64 = 0.1;
const QP_J: i64 = 370;

/// Nodes of the peak map: (sinh σ, h cosh σ) for σ = jh, |j| ≤ QP_J.
static QP_NODES: LazyLock<Vec<[f64; 2]>> = LazyLock::new(|| {
    (-QP_J..=QP_J)
        .map(|j| {
            let s = j as f64 * QP_H;
            [s.sinh(), QP_H * s.cosh()]
        })
        .collect()
});

/// (E_α(−x), x·E_{α,α}(−x)) by quadrature, i.e. (∫ e^(−y) K dζ, ∫ y e^(−y) K dζ) — see
/// [`quadrature_centred`] and [`quadrature_peak`].
fn quadrature_core(alpha: f64, x: f64) -> (f64, f64) {
    if alpha < QUAD_ALPHA_SWITCH {
        quadrature_centred(alpha, x)
    } else {
        quadrature_peak(alpha, x)
    }
}

/// The Laplace representation in ζ = ln r − ln t... written for quadrature:
///   E_α(−x) = ∫_{−∞}^{∞} e^(−y(ζ)) K(ζ) dζ,  y = exp((ζ + ln x)/α),
///   K(ζ) = (sin απ/(απ)) / (2 cosh ζ + 2 cos απ)
/// (ζ = ln ρ, ρ = s^α/x for the Laplace variable s). e^(−y) is a double-exponential cut-off
/// at ζ_c = −ln x of width α; K is a smooth bell of width ≈ 1 whose poles ζ = ±i(π − απ)
/// approach the real axis as α → 1.
///
/// Centred map (α < 0.78): ζ = ζ_c + α sinh σ, trapezoidal rule in σ with step 0.065. Then
/// y = exp(sinh σ) does not depend on (α, x) and e^(−y) is tabulated: one exp per node.
/// Accurate to ≈ 2e-16 relative for α ≤ 0.75 (poles at distance ≥ π/4).
fn quadrature_centred(alpha: f64, x: f64) -> (f64, f64) {
    let a = alpha * PI;
    let (sa, ca) = a.sin_cos();
    let c = sa / a;
    let zc = -x.ln();
    // left end: K ~ e^ζ below min(ζ_c, 0); stop 42 e-folds further
    let s_min = -((zc.max(0.0) + 42.0) / alpha).asinh();
    let nodes = &QC_NODES[..];
    let first = (((s_min - QC_SIGMA_MIN) / QC_H).floor().max(0.0) as usize).min(nodes.len());
    let mut i0 = 0.0;
    let mut i1 = 0.0;
    for n in &nodes[first..] {
        let z = zc + alpha * n[0];
        let r = z.exp();
        // K = c / (r + 1/r + 2 cos A) = c r / (r² + 2 r cos A + 1)
        let k = if r < 1e150 {
            r / ((r * r + 1.0) + 2.0 * ca * r)
        } else {
            1.0 / r
        };
        let w = n[1] * k;
        i0 += w * n[2];
        i1 += w * n[3];
    }
    (c * alpha * i0, c * alpha * i1)
}

/// Peak map (α ≥ 0.78): ζ = ε sinh σ with ε = π(1 − α), trapezoidal rule in σ with step
/// 0.1: the spacing near ζ = 0 is ∝ ε, so the bell of width ε that K becomes as α → 1
/// (K → δ(ζ)) is resolved, while far from it the spacing grows ∝ |ζ|. The denominator is
/// written 4 sinh²(ζ/2) + 4 sin²(ε/2) (= 2 cosh ζ + 2 cos απ without cancellation).
/// Three transcendental functions per node; ≈ 60–100 nodes for α ≤ 0.99, more as α → 1.
fn quadrature_peak(alpha: f64, x: f64) -> (f64, f64) {
    let eps = PI * (1.0 - alpha);
    let c = eps.sin() / (alpha * PI);
    let d = 4.0 * (0.5 * eps).sin().powi(2);
    let lx = x.ln();
    let zc = -lx;
    let inv_alpha = 1.0 / alpha;
    let z_max = zc + alpha * 60f64.ln();
    let z_min = zc.min(0.0) - 42.0;
    let j_lo = ((z_min / eps).asinh() / QP_H).floor().max(-(QP_J as f64)) as i64;
    let j_hi = ((z_max / eps).asinh() / QP_H).ceil().min(QP_J as f64) as i64;
    let nodes = &QP_NODES[..];
    let mut i0 = 0.0;
    let mut i1 = 0.0;
    for j in j_lo..=j_hi {
        let n = nodes[(j + QP_J) as usize];
        let z = eps * n[0];
        let y = ((z + lx) * inv_alpha).exp();
        let e = (-y).exp();
        let sh = (0.5 * z).sinh();
        let k = eps * n[1] / (sh * 4.0 * sh + d);
        i0 += k * e;
        i1 += k * y * e;
    }
    (c * i0, c * i1)
}

// ------------------------------------------------------------------------------------------
// Composite
// ------------------------------------------------------------------------------------------

/// Which method [`ml_neg`] uses at (α, x); for diagnostics and the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// α = 1 or x = 0: closed form.
    Exact,
    /// Power series.
    Series,
    /// Asymptotic expansion.
    Asymptotic,
    /// Quadrature.
    Quadrature,
}

/// Power series is tried when t = x^(1/α) is below this (and x ≤ [`SERIES_MAX_X`]).
const SERIES_MAX_T: f64 = 1.6;
/// … and x below this (small α: the number of terms grows like 1/|ln x|).
const SERIES_MAX_X: f64 = 0.55;

#[inline]
fn region(alpha: f64, x: f64) -> Region {
    if alpha >= 1.0 || !(x > 0.0) {
        return Region::Exact;
    }
    let lx = x.ln();
    // t = x^(1/α) ≤ SERIES_MAX_T, and for small α also x ≤ SERIES_MAX_X (term count)
    if lx <= alpha * SERIES_MAX_T.ln() && (alpha >= 0.5 || x <= SERIES_MAX_X) {
        return Region::Series;
    }
    if x >= 1.8 && asymptotic_accurate_lx(alpha, lx) {
        return Region::Asymptotic;
    }
    Region::Quadrature
}

/// The method [`ml_neg`] uses at (α, x) (before any fallback).
pub fn ml_region(alpha: f64, x: f64) -> Region {
    region(alpha, x)
}

/// E_α(−x) for 0 < α ≤ 1 and x ≥ 0 (relative error ≤ 1e-14 on α ∈ [0.05, 1],
/// x ∈ [1e-8, 1e12]; non-increasing in x; within [0, 1]).
pub fn ml_neg(alpha: f64, x: f64) -> f64 {
    debug_assert!(
        alpha > 0.0 && alpha <= 1.0,
        "alpha = {alpha} outside (0, 1]"
    );
    if x.is_nan() {
        return f64::NAN;
    }
    let v = match region(alpha, x) {
        Region::Exact => {
            if x > 0.0 {
                (-x).exp()
            } else {
                1.0
            }
        }
        Region::Series => methods::series(alpha, x).unwrap_or_else(|| quadrature_core(alpha, x).0),
        Region::Asymptotic => asymptotic_beta(alpha, 1.0, x, ASYMP_MAX_TERMS)
            .unwrap_or_else(|| quadrature_core(alpha, x).0),
        Region::Quadrature => quadrature_core(alpha, x).0,
    };
    v.clamp(0.0, 1.0)
}

/// E_{α,α}(−x) = −α·d/dx E_α(−x), for 0 < α ≤ 1 and x ≥ 0 (relative error ≈ 1e-13).
pub fn ml_neg_aa(alpha: f64, x: f64) -> f64 {
    if alpha >= 1.0 {
        return (-x).exp();
    }
    if !(x > 0.0) {
        return rgamma(alpha);
    }
    let v = match region(alpha, x) {
        Region::Series => series_beta(alpha, alpha, x, SERIES_MAX_TERMS, SERIES_MAX_GROWTH),
        Region::Asymptotic => asymptotic_beta(alpha, alpha, x, ASYMP_MAX_TERMS),
        _ => None,
    };
    let v = v.unwrap_or_else(|| quadrature_core(alpha, x).1 / x);
    v.max(0.0)
}

/// 1 − E_α(−x), accurate also for small x (by the series without its first term).
pub fn ml_neg_complement(alpha: f64, x: f64) -> f64 {
    if !(x > 0.0) {
        return 0.0;
    }
    if alpha >= 1.0 {
        return -(-x).exp_m1();
    }
    if region(alpha, x) == Region::Series {
        // 1 − E_α(−x) = x Σ_{k≥0} (−x)^k / Γ(αk + α + 1) = x E_{α,α+1}(−x)
        if let Some(s) = series_beta(alpha, alpha + 1.0, x, SERIES_MAX_TERMS, SERIES_MAX_GROWTH) {
            return (x * s).clamp(0.0, 1.0);
        }
    }
    1.0 - ml_neg(alpha, x)
}

/// Survival function of the Mittag-Leffler waiting time ML(α, ν):
/// P(τ > t) = E_α(−(t/ν)^α), t ≥ 0.
pub fn ml_survival(alpha: f64, nu: f64, t: f64) -> f64 {
    ml_neg(alpha, (t / nu).powf(alpha))
}

/// Distribution function of ML(α, ν): P(τ ≤ t) = 1 − E_α(−(t/ν)^α), accurate also for small t.
pub fn ml_cdf(alpha: f64, nu: f64, t: f64) -> f64 {
    ml_neg_complement(alpha, (t / nu).powf(alpha))
}

/// Density of ML(α, ν): −d/dt E_α(−(t/ν)^α) = (1/ν)(t/ν)^(α−1) E_{α,α}(−(t/ν)^α), t > 0
/// (∞ at t = 0 for α < 1).
pub fn ml_density(alpha: f64, nu: f64, t: f64) -> f64 {
    let s = t / nu;
    if alpha >= 1.0 {
        return (-s).exp() / nu;
    }
    s.powf(alpha - 1.0) * ml_neg_aa(alpha, s.powf(alpha)) / nu
}
