//! Static packings of the tapping model: the initial random sequential adsorption (RSA) of
//! disks in a rectangle, and the per-tap geometric observables — packing height, bulk and
//! global packing density, and the largest overlap (a correctness check).
//!
//! Estimators (documented choices, stated in docs/tapping.md#observables):
//! - height `h`: the box width is cut into ⌊W/d⌋ equal columns; in each column that holds a
//!   disk centre the top of its highest disk (y + d/2) is taken; `h` is their mean — the mean
//!   height of the free surface;
//! - bulk density ([`bulk_density`]): the disks whose centres lie in the window
//!   `[2d, W − 2d] × [2d, h − 3d]` (away from the walls, the floor and the rough free surface),
//!   their area over the area of their Voronoi cells. The cells partition the plane, so every
//!   counted disk brings exactly its own share of space: the estimate is exact for any lattice
//!   whatever the window's position (a hexagonal packing gives π/(2√3) to rounding) and has no
//!   bias from layering. Counting centres in the window instead ([`window_count_density`],
//!   the estimator of the first engine version) is biased wherever the packing is layered
//!   against the window's edges: a flat floor layers the disks above it, and a layer whose
//!   centres fall just inside an edge is counted whole while only part of its strip is in the
//!   window. For a hexagonal packing of N ≈ 1000 on the floor that overestimates by 4–8 %;
//!   for the tapped packings, which order as they compact, by 0.02–0.03 in ρ
//!   (docs/tapping.md#observables; `figures/tapping/README.md` has the comparison);
//! - global density: N·πd²/4 over W·h.

use crate::structure::Disk;
use crate::structure::delaunay::triangulate;
use crate::structure::pores::polygon_area;
use crate::structure::voronoi::cell_polygon;
use crate::uniform::half_open01;
use rand_chacha::ChaCha20Rng;

/// Places `n` disks of diameter `d` by RSA inside `[0, width] × [0, height]` (whole disks
/// inside), trying at most `max_attempts` random centres. Returns the centres, or the number
/// placed when the attempts ran out.
pub fn rsa(
    n: usize,
    d: f64,
    width: f64,
    height: f64,
    max_attempts: u64,
    rng: &mut ChaCha20Rng,
) -> Result<Vec<[f64; 2]>, usize> {
    let r = 0.5 * d;
    let nx = ((width / d).floor() as usize).max(1);
    let ny = ((height / d).floor() as usize).max(1);
    let (cw, ch) = (width / nx as f64, height / ny as f64);
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut placed: Vec<[f64; 2]> = Vec::with_capacity(n);
    let mut attempts = 0u64;
    while placed.len() < n {
        if attempts >= max_attempts {
            return Err(placed.len());
        }
        attempts += 1;
        let x = r + (width - d) * half_open01(rng);
        let y = r + (height - d) * half_open01(rng);
        let cx = ((x / cw) as usize).min(nx - 1);
        let cy = ((y / ch) as usize).min(ny - 1);
        let mut free = true;
        'scan: for yy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for xx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for &k in &cells[yy * nx + xx] {
                    let [px, py] = placed[k as usize];
                    if (px - x) * (px - x) + (py - y) * (py - y) < d * d {
                        free = false;
                        break 'scan;
                    }
                }
            }
        }
        if free {
            cells[cy * nx + cx].push(placed.len() as u32);
            placed.push([x, y]);
        }
    }
    Ok(placed)
}

