//! Event prediction: the earliest event of a moving disk (contacts with walls, floor, ceiling, the
//! moving and stopped disks of its neighbourhood, its cell crossing), and cell crossings.

use super::*;

impl Engine {
    /// Earliest event of disk `i` (moving) from now: returns (dt, partner). With `crossings`
    /// the cell crossings count; `reach` is the neighbourhood (1: 3×3); contacts later than
    /// `horizon` are not searched for.
    ///
    /// The answer is defined by one order of candidates — left wall, right wall, floor,
    /// ceiling, cell crossings, moving partners, stopped partners — each replacing the best so
    /// far only when strictly earlier (a tie goes to the first), the stopped ones searched only
    /// up to the best so far (their quartic solve depends on that horizon). The moving
    /// partners are searched before the fixed candidates, though, and a fixed candidate's time
    /// (a square root and a division) is computed only when a cheap bound cannot show it
    /// strictly later than the best moving one ([`contact::provably_after`]): the winner of
    /// the first two groups is the same — the fixed one when it is earlier than or equal to
    /// the moving one, and a candidate skipped is strictly later than that — and so is the
    /// horizon handed to the stopped partners.
    #[inline]
    pub(super) fn earliest(
        &self,
        i: u32,
        crossings: bool,
        reach: usize,
        horizon: f64,
    ) -> (f64, Partner) {
        let iu = i as usize;
        let d = &self.disks[iu];
        let (x, y, vx, vy) = (d.x, d.y, d.vx, d.vy);
        debug_assert!(d.t == self.now);
        let r = self.radius;
        let g = self.cfg.gravity;
        let consider = |t: Option<f64>, p: Partner, best: &mut f64, partner: &mut Partner| {
            if let Some(t) = t
                && t < *best
            {
                *best = t;
                *partner = p;
            }
        };
        let sigma = self.cfg.diameter;
        let now = self.now;
        // Moving partners (cheap); the stopped ones are kept for the end.
        let mut best = horizon;
        let mut partner = Partner::Nothing;
        let mut stopped_buf = [0u32; 64];
        let mut n_stopped = 0usize;
        let mut overflow = false;
        self.for_neighbours(d.cell, reach, |j| {
            if j == i {
                return;
            }
            let dj = &self.disks[j as usize];
            if dj.stopped {
                if n_stopped < stopped_buf.len() {
                    stopped_buf[n_stopped] = j;
                    n_stopped += 1;
                } else {
                    overflow = true;
                }
                return;
            }
            let (xj, yj, vxj, vyj) = self.at(j as usize, now);
            let t =
                contact::linear_pair_before([x - xj, y - yj], [vx - vxj, vy - vyj], sigma, best);
            consider(t, Partner::Disk(j), &mut best, &mut partner);
        });
        let moving_best = best;
        // Fixed candidates, in their order, from the horizon; each is skipped when the time to
        // close its gap — at most the approach speed (and g, for a drop) — is provably
        // strictly later than `moving_best`.
        let later = |gap: f64, speed: f64, accel: f64| {
            contact::provably_after(gap, speed.max(0.0), accel, moving_best)
        };
        let mut fixed_best = horizon;
        let mut fixed = Partner::Nothing;
        if !later(x - r, -vx, 0.0) {
            consider(
                contact::wall(x - r, -vx),
                Partner::LeftWall,
                &mut fixed_best,
                &mut fixed,
            );
        }
        let gap = self.cfg.width - r - x;
        if !later(gap, vx, 0.0) {
            consider(
                contact::wall(gap, vx),
                Partner::RightWall,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if !later(y - r, -vy, g) {
            consider(
                contact::floor(y - r, vy, g),
                Partner::Floor,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if let Some(c) = self.cfg.ceiling {
            consider(
                contact::wall(c - r - y, vy),
                Partner::Ceiling,
                &mut fixed_best,
                &mut fixed,
            );
        }
        if crossings {
            let cx = d.cell as usize % self.nx;
            let cy = d.cell as usize / self.nx;
            if vx > 0.0 && cx + 1 < self.nx {
                let gap = (cx + 1) as f64 * self.cw - x;
                if !later(gap, vx, 0.0) {
                    let t = (gap / vx).max(0.0);
                    consider(Some(t), Partner::CellRight, &mut fixed_best, &mut fixed);
                }
            } else if vx < 0.0 && cx > 0 {
                let toward = cx as f64 * self.cw - x;
                // (−toward)/(−vx) is the same quotient, bit for bit.
                if !later(-toward, -vx, 0.0) {
                    let t = (toward / vx).max(0.0);
                    consider(Some(t), Partner::CellLeft, &mut fixed_best, &mut fixed);
                }
            }
            // Whether the disk reaches the row above decides whether the one below counts.
            let mut up = None;
            if cy + 1 < self.ny && vy > 0.0 {
                let gap = ((cy + 1) as f64 * self.ch - y).max(0.0);
                if g == 0.0 {
                    up = Some((gap, None));
                } else {
                    let disc = vy * vy - 2.0 * g * gap;
                    if disc >= 0.0 {
                        up = Some((gap, Some(disc)));
                    }
                }
            }
            if let Some((gap, disc)) = up {
                // The computed time is at least fl(gap / vy) (the computed √disc is at most
                // v_y when v_y² is normal), so the bound for a uniform approach holds for it.
                if !(vy * vy >= f64::MIN_POSITIVE && later(gap, vy, 0.0)) {
                    let t = match disc {
                        None => gap / vy,
                        Some(disc) => 2.0 * gap / (vy + disc.sqrt()),
                    };
                    consider(Some(t), Partner::CellUp, &mut fixed_best, &mut fixed);
                }
            } else if cy > 0 {
                let gap = y - cy as f64 * self.ch;
                if !later(gap, -vy, g) {
                    let t = contact::floor(gap, vy, g);
                    consider(t, Partner::CellDown, &mut fixed_best, &mut fixed);
                }
            }
        }
        if fixed != Partner::Nothing && fixed_best <= best {
            best = fixed_best;
            partner = fixed;
        }
        // Stopped partners, with the horizon found so far.
        let against = |j: u32, best: &mut f64, partner: &mut Partner| {
            let dj = &self.disks[j as usize];
            let t = contact::against_stopped([x - dj.x, y - dj.y], [vx, vy], g, sigma, *best);
            consider(t, Partner::Disk(j), best, partner);
        };
        for &j in &stopped_buf[..n_stopped] {
            against(j, &mut best, &mut partner);
        }
        if overflow {
            // Dense 5×5 scans may exceed the buffer: visit the stopped ones directly.
            let mut rest = Vec::new();
            self.for_neighbours(d.cell, reach, |j| {
                if j != i && self.disks[j as usize].stopped && !stopped_buf.contains(&j) {
                    rest.push(j);
                }
            });
            for j in rest {
                against(j, &mut best, &mut partner);
            }
        }
        (best, partner)
    }

    #[inline]
    pub(super) fn predict(&mut self, i: u32) {
        let iu = i as usize;
        if self.disks[iu].stopped {
            self.queue.remove(i);
            return;
        }
        self.advance(iu);
        let (dt, partner) = self.earliest(i, true, 1, f64::INFINITY);
        let partner_count = match partner {
            Partner::Disk(j) => self.disks[j as usize].count,
            _ => 0,
        };
        let time = self.now + dt;
        self.pred[iu] = Prediction {
            time,
            partner,
            partner_count,
        };
        if partner == Partner::Nothing {
            self.queue.remove(i);
        } else {
            self.queue.set(i, time);
        }
    }

    // ----- events -----

    #[inline]
    pub(super) fn cross(&mut self, i: u32, dir: Partner) {
        let iu = i as usize;
        self.advance(iu);
        let c = self.disks[iu].cell as usize;
        let nc = match dir {
            Partner::CellLeft => c - 1,
            Partner::CellRight => c + 1,
            Partner::CellDown => c - self.nx,
            _ => c + self.nx,
        };
        self.disks[iu].cell = nc as u32;
        self.relink(i, c, nc);
        self.predict(i);
    }
}
