//! Delaunay free volume (thesis §5.3): the part of a Delaunay triangle not covered by disks,
//! and the exponential tail of its distribution.
//!
//! Which disks: the three at the triangle's corners and any other disk reaching into it. For
//! equal non-overlapping disks another disk can reach in only across a Delaunay edge longer
//! than √3·d (its centre is outside the circumcircle but within d/2 of the edge, and at least d
//! from both ends): it happens beside vacancies and at boundaries (about 9 % of the triangles
//! of the tests' jittered lattice with 5 % vacancies). Counting those disks too makes the free volumes a partition of the free space:
//! Σ free areas + area of the disks inside the convex hull = hull area, exactly.
//!
//! The covered area of a triangle T is computed exactly (up to rounding) as the area of
//! T ∩ (D₁ ∪ D₂ ∪ …) by Green's theorem, ½∮(x dy − y dx) around the region's boundary: the arcs
//! of each circle that lie inside T and outside the other two disks, and the pieces of T's edges
//! that lie inside a disk. This holds for any radii and configuration: a disk that reaches
//! across the opposite edge (an obtuse triangle at a free surface), disks that overlap slightly
//! (within the overlap tolerance), polydisperse disks. For the usual case — each disk's radius
//! below the altitude from its corner and no overlaps — it equals the triangle area minus the
//! three sectors (angle·r²/2), which the tests check; for touching lattice disks this gives
//! √3/π − 1/2 (triangular) and 2/π − 1/2 (either half of a square, whichever diagonal the
//! degenerate triangulation picks: its angles π/2, π/4, π/4 sum to π as in any triangle).
//!
//! Where it is accurate: breakpoints (circle–edge and circle–circle crossings) are found in
//! closed form and each boundary piece's inside/outside status is decided at its midpoint.
//! Crossings whose half-chord is below 10⁻⁶·r (near-tangencies: touching disks, a disk just
//! touching an edge) are treated as tangencies; the region neglected by that is a lens or
//! segment of area below ~(10⁻⁶·r)³/r = 10⁻¹⁸·r², while deciding such a sliver by its midpoint
//! would be unreliable (its depth is below rounding) and could open a gap in the boundary.

use std::f64::consts::TAU;

/// Half-chords shorter than this fraction of the radius are treated as tangencies.
const TANGENCY: f64 = 1e-6;

/// A disk: centre and radius.
#[derive(Debug, Clone, Copy)]
pub struct Circle {
    /// Centre.
    pub c: [f64; 2],
    /// Radius.
    pub r: f64,
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Distance from `q` to the triangle `t` (0 inside).
pub fn distance_to_triangle(q: [f64; 2], t: &[[f64; 2]; 3]) -> f64 {
    let side = |a: [f64; 2], b: [f64; 2]| cross(sub(b, a), sub(q, a));
    let s = [side(t[0], t[1]), side(t[1], t[2]), side(t[2], t[0])];
    if s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0) {
        return 0.0;
    }
    (0..3)
        .map(|k| {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let d = sub(b, a);
            let u = ((sub(q, a)[0] * d[0] + sub(q, a)[1] * d[1]) / (d[0] * d[0] + d[1] * d[1]))
                .clamp(0.0, 1.0);
            let f = [a[0] + u * d[0] - q[0], a[1] + u * d[1] - q[1]];
            f[0].hypot(f[1])
        })
        .fold(f64::INFINITY, f64::min)
}

/// Signed area of a polygon (shoelace), positive when counterclockwise.
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    if p.len() < 3 {
        return 0.0;
    }
    let o = p[0];
    let mut s = 0.0;
    for k in 1..p.len() - 1 {
        s += cross(sub(p[k], o), sub(p[k + 1], o));
    }
    0.5 * s
}