/// Mean height of the free surface (see the module doc).
pub fn height(centres: &[[f64; 2]], d: f64, width: f64) -> f64 {
    let ncol = ((width / d).floor() as usize).max(1);
    let mut top = vec![f64::NEG_INFINITY; ncol];
    for &[x, y] in centres {
        let c = ((x / width * ncol as f64) as usize).min(ncol - 1);
        top[c] = top[c].max(y + 0.5 * d);
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for t in top {
        if t.is_finite() {
            sum += t;
            count += 1;
        }
    }
    if count == 0 { 0.0 } else { sum / count as f64 }
}

/// The window of the bulk estimators: `[2d, W − 2d] × [2d, h − 3d]`, or `None` if the packing
/// is too low for one.
fn bulk_window(d: f64, width: f64, h: f64) -> Option<[f64; 4]> {
    let (x0, x1, y0, y1) = (2.0 * d, width - 2.0 * d, 2.0 * d, h - 3.0 * d);
    (x1 > x0 && y1 > y0).then_some([x0, x1, y0, y1])
}

/// Bulk packing density: disk area over Voronoi-cell area of the disks centred in the window
/// `[2d, W − 2d] × [2d, h − 3d]` (module doc); NaN if the packing is too low for a window or
/// its centres cannot be triangulated. Cost: one Delaunay triangulation, O(N log N).
pub fn bulk_density(centres: &[[f64; 2]], d: f64, width: f64, h: f64) -> f64 {
    let Some([x0, x1, y0, y1]) = bulk_window(d, width, h) else {
        return f64::NAN;
    };
    let disks: Vec<Disk> = centres.iter().map(|&[x, y]| Disk { x, y, d }).collect();
    let Ok(tri) = triangulate(&disks) else {
        return f64::NAN;
    };
    let (mut count, mut cells) = (0usize, 0.0);
    for (i, &[x, y]) in centres.iter().enumerate() {
        if !(x >= x0 && x < x1 && y >= y0 && y < y1) {
            continue;
        }
        match cell_polygon(&tri, i) {
            Some(cell) => {
                count += 1;
                cells += polygon_area(&cell);
            }
            None => return f64::NAN, // a hull disk inside the window: no bulk to measure
        }
    }
    if count == 0 {
        return f64::NAN;
    }
    count as f64 * std::f64::consts::PI * d * d / 4.0 / cells
}

/// Disk centres counted in the window `[2d, W − 2d] × [2d, h − 3d]`, times πd²/4, over the
/// window's area: the first engine version's bulk estimator, kept to show its layering bias
/// (module doc); NaN if the packing is too low for a window.
pub fn window_count_density(centres: &[[f64; 2]], d: f64, width: f64, h: f64) -> f64 {
    let Some([x0, x1, y0, y1]) = bulk_window(d, width, h) else {
        return f64::NAN;
    };
    let inside = centres
        .iter()
        .filter(|&&[x, y]| x >= x0 && x < x1 && y >= y0 && y < y1)
        .count();
    inside as f64 * std::f64::consts::PI * d * d / 4.0 / ((x1 - x0) * (y1 - y0))
}

/// Global packing density N·πd²/4 / (W·h).
pub fn global_density(n: usize, d: f64, width: f64, h: f64) -> f64 {
    n as f64 * std::f64::consts::PI * d * d / 4.0 / (width * h)
}

/// Largest overlap, in diameters, between two disks or a disk and a wall or the floor
/// (negative: the smallest gap). Cell-list search, O(N).
pub fn max_overlap(centres: &[[f64; 2]], d: f64, width: f64) -> f64 {
    let r = 0.5 * d;
    let mut worst = f64::NEG_INFINITY;
    let top = centres.iter().map(|p| p[1]).fold(d, f64::max) + d;
    let nx = ((width / d).floor() as usize).max(1);
    let ny = ((top / d).floor() as usize).max(1);
    let (cw, ch) = (width / nx as f64, top / ny as f64);
    let cell = |x: f64, y: f64| {
        (
            ((x / cw).floor().max(0.0) as usize).min(nx - 1),
            ((y / ch).floor().max(0.0) as usize).min(ny - 1),
        )
    };
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    for (k, &[x, y]) in centres.iter().enumerate() {
        let (cx, cy) = cell(x, y);
        cells[cy * nx + cx].push(k as u32);
        worst = worst
            .max((r - x) / d)
            .max((x + r - width) / d)
            .max((r - y) / d);
    }
    for (k, &[x, y]) in centres.iter().enumerate() {
        let (cx, cy) = cell(x, y);
        for yy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for xx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for &m in &cells[yy * nx + xx] {
                    if (m as usize) <= k {
                        continue;
                    }
                    let [px, py] = centres[m as usize];
                    let dist = ((px - x) * (px - x) + (py - y) * (py - y)).sqrt();
                    worst = worst.max((d - dist) / d);
                }
            }
        }
    }
    worst
}

/// The disks with fewer than two supporting contacts: a disk touching the floor (gap below
/// `(cutoff − 1)·d`) is supported; otherwise its supports are the disks within `cutoff·d`
/// whose centres lie below its own, and the side walls it touches (within the same gap), and
/// it needs two. Disks are sorted by height and scanned in a window of `cutoff·d`.
pub fn unsupported(positions: &[[f64; 2]], d: f64, width: f64, cutoff: f64) -> usize {
    let reach = cutoff * d;
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&a, &b| positions[a][1].total_cmp(&positions[b][1]));
    let mut count = 0;
    for (rank, &k) in order.iter().enumerate() {
        let y = positions[k][1];
        let below = order[..rank]
            .iter()
            .rev()
            .map(|&j| positions[j])
            .take_while(|q| y - q[1] <= reach);
        if !supported(positions[k], below, d, width, cutoff, true) {
            count += 1;
        }
    }
    count
}

/// Whether a disk at `at` is supported (see [`unsupported`]) by the floor, the side walls and
/// the disks `others` (any order; those out of reach, and with `below` those not below its
/// centre, are ignored).
pub fn supported(
    at: [f64; 2],
    others: impl Iterator<Item = [f64; 2]>,
    d: f64,
    width: f64,
    cutoff: f64,
    below: bool,
) -> bool {
    let reach = cutoff * d;
    let gap = (cutoff - 1.0) * d;
    let r = 0.5 * d;
    let [x, y] = at;
    if y - r < gap {
        return true;
    }
    let mut supports = usize::from(x - r < gap) + usize::from(width - r - x < gap);
    for [xj, yj] in others {
        if (yj < y || !below) && (x - xj).powi(2) + (y - yj).powi(2) < reach * reach {
            supports += 1;
            if supports >= 2 {
                return true;
            }
        }
    }
    supports >= 2
}

#[cfg(test)]
mod support_tests {
    use super::unsupported;

    #[test]
    fn a_disk_on_two_disks_or_the_floor_is_supported_and_one_on_a_single_disk_is_not() {
        let d = 0.1;
        // two disks on the floor, one resting in the groove between them: all supported
        let h = (0.75f64).sqrt() * d;
        let groove = [[0.3, 0.05], [0.4, 0.05], [0.35, 0.05 + h]];
        assert_eq!(unsupported(&groove, d, 1.0, 1.04), 0);
        // a disk balanced on top of one disk: unsupported
        let tower = [[0.3, 0.05], [0.3, 0.15]];
        assert_eq!(unsupported(&tower, d, 1.0, 1.04), 1);
        // the same against a wall: the wall is the second support
        let walled = [[0.05, 0.05], [0.05, 0.15]];
        assert_eq!(unsupported(&walled, d, 1.0, 1.04), 0);
    }
}
