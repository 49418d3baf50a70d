//! The Delaunay triangulation of the disk centres (built by `spade` with exact predicates),
//! copied into plain index arrays: triangles, their neighbours across each edge, each disk's
//! fan of triangles in counterclockwise order, the convex hull, and each triangle's
//! circumcircle (a vertex of the Voronoi diagram).
//!
//! Cocircular points (a square lattice) make the Delaunay triangulation non-unique: `spade`
//! picks one diagonal of each square, deterministically. Everything computed from it here is
//! independent of that choice: the two triangles of a square share their circumcentre, so a
//! Voronoi cell merely gets a repeated vertex (a zero-length edge, harmless in its area and
//! perimeter), and the free volume of each half-square is the same (see [`super::pores`]).

use super::disk::Disk;
use super::error::StructureError;
use spade::{DelaunayTriangulation, Point2, Triangulation as _};

/// The triangulation in index form.
#[derive(Debug, Clone)]
pub struct Triangulation {
    /// Per triangle, its three disks in counterclockwise order.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle and edge k (from corner k to corner k + 1), the triangle across it, or
    /// `None` where the edge is on the convex hull.
    pub neighbours: Vec<[Option<u32>; 3]>,
    /// Per triangle, its circumcentre (a Voronoi vertex) and circumradius.
    pub circumcircles: Vec<([f64; 2], f64)>,
    /// Per disk, whether it is a vertex of the convex hull's boundary (its Voronoi cell is
    /// unbounded).
    pub on_hull: Vec<bool>,
    /// `fan_start[i]..fan_start[i + 1]` indexes `fan`: disk i's triangles in counterclockwise
    /// order around it (for a hull disk, the open fan, starting anywhere).
    pub fan_start: Vec<u32>,
    /// Triangle indices of all fans, concatenated.
    pub fan: Vec<u32>,
    /// The convex hull as a strictly convex counterclockwise polygon (collinear hull points
    /// removed).
    pub hull: Vec<[f64; 2]>,
}

impl Triangulation {
    /// Disk i's triangles, counterclockwise.
    pub fn fan(&self, i: usize) -> &[u32] {
        &self.fan[self.fan_start[i] as usize..self.fan_start[i + 1] as usize]
    }
}

/// Circumcentre and circumradius of the triangle a, b, c (computed relative to a, so the
/// rounding error is relative to the triangle's size, not to the coordinates' magnitude).
/// A degenerate (collinear) triangle gives infinite values.
pub fn circumcircle(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> ([f64; 2], f64) {
    let (bx, by) = (b[0] - a[0], b[1] - a[1]);
    let (cx, cy) = (c[0] - a[0], c[1] - a[1]);
    let det = 2.0 * (bx * cy - by * cx);
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let ux = (cy * b2 - by * c2) / det;
    let uy = (bx * c2 - cx * b2) / det;
    ([a[0] + ux, a[1] + uy], ux.hypot(uy))
}

/// Builds the triangulation of the disk centres. Fails if all centres are collinear.
pub fn triangulate(disks: &[Disk]) -> Result<Triangulation, StructureError> {
    let points: Vec<Point2<f64>> = disks
        .iter()
        .map(|d| spade::mitigate_underflow(Point2::new(d.x, d.y)))
        .collect();
    let dt = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(points)
        .map_err(|e| StructureError::Triangulation(format!("{e:?}")))?;
    if dt.num_vertices() != disks.len() {
        // duplicates are refused earlier as overlaps; this is a safety net
        return Err(StructureError::Triangulation(
            "two disks have the same centre".into(),
        ));
    }
    if dt.num_inner_faces() == 0 {
        return Err(StructureError::Collinear);
    }
    let n_tri = dt.num_inner_faces();
    let mut triangles = Vec::with_capacity(n_tri);
    let mut neighbours = Vec::with_capacity(n_tri);
    let mut circumcircles = Vec::with_capacity(n_tri);
    for face in dt.inner_faces() {
        // spade's inner faces are numbered 1..=n (0 is the outer face)
        debug_assert_eq!(face.fix().index(), triangles.len() + 1);
        let v = face.vertices();
        let idx = [0, 1, 2].map(|k| v[k].fix().index() as u32);
        let edges = face.adjacent_edges();
        let across = [0, 1, 2].map(|k| {
            let f = edges[k].rev().face();
            if f.is_outer() {
                None
            } else {
                Some((f.fix().index() - 1) as u32)
            }
        });
        let p = idx.map(|i| [disks[i as usize].x, disks[i as usize].y]);
        triangles.push(idx);
        neighbours.push(across);
        circumcircles.push(circumcircle(p[0], p[1], p[2]));
    }
    let mut on_hull = vec![false; disks.len()];
    let mut fan_start = Vec::with_capacity(disks.len() + 1);
    let mut fan = Vec::with_capacity(3 * n_tri);
    fan_start.push(0);
    for vertex in dt.vertices() {
        let i = vertex.fix().index();
        debug_assert_eq!(i + 1, fan_start.len());
        let mut open_at = None;
        let start = fan.len();
        for e in vertex.out_edges() {
            let f = e.face();
            if f.is_outer() {
                on_hull[i] = true;
                open_at = Some(fan.len() - start);
            } else {
                fan.push((f.fix().index() - 1) as u32);
            }
        }
        // a hull disk's fan starts after the outer face, so it is contiguous
        if let Some(k) = open_at {
            fan[start..].rotate_left(k);
        }
        fan_start.push(fan.len() as u32);
    }
    let hull_points: Vec<[f64; 2]> = (0..disks.len())
        .filter(|&i| on_hull[i])
        .map(|i| [disks[i].x, disks[i].y])
        .collect();
    Ok(Triangulation {
        triangles,
        neighbours,
        circumcircles,
        on_hull,
        fan_start,
        fan,
        hull: convex_hull(hull_points),
    })
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Andrew's monotone chain: the strictly convex hull, counterclockwise.
pub fn convex_hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// Whether `q` is inside the strictly convex counterclockwise polygon `hull` or within
/// `slack` (a length) outside its boundary. O(log h).
pub fn inside_convex(hull: &[[f64; 2]], q: [f64; 2], slack: f64) -> bool {
    let n = hull.len();
    if n < 3 {
        return false;
    }
    let edge_ok = |a: [f64; 2], b: [f64; 2]| {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        cross(a, b, q) >= -slack * len
    };
    let p0 = hull[0];
    // locate the wedge p0, p[k], p[k+1] holding q's direction
    if cross(p0, hull[1], q) < 0.0 {
        return edge_ok(p0, hull[1]);
    }
    if cross(p0, hull[n - 1], q) > 0.0 {
        return edge_ok(hull[n - 1], p0);
    }
    let (mut lo, mut hi) = (1, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if cross(p0, hull[mid], q) >= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    edge_ok(hull[lo], hull[hi])
}