/// Area of P ∩ (D₁ ∪ … ∪ Dₘ) for a convex counterclockwise polygon P and any disks, by
/// Green's theorem (see the module notes).
pub fn covered_area(polygon: &[[f64; 2]], disks: &[Circle]) -> f64 {
    let n = polygon.len();
    if n < 3 || disks.is_empty() {
        return 0.0;
    }
    // work relative to the polygon's first vertex
    let o = polygon[0];
    let poly: Vec<[f64; 2]> = polygon.iter().map(|&p| sub(p, o)).collect();
    let circles: Vec<Circle> = disks
        .iter()
        .map(|d| Circle {
            c: sub(d.c, o),
            r: d.r,
        })
        .collect();
    let inside_polygon = |q: [f64; 2]| {
        (0..n).all(|k| cross(sub(poly[(k + 1) % n], poly[k]), sub(q, poly[k])) >= 0.0)
    };
    let inside_disk = |q: [f64; 2], j: usize| {
        let d = sub(q, circles[j].c);
        d[0] * d[0] + d[1] * d[1] < circles[j].r * circles[j].r
    };
    let mut twice_area = 0.0;
    let mut angles: Vec<f64> = Vec::with_capacity(16);
    // arcs
    for (i, ci) in circles.iter().enumerate() {
        angles.clear();
        for k in 0..n {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            for t in segment_circle(a, b, *ci) {
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                angles.push((p[1] - ci.c[1]).atan2(p[0] - ci.c[0]));
            }
        }
        for (j, cj) in circles.iter().enumerate() {
            if j != i {
                angles.extend(circle_circle(*ci, *cj));
            }
        }
        let arc_ok = |a: f64, b: f64| {
            let m = 0.5 * (a + b);
            let q = [ci.c[0] + ci.r * m.cos(), ci.c[1] + ci.r * m.sin()];
            inside_polygon(q) && (0..circles.len()).all(|j| j == i || !inside_disk(q, j))
        };
        if angles.is_empty() {
            if arc_ok(0.0, TAU) {
                twice_area += arc_integral(*ci, 0.0, TAU);
            }
            continue;
        }
        for a in angles.iter_mut() {
            *a = a.rem_euclid(TAU);
        }
        angles.sort_by(f64::total_cmp);
        for k in 0..angles.len() {
            let a = angles[k];
            let b = if k + 1 < angles.len() {
                angles[k + 1]
            } else {
                angles[0] + TAU
            };
            if b > a && arc_ok(a, b) {
                twice_area += arc_integral(*ci, a, b);
            }
        }
    }
    // polygon edges inside the union
    let mut ts: Vec<f64> = Vec::with_capacity(8);
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        ts.clear();
        ts.push(0.0);
        ts.push(1.0);
        for c in &circles {
            ts.extend(segment_circle(a, b, *c));
        }
        ts.sort_by(f64::total_cmp);
        let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        for w in ts.windows(2) {
            if w[1] > w[0] {
                let m = at(0.5 * (w[0] + w[1]));
                if (0..circles.len()).any(|j| inside_disk(m, j)) {
                    twice_area += cross(at(w[0]), at(w[1]));
                }
            }
        }
    }
    0.5 * twice_area
}

/// ∮(x dy − y dx) along the circle's arc from angle a to b (counterclockwise).
fn arc_integral(c: Circle, a: f64, b: f64) -> f64 {
    c.r * c.c[0] * (b.sin() - a.sin()) - c.r * c.c[1] * (b.cos() - a.cos()) + c.r * c.r * (b - a)
}

/// Parameters t ∈ (0, 1) where the segment a→b crosses the circle (tangencies excluded).
fn segment_circle(a: [f64; 2], b: [f64; 2], c: Circle) -> impl Iterator<Item = f64> {
    let d = sub(b, a);
    let len2 = d[0] * d[0] + d[1] * d[1];
    let w = sub(c.c, a);
    let t0 = (w[0] * d[0] + w[1] * d[1]) / len2;
    let foot = [a[0] + t0 * d[0], a[1] + t0 * d[1]];
    let e = sub(c.c, foot);
    let h2 = c.r * c.r - (e[0] * e[0] + e[1] * e[1]);
    let mut out = [f64::NAN; 2];
    if h2 > (TANGENCY * c.r).powi(2) {
        let dt = (h2 / len2).sqrt();
        out = [t0 - dt, t0 + dt];
    }
    out.into_iter().filter(|t| *t > 0.0 && *t < 1.0)
}

/// Angles on circle `a` where it crosses circle `b` (tangencies and containment excluded).
fn circle_circle(a: Circle, b: Circle) -> impl Iterator<Item = f64> {
    let d = sub(b.c, a.c);
    let dist = d[0].hypot(d[1]);
    let mut out = [f64::NAN; 2];
    if dist > 0.0 && dist < a.r + b.r && dist > (a.r - b.r).abs() {
        let along = (a.r * a.r - b.r * b.r + dist * dist) / (2.0 * dist);
        let h2 = a.r * a.r - along * along;
        if h2 > (TANGENCY * a.r.min(b.r)).powi(2) {
            let base = d[1].atan2(d[0]);
            let half = h2.sqrt().atan2(along);
            out = [base - half, base + half];
        }
    }
    out.into_iter().filter(|x| x.is_finite())
}

/// The exponential tail P(v) ∝ exp(−v/v₀) for v ≥ `from`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ExponentialTail {
    /// Lower end of the fitted tail (normalised free volume).
    pub from: f64,
    /// Free volumes in the tail.
    pub samples: usize,
    /// Characteristic free volume v₀ (maximum likelihood: the mean excess over `from`).
    pub v0: f64,
    /// Standard error of v₀, v̂₀/√n (Cramér–Rao; accurate for n ≳ 30).
    pub v0_error: f64,
}

/// Fits P(v) ∝ exp(−v/v₀) to the values v ≥ `from` by maximum likelihood.
///
/// For an exponential tail the density of v − from, given v ≥ from, is exp(−x/v₀)/v₀ whatever
/// happens below `from`, and its maximum-likelihood estimate is the mean excess, with
/// asymptotic standard error v₀/√n. This uses every value (no binning, no choice of bin width)
/// and is the estimator of the same model a straight-line fit of ln P(v) would fit. `None` for
/// fewer than two values in the tail.
pub fn exponential_tail(
    values: impl IntoIterator<Item = f64>,
    from: f64,
) -> Option<ExponentialTail> {
    let (mut n, mut sum) = (0usize, 0.0);
    for v in values {
        if v >= from {
            n += 1;
            sum += v - from;
        }
    }
    if n < 2 {
        return None;
    }
    let v0 = sum / n as f64;
    Some(ExponentialTail {
        from,
        samples: n,
        v0,
        v0_error: v0 / (n as f64).sqrt(),
    })
}
