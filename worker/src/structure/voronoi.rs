//! Voronoi cells of the disk centres (thesis §5.2, §5.4): which cells count as closed, their
//! area, perimeter, shape factor ζ = C²/(4πS) (eq. 5.4.1) and class G1–G8 (table 5.4.1).
//!
//! A cell is *closed* (measured) when it is a genuine cell of the packing, determined by disks
//! all around it. Three rules, each removing one kind of boundary:
//! 1. **hull**: the disk is not on the convex hull of the centres (a hull disk's cell is
//!    unbounded);
//! 2. **free surface**: none of the disk's Delaunay triangles is a free-surface triangle. Those
//!    are found by flooding inward from the hull across triangles whose circumradius exceeds
//!    [`StructureParameters::surface_circumradius`]·⟨d⟩ — voids open to the outside, wide
//!    enough to hold a disk. A void of that size enclosed by the packing (under an arch) is
//!    not reached by the flood, so its neighbours' cells are kept, as in the thesis;
//! 3. **walls**: every vertex of the cell (a circumcentre of one of the disk's triangles) lies
//!    inside the convex hull of the centres. A disk just inside the first layer along a wall
//!    (or the free surface) whose neighbours there are nearly aligned has a bounded cell
//!    reaching far outside the packing; this rule removes it. The centres lie inside the box,
//!    so does their hull: a cell passing this rule never reaches past a wall or the floor, and
//!    the rule needs no knowledge of the box.
//!
//! Area and perimeter are computed relative to the disk's centre (shoelace), so their rounding
//! error is relative to the cell size. ζ ≥ 1 for any cell (isoperimetric inequality), and for a
//! regular n-gon ζ = (n/π)·tan(π/n).
//!
//! [`StructureParameters::surface_circumradius`]: super::StructureParameters::surface_circumradius

use super::delaunay::{Triangulation, inside_convex};
use super::disk::Disk;
use std::collections::VecDeque;

/// The shape-factor classes of table 5.4.1 (lower bound inclusive, upper exclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ShapeClass {
    /// ζ < 1.108, nearly regular hexagons; yellow.
    G1,
    /// 1.108 ≤ ζ < 1.125; magenta.
    G2,
    /// 1.125 ≤ ζ < 1.130; cyan.
    G3,
    /// 1.130 ≤ ζ < 1.135; red.
    G4,
    /// 1.135 ≤ ζ < 1.140; green.
    G5,
    /// 1.140 ≤ ζ < 1.160; blue.
    G6,
    /// 1.160 ≤ ζ < 1.250; white.
    G7,
    /// ζ ≥ 1.250; black.
    G8,
}

impl ShapeClass {
    /// All classes in order.
    pub const ALL: [ShapeClass; 8] = [
        ShapeClass::G1,
        ShapeClass::G2,
        ShapeClass::G3,
        ShapeClass::G4,
        ShapeClass::G5,
        ShapeClass::G6,
        ShapeClass::G7,
        ShapeClass::G8,
    ];
    /// Upper class boundaries in ζ (table 5.4.1); G8 has none.
    pub const UPPER: [f64; 7] = [1.108, 1.125, 1.130, 1.135, 1.140, 1.160, 1.250];

    /// The class of shape factor ζ.
    pub fn of(zeta: f64) -> ShapeClass {
        let k = Self::UPPER.iter().take_while(|&&u| zeta >= u).count();
        Self::ALL[k]
    }

    /// Index 0..8 (G1 = 0).
    pub fn index(self) -> usize {
        self as usize
    }

    /// ζ range [lower, upper) of the class (lower 1 for G1, upper ∞ for G8).
    pub fn range(self) -> (f64, f64) {
        let k = self.index();
        let lo = if k == 0 { 1.0 } else { Self::UPPER[k - 1] };
        let hi = if k == 7 {
            f64::INFINITY
        } else {
            Self::UPPER[k]
        };
        (lo, hi)
    }

