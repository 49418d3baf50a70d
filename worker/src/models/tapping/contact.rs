//! Contact times of the tapping engine: when a disk in parabolic free flight touches a wall, the
//! floor, another moving disk or a stopped disk — and the polynomial root isolation behind the
//! quartic case.
//!
//! Every function returns the time from now, `Some(dt)` with `dt ≥ 0`, or `None` when there is
//! no contact (within the horizon, where one is given). States that rounding makes invalid are
//! handled as the stable event-detection literature prescribes (Bannerman et al., Comput. Part.
//! Mech. 1, 2014): a pair at or inside contact that is approaching collides now (`dt = 0`); one
//! that is receding gets no event from the linear law, and under gravity its next event is when
//! it comes back to its present separation — so an overlap left by rounding never grows.
//!
//! Accuracy. Linear and quadratic cases use the cancellation-free root forms, relative error a
//! few ulps. The quartic (moving disk against a stopped one, relative acceleration g) is
//! solved on `[0, horizon]` by isolating the monotone pieces between the roots of its
//! derivative (found the same way, recursively down to a quadratic) and refining the first
//! sign change by safeguarded Newton–bisection to a bracket of a few ulps; a local minimum of
//! the squared distance within `GRAZE_TOLERANCE·σ²` of contact counts as a grazing contact, so
//! a tangent touch is not lost to rounding. This misses no contact whose minimum penetration
//! exceeds that tolerance and never returns a time before the first root by more than the
//! bracket width.

/// A local minimum of |r|² − σ² within this fraction of σ² counts as a (grazing) contact.
pub const GRAZE_TOLERANCE: f64 = 1e-13;

/// Time until two disks in the same uniform field touch (their relative motion is linear):
/// `r` = r₁ − r₂, `v` = v₁ − v₂, contact distance `sigma`.
#[inline]
pub fn linear_pair(r: [f64; 2], v: [f64; 2], sigma: f64) -> Option<f64> {
    linear_pair_before(r, v, sigma, f64::INFINITY)
}

/// [`linear_pair`] for a caller that only wants a contact earlier than `before`: the same
/// value whenever that value is `< before`, and `None` in some (not all) of the cases where it
/// is `≥ before` — a cheap rejection that spares the square root and the division, so the
/// earliest of several candidates (compared with `<`) comes out bit for bit the same.
///
/// Why it is safe. For an approaching pair outside contact (`b = r·v < 0`, `c = |r|² − σ² > 0`)
/// the time is `c / (−b + √(b² − a c))`. In floating point `a c ≥ 0`, so the computed
/// discriminant is at most `fl(b²)`, whose correctly rounded square root is exactly `|b|`
/// (for `b²` normal); the computed denominator is therefore at most `−2b` (exact) and the
/// computed time at least `fl(c / (−2b))`. That is `≥ before` whenever `c ≥ before·(−2b)`
/// exactly, which `c ≥ fl(fl(before·(−2b))·(1 + 4ε))` guarantees when the product is normal
/// (each rounding loses at most a factor 1 − ε/2). Subnormal or infinite cases are not culled.
#[inline]
pub fn linear_pair_before(r: [f64; 2], v: [f64; 2], sigma: f64, before: f64) -> Option<f64> {
    let b = r[0] * v[0] + r[1] * v[1];
    if b >= 0.0 {
        return None; // receding or sliding past: linear motion never closes the gap
    }
    let c = r[0] * r[0] + r[1] * r[1] - sigma * sigma;
    if c <= 0.0 {
        return Some(0.0); // at or inside contact and approaching: collide now
    }
    let bound = before * (-2.0 * b);
    if b * b >= f64::MIN_POSITIVE
        && bound >= f64::MIN_POSITIVE
        && c >= bound * (1.0 + 4.0 * f64::EPSILON)
    {
        return None; // cannot come before `before` (see the doc)
    }
    let a = v[0] * v[0] + v[1] * v[1];
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    Some(c / (-b + disc.sqrt()))
}

