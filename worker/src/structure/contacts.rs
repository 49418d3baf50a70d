//! Contacts between disks (thesis §5.1): the one place in the project where they are counted.
//!
//! Two disks i, j are in contact at cutoff c when their centre distance is at most c·σᵢⱼ, with
//! σᵢⱼ = (dᵢ + dⱼ)/2 their touching distance (for equal disks c·d: the thesis's d_c = 1.02d,
//! 1.04d, 1.06d). Only disk–disk contacts count (not walls or floor). Pairs are found with a
//! uniform cell grid ([`super::grid`]) of side ≥ c_max·d_max, so the cost is O(N) for any
//! packing of non-overlapping disks (a cell holds a bounded number of them).

use super::disk::Disk;
use super::grid::CellGrid;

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
    let grid = CellGrid::new(disks, reach * d_max);
    let mut pairs = Vec::with_capacity(3 * n);
    for (i, di) in disks.iter().enumerate() {
        let first = pairs.len();
        grid.around(i, |j| {
            if (j as usize) <= i {
                return;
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
        });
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
