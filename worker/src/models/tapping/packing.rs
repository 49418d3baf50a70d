//! Static packings of the tapping model: the initial random sequential adsorption (RSA) of
//! disks in a rectangle, and the per-tap geometric observables — packing height, bulk and
//! global packing density, and the largest overlap (a correctness check).
//!
//! Estimators (documented choices, SPEC §3 asks to state them):
//! - height `h`: the box width is cut into ⌊W/d⌋ equal columns; in each column that holds a
//!   disk centre the top of its highest disk (y + d/2) is taken; `h` is their mean — the mean
//!   height of the free surface;
//! - bulk density: disk centres counted in the window `[2d, W − 2d] × [2d, h − 3d]` (away from
//!   the walls, the floor and the rough free surface), times the disk area πd²/4, over the
//!   window's area. For a homogeneous packing this is unbiased; its spread is set by the disks
//!   cut by the window's edge (relative σ ≈ perimeter·d / area, about 1 % for N = 1000);
//! - global density: N·πd²/4 over W·h.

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

/// Bulk packing density in the window `[2d, W − 2d] × [2d, h − 3d]` (module doc); NaN if the
/// packing is too low for a window.
pub fn bulk_density(centres: &[[f64; 2]], d: f64, width: f64, h: f64) -> f64 {
    let (x0, x1, y0, y1) = (2.0 * d, width - 2.0 * d, 2.0 * d, h - 3.0 * d);
    if !(x1 > x0 && y1 > y0) {
        return f64::NAN;
    }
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