/// Time until a disk whose gap to the floor is `gap` (centre height − radius) with vertical
/// velocity `vy` under gravity `g ≥ 0` touches it.
#[inline]
pub fn floor(gap: f64, vy: f64, g: f64) -> Option<f64> {
    if gap <= 0.0 {
        if vy < 0.0 || (vy == 0.0 && g > 0.0) {
            return Some(0.0);
        }
        // Receding (or resting without gravity): back at this height after 2 v_y / g.
        return if g > 0.0 { Some(2.0 * vy / g) } else { None };
    }
    if g == 0.0 {
        return if vy < 0.0 { Some(gap / -vy) } else { None };
    }
    // gap + vy t − g t²/2 = 0, the positive root without cancellation.
    let s = (vy * vy + 2.0 * g * gap).sqrt();
    Some(if vy <= 0.0 {
        2.0 * gap / (s - vy)
    } else {
        (vy + s) / g
    })
}

/// Time until a disk with gap `gap` to a vertical wall, moving towards it at `speed_toward`
/// (negative: away), touches it.
#[inline]
pub fn wall(gap: f64, speed_toward: f64) -> Option<f64> {
    if speed_toward <= 0.0 {
        return None;
    }
    Some(if gap <= 0.0 { 0.0 } else { gap / speed_toward })
}

/// Whether a contact that must close the gap `gap` by a motion covering at most
/// `speed·t + accel·t²/2` in time `t` (`speed, accel ≥ 0`: bounds of the approach speed and
/// acceleration) provably comes strictly after `before` — so that the time [`wall`],
/// [`floor`] or a uniform approach `gap / speed` computes for it is `> before`, and a caller
/// keeping the earliest of several candidates (compared with `<`, ties to the first) may skip
/// computing it when something at `before` is already in hand.
///
/// Why it is safe. Let `b = fl(before·(1 + 16ε))`. If the exact reach
/// `speed·b + accel·b²/2` is `< gap`, no contact happens in `[0, b]`, so the exact contact
/// time is `> b`. The reach is computed with four roundings (a relative loss under 2ε), which
/// the factor `1 + 16ε` on it covers. A quotient `gap / speed` then rounds to `≥ b`, and the
/// floor formulas (relative error under 3ε) to more than `b(1 − 3ε)`; both exceed `before`,
/// since `b ≥ before·(1 + 15ε)` for `before` normal. Subnormal, infinite or NaN cases are
/// never skipped (the comparisons are false).
#[inline]
pub fn provably_after(gap: f64, speed: f64, accel: f64, before: f64) -> bool {
    if !(before >= f64::MIN_POSITIVE) {
        return false;
    }
    let b = before * (1.0 + 16.0 * f64::EPSILON);
    let reach = (speed + 0.5 * accel * b) * b;
    reach >= f64::MIN_POSITIVE && gap > reach * (1.0 + 16.0 * f64::EPSILON)
}

/// Time until a disk in free fall touches a stopped disk, within `horizon`: `r` = moving −
/// stopped centre, `v` the moving disk's velocity, gravity `g` (downwards), contact distance
/// `sigma`. The squared-distance excess is the quartic
/// `f(t) = g²t⁴/4 − g v_y t³ + (|v|² − g r_y) t² + 2 r·v t + |r|² − σ²`.
pub fn against_stopped(r: [f64; 2], v: [f64; 2], g: f64, sigma: f64, horizon: f64) -> Option<f64> {
    let rv = r[0] * v[0] + r[1] * v[1];
    let vv = v[0] * v[0] + v[1] * v[1];
    let f0 = r[0] * r[0] + r[1] * r[1] - sigma * sigma;
    if g == 0.0 {
        return linear_pair(r, v, sigma).filter(|&t| t <= horizon);
    }
    let c2 = vv - g * r[1];
    let c3 = -g * v[1];
    let c4 = 0.25 * g * g;
    let tol = GRAZE_TOLERANCE * sigma * sigma;
    if f0 <= tol {
        // At (within the grazing tolerance) or inside contact. Approaching now (or at rest relative and pulled in): now.
        if rv < 0.0 || (rv == 0.0 && c2 <= 0.0) {
            return Some(0.0);
        }
        // Receding: the next return to the present separation, f(t) − f(0) = t·(2r·v + c2 t
        // + c3 t² + c4 t³), i.e. the first time the cubic factor falls to ≤ 0.
        let cubic = [2.0 * rv, c2, c3, c4, 0.0];
        if stays_above(&cubic, horizon, 0.0) {
            return None;
        }
        return first_nonpositive(&cubic, 3, horizon, 0.0);
    }
    // Outside contact: quick rejection if the closest approach over the horizon cannot reach σ.
    if !box_reaches(r, v, g, sigma, horizon) {
        return None;
    }
    let quartic = [f0, 2.0 * rv, c2, c3, c4];
    if stays_above(&quartic, horizon, tol) {
        return None;
    }
    first_nonpositive(&quartic, 4, horizon, tol)
}

