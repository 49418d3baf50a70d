//! Contacts between disks (thesis §5.1): the one place in the project where they are counted.
//!
//! Two disks i, j are in contact at cutoff c when their centre distance is at most c·σᵢⱼ, with
//! σᵢⱼ = (dᵢ + dⱼ)/2 their touching distance (for equal disks c·d: the thesis's d_c = 1.02d,
//! 1.04d, 1.06d). Only disk–disk contacts count (not walls or floor). Pairs are found with a
//! uniform cell grid of side ≥ c_max·d_max, so the cost is O(N) for any packing whose disks
//! are not all crowded into a few cells; the grid has at most about 4N cells, whatever the
//! extent of the packing.

use super::Disk;

/// A pair of disks closer than the largest cutoff.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearPair {
    /// The disk with the smaller index.
    pub i: u32,
    /// The other disk.
    pub j: u32,
    /// Centre distance over the touching distance σᵢⱼ = (dᵢ + dⱼ)/2 (1 = touching, < 1 overlap).
    pub gap_ratio: f64,
}

/// Every pair whose centre distance is at most `reach`·σᵢⱼ, in increasing (i, j) order.
pub fn near_pairs(disks: &[Disk], reach: f64) -> Vec<NearPair> {
    let n = disks.len();
    if n < 2 {
        return Vec::new();
    }
    let d_max = disks.iter().map(|d| d.d).fold(0.0, f64::max);
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for d in disks {
        x0 = x0.min(d.x);
        x1 = x1.max(d.x);
        y0 = y0.min(d.y);
        y1 = y1.max(d.y);
    }
    let mut side = reach * d_max;
    // cap the grid at ~4N cells (a sparse packing in a large box)
    let cells_for = |s: f64| ((x1 - x0) / s + 1.0) * ((y1 - y0) / s + 1.0);
    while cells_for(side) > 4.0 * n as f64 + 16.0 {
        side *= 1.5;
    }
    let nx = ((x1 - x0) / side) as usize + 1;
    let ny = ((y1 - y0) / side) as usize + 1;
    let cell_of = |d: &Disk| {
        let cx = (((d.x - x0) / side) as usize).min(nx - 1);
        let cy = (((d.y - y0) / side) as usize).min(ny - 1);
        cy * nx + cx
    };
    // counting sort of the disks by cell (CSR)
    let mut start = vec![0u32; nx * ny + 1];
    let cell: Vec<usize> = disks.iter().map(cell_of).collect();
    for &c in &cell {
        start[c + 1] += 1;
    }
    for k in 0..nx * ny {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; n];
    for (i, &c) in cell.iter().enumerate() {
        members[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    let mut pairs = Vec::with_capacity(3 * n);
    for (i, di) in disks.iter().enumerate() {
        let (cx, cy) = (cell[i] % nx, cell[i] / nx);
        let first = pairs.len();
        for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                let c = gy * nx + gx;
                for &j in &members[start[c] as usize..start[c + 1] as usize] {
                    if (j as usize) <= i {
                        continue;
                    }
                    let dj = &disks[j as usize];
                    let sigma = 0.5 * (di.d + dj.d);
                    let dist = (dj.x - di.x).hypot(dj.y - di.y);
                    if dist <= reach * sigma {
                        pairs.push(NearPair {
                            i: i as u32,
                            j,
                            gap_ratio: dist / sigma,
                        });
                    }
                }
            }
        }
        pairs[first..].sort_by_key(|p| p.j);
    }
    pairs
}

/// Per disk, its number of contacts at cutoff `cutoff` (relative to σᵢⱼ), from `pairs` found
/// with a reach ≥ `cutoff`.
pub fn contact_numbers(n: usize, pairs: &[NearPair], cutoff: f64) -> Vec<u32> {
    let mut count = vec![0u32; n];
    for p in pairs.iter().filter(|p| p.gap_ratio <= cutoff) {
        count[p.i as usize] += 1;
        count[p.j as usize] += 1;
    }
    count
}

/// Per disk, its number of contacts at each cutoff (relative to σᵢⱼ): `result[k][i]` for
/// cutoff k and disk i. O(N) (see the module notes).
pub fn count_contacts(disks: &[Disk], cutoffs: &[f64]) -> Vec<Vec<u32>> {
    let reach = cutoffs.iter().copied().fold(0.0, f64::max);
    let pairs = near_pairs(disks, reach);
    cutoffs
        .iter()
        .map(|&c| contact_numbers(disks.len(), &pairs, c))
        .collect()
}
