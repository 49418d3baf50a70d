//! The cell grid of the engine: which cell a point is in, the disks' array kept cell after cell,
//! moving a disk between cells, and the scan of a neighbourhood of cells.

use super::*;

impl Engine {
    #[inline]
    pub(super) fn cell_of(&self, x: f64, y: f64) -> u32 {
        let cx = ((x / self.cw).floor().max(0.0) as usize).min(self.nx - 1);
        let cy = ((y / self.ch).floor().max(0.0) as usize).min(self.ny - 1);
        (cy * self.nx + cx) as u32
    }

    /// Fills the cell lists from the disks' cells, each cell's disks in decreasing index (the
    /// order of entering them one by one in increasing index, most recent first).
    #[inline]
    pub(super) fn build_cells(&mut self) {
        let cells = self.nx * self.ny;
        let mut count = vec![0u32; cells + 1];
        for d in &self.disks {
            count[d.cell as usize + 1] += 1;
        }
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        self.cell_start.copy_from_slice(&count);
        let mut fill = count;
        for k in (0..self.disks.len()).rev() {
            let c = self.disks[k].cell as usize;
            self.members[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
    }

    /// Moves disk `k` from cell `from` to the front of cell `to` (possibly the same), keeping
    /// the order of every other disk: the members between the two places shift by one and the
    /// cell starts between them move with them — O(distance between the cells).
    #[inline]
    pub(super) fn relink(&mut self, k: u32, from: usize, to: usize) {
        let lo = self.cell_start[from] as usize;
        let hi = self.cell_start[from + 1] as usize;
        let p = lo
            + self.members[lo..hi]
                .iter()
                .position(|&m| m == k)
                .expect("disk in its cell");
        if from < to {
            let front = self.cell_start[to] as usize;
            self.members[p..front].rotate_left(1);
            for c in from + 1..=to {
                self.cell_start[c] -= 1;
            }
        } else {
            let front = self.cell_start[to] as usize;
            self.members[front..=p].rotate_right(1);
            for c in to + 1..=from {
                self.cell_start[c] += 1;
            }
        }
    }

    /// Calls `f` for every disk in the cells within `reach` cells of `cell` (3×3 for reach 1).
    #[inline]
    pub(super) fn for_neighbours(&self, cell: u32, reach: usize, mut f: impl FnMut(u32)) {
        let cx = cell as usize % self.nx;
        let cy = cell as usize / self.nx;
        let x0 = cx.saturating_sub(reach);
        let x1 = (cx + reach).min(self.nx - 1);
        let y0 = cy.saturating_sub(reach);
        let y1 = (cy + reach).min(self.ny - 1);
        // The cells x0..=x1 of a row are adjacent in `members`: one run per row, visited in
        // the same order as cell by cell.
        for yy in y0..=y1 {
            let row = yy * self.nx;
            let a = self.cell_start[row + x0] as usize;
            let b = self.cell_start[row + x1 + 1] as usize;
            for &k in &self.members[a..b] {
                f(k);
            }
        }
    }

    // ----- prediction -----
}