/// Whether the polynomial `c` of degree ≤ 4 provably evaluates (by [`eval`], in floating
/// point) to more than `tol` everywhere on `[0, horizon]`, so that [`first_nonpositive`]
/// would return `None`: a cheap rejection before the root isolation, which changes no result.
/// (A cubic's `c[4] = 0` adds nothing; the bound below holds for it a fortiori.)
///
/// For `0 ≤ t ≤ H` the exact value is at least `L = c₀ + Σ_{k≥1} min(0, c_k) H^k` (each
/// negative term is largest in magnitude at `t = H`, the positive ones are dropped). Horner's
/// rule in floating point errs by at most `γ₈ S` with `S = Σ |c_k| H^k` and `γ₈ = 8u/(1 − 8u)`,
/// u = ε/2 (Higham, *Accuracy and Stability of Numerical Algorithms*, §5.1), and computing `L`
/// and `S` here errs by under `12u S`. So `L − tol > 32 ε S` (= 64u S, more than both together)
/// guarantees that every evaluation `first_nonpositive` makes — at `0`, at the critical points
/// it finds in `(0, H)`, at `H` and inside `refine`, all within `[0, H]` — is above `tol`, and
/// it then returns `None`. An infinite or NaN horizon never passes (the comparison is false).
#[inline]
fn stays_above(c: &[f64; 5], horizon: f64, tol: f64) -> bool {
    let mut power = 1.0;
    let mut lower = c[0];
    let mut scale = c[0].abs();
    for &ck in &c[1..] {
        power *= horizon;
        let term = ck * power;
        scale += term.abs();
        if term < 0.0 {
            lower += term;
        }
    }
    lower - tol > 32.0 * f64::EPSILON * scale
}

/// Whether the bounding box of the moving disk's path over `[0, horizon]` (relative to the
/// stopped centre at the origin) comes within `sigma` of the origin in both coordinates.
#[inline]
fn box_reaches(r: [f64; 2], v: [f64; 2], g: f64, sigma: f64, horizon: f64) -> bool {
    let x1 = r[0] + v[0] * horizon;
    let (xlo, xhi) = if x1 < r[0] { (x1, r[0]) } else { (r[0], x1) };
    if xlo > sigma || xhi < -sigma {
        return false;
    }
    let y1 = r[1] + v[1] * horizon - 0.5 * g * horizon * horizon;
    let mut ylo = r[1].min(y1);
    let mut yhi = r[1].max(y1);
    let apex_t = v[1] / g;
    if apex_t > 0.0 && apex_t < horizon {
        yhi = yhi.max(r[1] + 0.5 * v[1] * apex_t);
    }
    ylo = ylo.min(yhi);
    !(ylo > sigma || yhi < -sigma)
}

/// Value of the polynomial `c[0] + c[1] t + … + c[deg] t^deg`.
#[inline]
pub fn eval(c: &[f64; 5], deg: usize, t: f64) -> f64 {
    let mut y = c[deg];
    for k in (0..deg).rev() {
        y = y * t + c[k];
    }
    y
}

#[inline]
fn derivative(c: &[f64; 5], deg: usize) -> [f64; 5] {
    let mut d = [0.0; 5];
    for k in 1..=deg {
        d[k - 1] = k as f64 * c[k];
    }
    d
}