    /// The thesis's colour of the class (figure 5.4.1), as RGB.
    pub fn colour(self) -> [u8; 3] {
        match self {
            ShapeClass::G1 => [255, 255, 0],
            ShapeClass::G2 => [255, 0, 255],
            ShapeClass::G3 => [0, 255, 255],
            ShapeClass::G4 => [255, 0, 0],
            ShapeClass::G5 => [0, 160, 0],
            ShapeClass::G6 => [0, 0, 255],
            ShapeClass::G7 => [255, 255, 255],
            ShapeClass::G8 => [0, 0, 0],
        }
    }

    /// The colour's name.
    pub fn colour_name(self) -> &'static str {
        [
            "yellow", "magenta", "cyan", "red", "green", "blue", "white", "black",
        ][self.index()]
    }
}

/// One closed Voronoi cell.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VoronoiCell {
    /// Index of its disk in the input.
    pub disk: usize,
    /// Area S (length²).
    pub area: f64,
    /// Perimeter C (length).
    pub perimeter: f64,
    /// Shape factor ζ = C²/(4πS).
    pub shape_factor: f64,
    /// Class G1–G8 of ζ.
    pub class: ShapeClass,
    /// The cell's vertices (Voronoi vertices), counterclockwise; a degenerate (cocircular)
    /// neighbourhood repeats a vertex.
    pub vertices: Vec<[f64; 2]>,
}

/// The cell of disk i as a polygon (counterclockwise, possibly with repeated vertices where
/// the triangulation is degenerate), or `None` for a hull disk.
pub fn cell_polygon(tri: &Triangulation, i: usize) -> Option<Vec<[f64; 2]>> {
    if tri.on_hull[i] {
        return None;
    }
    Some(
        tri.fan(i)
            .iter()
            .map(|&t| tri.circumcircles[t as usize].0)
            .collect(),
    )
}

/// Marks the free-surface triangles: flooded from the hull across triangles with circumradius
/// above `max_circumradius`.
pub fn surface_triangles(tri: &Triangulation, max_circumradius: f64) -> Vec<bool> {
    let big = |t: usize| tri.circumcircles[t].1 > max_circumradius;
    let mut surface = vec![false; tri.triangles.len()];
    let mut queue = VecDeque::new();
    for t in 0..tri.triangles.len() {
        if tri.neighbours[t].iter().any(Option::is_none) && big(t) {
            surface[t] = true;
            queue.push_back(t);
        }
    }
    while let Some(t) = queue.pop_front() {
        for u in tri.neighbours[t].iter().flatten() {
            let u = *u as usize;
            if !surface[u] && big(u) {
                surface[u] = true;
                queue.push_back(u);
            }
        }
    }
    surface
}

/// The closed cells, in increasing disk order (rules in the module notes).
pub fn closed_cells(
    disks: &[Disk],
    tri: &Triangulation,
    surface_circumradius: f64,
) -> Vec<VoronoiCell> {
    let mean_d = disks.iter().map(|d| d.d).sum::<f64>() / disks.len() as f64;
    let surface = surface_triangles(tri, surface_circumradius * mean_d);
    // boundary points count as inside (a cell vertex exactly on the hull, as in a lattice)
    let slack = 1e-12 * mean_d;
    let mut cells = Vec::new();
    for i in 0..disks.len() {
        if tri.on_hull[i] || tri.fan(i).iter().any(|&t| surface[t as usize]) {
            continue;
        }
        let poly = cell_polygon(tri, i).expect("not on the hull");
        if !poly.iter().all(|&p| inside_convex(&tri.hull, p, slack)) {
            continue;
        }
        let o = [disks[i].x, disks[i].y];
        let (mut twice_area, mut perimeter) = (0.0, 0.0);
        for k in 0..poly.len() {
            let a = [poly[k][0] - o[0], poly[k][1] - o[1]];
            let q = poly[(k + 1) % poly.len()];
            let b = [q[0] - o[0], q[1] - o[1]];
            twice_area += a[0] * b[1] - a[1] * b[0];
            perimeter += (b[0] - a[0]).hypot(b[1] - a[1]);
        }
        let area = 0.5 * twice_area;
        let shape_factor = perimeter * perimeter / (4.0 * std::f64::consts::PI * area);
        cells.push(VoronoiCell {
            disk: i,
            area,
            perimeter,
            shape_factor,
            class: ShapeClass::of(shape_factor),
            vertices: poly,
        });
    }
    cells
}
