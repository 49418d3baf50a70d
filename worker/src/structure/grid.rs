//! A uniform cell grid over the disk centres (counting-sorted, CSR layout), for O(1)
//! neighbourhood queries: the contact search and the disks reaching into a Delaunay triangle.
//! The grid has at most about 4N cells, whatever the extent of the packing (the cell side is
//! enlarged for a sparse packing in a large box).

use super::disk::Disk;

/// Disks binned by cell.
#[derive(Debug, Clone)]
pub struct CellGrid {
    x0: f64,
    y0: f64,
    side: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    members: Vec<u32>,
    /// Cell of each disk.
    cell: Vec<usize>,
}

impl CellGrid {
    /// Bins `disks` into cells of side at least `min_side` (> 0).
    pub fn new(disks: &[Disk], min_side: f64) -> CellGrid {
        let n = disks.len();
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
        if n == 0 {
            (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let mut side = min_side;
        let cells_for = |s: f64| ((x1 - x0) / s + 1.0) * ((y1 - y0) / s + 1.0);
        while cells_for(side) > 4.0 * n as f64 + 16.0 {
            side *= 1.5;
        }
        let nx = ((x1 - x0) / side) as usize + 1;
        let ny = ((y1 - y0) / side) as usize + 1;
        let mut grid = CellGrid {
            x0,
            y0,
            side,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            members: vec![0; n],
            cell: Vec::with_capacity(n),
        };
        for d in disks {
            let (cx, cy) = grid.coords(d.x, d.y);
            grid.cell.push(cy * nx + cx);
        }
        for &c in &grid.cell {
            grid.start[c + 1] += 1;
        }
        for k in 0..nx * ny {
            grid.start[k + 1] += grid.start[k];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in grid.cell.iter().enumerate() {
            grid.members[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    /// Cell coordinates of a point (clamped to the grid).
    fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.x0) / self.side).max(0.0) as usize;
        let cy = ((y - self.y0) / self.side).max(0.0) as usize;
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }

    /// Disks in the cells overlapping the box [x_lo, x_hi] × [y_lo, y_hi] (a superset of those
    /// whose centre is inside it).
    pub fn in_box(&self, lo: [f64; 2], hi: [f64; 2], mut f: impl FnMut(u32)) {
        let (ax, ay) = self.coords(lo[0], lo[1]);
        let (bx, by) = self.coords(hi[0], hi[1]);
        for gy in ay..=by {
            for gx in ax..=bx {
                let c = gy * self.nx + gx;
                for &j in &self.members[self.start[c] as usize..self.start[c + 1] as usize] {
                    f(j);
                }
            }
        }
    }

    /// Disks in disk i's cell and the 8 around it.
    pub fn around(&self, i: usize, mut f: impl FnMut(u32)) {
        let (cx, cy) = (self.cell[i] % self.nx, self.cell[i] / self.nx);
        for gy in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(self.nx - 1) {
                let c = gy * self.nx + gx;
                for &j in &self.members[self.start[c] as usize..self.start[c + 1] as usize] {
                    f(j);
                }
            }
        }
    }
}