/// The first `t` in `(0, horizon]` at which `p` comes down to `≤ tol`, for `p(0) > tol` (or
/// `p(0) = tol = 0` with `p` rising at 0). Monotone pieces between the critical points are
/// visited in order; the first whose right end is `≤ tol` holds the answer. A local minimum in
/// `(0, tol]` is a grazing contact, returned as that critical point.
pub fn first_nonpositive(c: &[f64; 5], deg: usize, horizon: f64, tol: f64) -> Option<f64> {
    if !(horizon > 0.0) {
        return None;
    }
    let d = derivative(c, deg);
    let mut crit = [0.0; 4];
    let k = roots_in(&d, deg - 1, 0.0, horizon, &mut crit);
    let mut lo = 0.0;
    let mut flo = c[0];
    for i in 0..=k {
        let hi = if i < k { crit[i] } else { horizon };
        let fhi = eval(c, deg, hi);
        if flo > tol && fhi <= tol {
            if fhi > 0.0 {
                if i < k {
                    return Some(hi); // grazing minimum
                }
            } else {
                return Some(refine(c, deg, lo, hi, flo));
            }
        }
        lo = hi;
        flo = fhi;
    }
    None
}

/// All sign changes of `p` in the open interval `(a, b)`, ascending, written to `out`; returns
/// how many. Degree ≤ 4 (at most 4 roots).
pub fn roots_in(c: &[f64; 5], deg: usize, a: f64, b: f64, out: &mut [f64; 4]) -> usize {
    match deg {
        0 => 0,
        1 => {
            if c[1] == 0.0 {
                return 0;
            }
            let r = -c[0] / c[1];
            if r > a && r < b {
                out[0] = r;
                1
            } else {
                0
            }
        }
        2 => {
            let (qa, qb, qc) = (c[2], c[1], c[0]);
            if qa == 0.0 {
                return roots_in(c, 1, a, b, out);
            }
            let disc = qb * qb - 4.0 * qa * qc;
            if disc <= 0.0 {
                return 0; // no root or a double one (no sign change)
            }
            let s = disc.sqrt();
            let q = -0.5 * (qb + if qb >= 0.0 { s } else { -s });
            let mut r1 = q / qa;
            let mut r2 = if q != 0.0 { qc / q } else { -r1 };
            if r1 > r2 {
                std::mem::swap(&mut r1, &mut r2);
            }
            let mut n = 0;
            for r in [r1, r2] {
                if r > a && r < b {
                    out[n] = r;
                    n += 1;
                }
            }
            n
        }
        _ => {
            let d = derivative(c, deg);
            let mut crit = [0.0; 4];
            let k = roots_in(&d, deg - 1, a, b, &mut crit);
            let mut n = 0;
            let mut lo = a;
            let mut flo = eval(c, deg, a);
            for i in 0..=k {
                let hi = if i < k { crit[i] } else { b };
                let fhi = eval(c, deg, hi);
                if (flo < 0.0 && fhi > 0.0) || (flo > 0.0 && fhi < 0.0) {
                    out[n] = refine(c, deg, lo, hi, flo);
                    n += 1;
                }
                lo = hi;
                flo = fhi;
            }
            n
        }
    }
}

/// Refines the single root of `p` in `[lo, hi]` (p monotone there, `p(lo) = flo`, opposite
/// sign at `hi`) by Newton steps kept inside the bracket, bisecting when a step leaves it.
/// Returns a point within a few ulps of the root on the far side from `lo` (where `p` has
/// the sign of `p(hi)`), so a contact time returned from it is never early.
fn refine(c: &[f64; 5], deg: usize, lo: f64, hi: f64, flo: f64) -> f64 {
    // One copy per degree, so the Horner loops have a fixed length and unroll; the arithmetic
    // is the same, operation for operation, as with `eval`.
    match deg {
        4 => refine_n::<4, 3>(c, lo, hi, flo),
        3 => refine_n::<3, 2>(c, lo, hi, flo),
        2 => refine_n::<2, 1>(c, lo, hi, flo),
        1 => refine_n::<1, 0>(c, lo, hi, flo),
        _ => unreachable!("refine: degree {deg} not in 1..=4"),
    }
}

/// [`eval`] for a degree fixed at compile time.
#[inline(always)]
fn eval_n<const D: usize>(c: &[f64; 5], t: f64) -> f64 {
    let mut y = c[D];
    let mut k = D;
    while k > 0 {
        k -= 1;
        y = y * t + c[k];
    }
    y
}

/// [`refine`] for a polynomial of degree `D` (`E = D − 1`, the degree of its derivative).
fn refine_n<const D: usize, const E: usize>(
    c: &[f64; 5],
    mut lo: f64,
    mut hi: f64,
    flo: f64,
) -> f64 {
    let d = derivative(c, D);
    let lo_positive = flo > 0.0;
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let fx = eval_n::<D>(c, x);
        if fx == 0.0 {
            return x;
        }
        if (fx > 0.0) == lo_positive {
            lo = x;
        } else {
            hi = x;
        }
        let width = (hi - lo).abs();
        if width <= 4.0 * f64::EPSILON * lo.abs().max(hi.abs()) {
            return hi;
        }
        let dfx = eval_n::<E>(&d, x);
        let newton = x - fx / dfx;
        let (blo, bhi) = if lo < hi { (lo, hi) } else { (hi, lo) };
        if dfx != 0.0 && newton > blo && newton < bhi {
            if (newton - x).abs() <= 2.0 * f64::EPSILON * x.abs() {
                // Converged from one side: step across the root by a few ulps.
                let mut step = 2.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE);
                let dir = if hi > lo { 1.0 } else { -1.0 };
                for _ in 0..16 {
                    let y = newton + dir * step;
                    if (y - hi) * dir >= 0.0 {
                        return hi;
                    }
                    let fy = eval_n::<D>(c, y);
                    if fy == 0.0 || (fy > 0.0) != lo_positive {
                        return y;
                    }
                    step *= 2.0;
                }
                return hi;
            }
            x = newton;
        } else {
            x = 0.5 * (lo + hi);
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    //! The rejections must never hide a contact that the full solve would put before the
    //! bound: checked on random states against the full solves, at bounds placed exactly on,
    //! just above and just below the computed times (where a missing rounding margin would
    //! show), and checked to reject something (not vacuous).

    use super::*;
    use crate::uniform::half_open01;
    use rand_chacha::ChaCha20Rng;

    fn next_up(x: f64) -> f64 {
        f64::from_bits(x.to_bits() + 1)
    }

    fn next_down(x: f64) -> f64 {
        f64::from_bits(x.to_bits() - 1)
    }

    fn uniform(rng: &mut ChaCha20Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * half_open01(rng)
    }

    /// Bounds around a computed time `t > 0`: on it, one ulp either side, relative steps of
    /// 1e-15 … 1e-9 either side, and far either side.
    fn bounds_around(t: f64) -> Vec<f64> {
        let mut b = vec![t, next_up(t), next_down(t), 0.5 * t, 2.0 * t];
        for e in [1e-15, 1e-13, 1e-11, 1e-9] {
            b.push(t * (1.0 + e));
            b.push(t * (1.0 - e));
        }
        b
    }

    #[test]
    fn linear_pair_rejection_never_hides_an_earlier_contact() {
        let mut rng = proto::seed::realization_rng(11, 1, 0);
        let sigma = 0.017841;
        let mut rejected = 0;
        for _ in 0..200_000 {
            let dist = sigma * uniform(&mut rng, 1.0, 3.0);
            let phi = uniform(&mut rng, 0.0, std::f64::consts::TAU);
            let r = [dist * phi.cos(), dist * phi.sin()];
            let speed = 10f64.powf(uniform(&mut rng, -6.0, 1.0));
            let psi = uniform(&mut rng, 0.0, std::f64::consts::TAU);
            let v = [speed * psi.cos(), speed * psi.sin()];
            let Some(t) = linear_pair(r, v, sigma) else {
                assert_eq!(linear_pair_before(r, v, sigma, 1.0), None);
                continue;
            };
            if t == 0.0 {
                continue;
            }
            for before in bounds_around(t) {
                let got = linear_pair_before(r, v, sigma, before);
                if t < before {
                    assert_eq!(got, Some(t), "r {r:?} v {v:?} before {before:e}");
                } else {
                    assert!(got.is_none() || got == Some(t));
                    rejected += usize::from(got.is_none());
                }
            }
        }
        assert!(rejected > 10_000, "rejections {rejected}");
    }

    #[test]
    fn fixed_rejection_never_hides_an_earlier_contact() {
        let mut rng = proto::seed::realization_rng(11, 2, 0);
        let mut rejected = 0;
        for _ in 0..200_000 {
            let gap = 10f64.powf(uniform(&mut rng, -9.0, 0.0));
            let vy = uniform(&mut rng, -2.0, 2.0) * 10f64.powf(uniform(&mut rng, -6.0, 0.0));
            let g = if half_open01(&mut rng) < 0.2 {
                0.0
            } else {
                1.0
            };
            // Floor (and cell-down) contact.
            if let Some(t) = floor(gap, vy, g) {
                for before in bounds_around(t) {
                    if provably_after(gap, (-vy).max(0.0), g, before) {
                        assert!(t > before, "gap {gap:e} vy {vy:e} g {g} before {before:e}");
                        rejected += 1;
                    }
                }
            }
            // Wall, cell crossing sideways, and the crossing upwards (computed as in the
            // engine), each against the uniform-approach bound.
            let s = vy.abs();
            if let Some(t) = wall(gap, s) {
                for before in bounds_around(t) {
                    if provably_after(gap, s, 0.0, before) {
                        assert!(t > before);
                        rejected += 1;
                    }
                }
            }
            let disc = s * s - 2.0 * g * gap;
            if g > 0.0 && disc >= 0.0 && s * s >= f64::MIN_POSITIVE {
                let t = 2.0 * gap / (s + disc.sqrt());
                for before in bounds_around(t) {
                    if provably_after(gap, s, 0.0, before) {
                        assert!(t > before, "up: gap {gap:e} v {s:e} before {before:e}");
                        rejected += 1;
                    }
                }
            }
        }
        assert!(rejected > 100_000, "rejections {rejected}");
    }

    #[test]
    fn polynomial_bound_never_rejects_a_contact() {
        let mut rng = proto::seed::realization_rng(11, 3, 0);
        let sigma = 0.017841;
        let g = 1.0;
        let tol = GRAZE_TOLERANCE * sigma * sigma;
        let (mut rejected, mut checked) = (0, 0);
        for _ in 0..100_000 {
            let dist = sigma * (1.0 + 10f64.powf(uniform(&mut rng, -12.0, 0.0)));
            let phi = uniform(&mut rng, 0.0, std::f64::consts::PI);
            let r = [dist * phi.cos(), dist * phi.sin()];
            let speed = 10f64.powf(uniform(&mut rng, -5.0, 0.0));
            let psi = uniform(&mut rng, 0.0, std::f64::consts::TAU);
            let v = [speed * psi.cos(), speed * psi.sin()];
            let rv = r[0] * v[0] + r[1] * v[1];
            let vv = v[0] * v[0] + v[1] * v[1];
            let f0 = r[0] * r[0] + r[1] * r[1] - sigma * sigma;
            let (c2, c3, c4) = (vv - g * r[1], -g * v[1], 0.25 * g * g);
            let quartic = [f0, 2.0 * rv, c2, c3, c4];
            let cubic = [2.0 * rv, c2, c3, c4, 0.0];
            for (poly, deg, tol) in [(quartic, 4, tol), (cubic, 3, 0.0)] {
                if poly[0] <= tol {
                    continue;
                }
                let far = first_nonpositive(&poly, deg, 1.0, tol);
                let mut horizons = vec![1.0, 1e-3, 1e-6];
                if let Some(t) = far.filter(|&t| t > 0.0) {
                    horizons.extend(bounds_around(t));
                }
                for h in horizons {
                    checked += 1;
                    if stays_above(&poly, h, tol) {
                        rejected += 1;
                        assert_eq!(
                            first_nonpositive(&poly, deg, h, tol),
                            None,
                            "{poly:?} {h:e}"
                        );
                    }
                }
            }
        }
        assert!(
            rejected > checked / 10,
            "rejections {rejected} of {checked}"
        );
    }
}
