//! Collision dispatch: a popped contact event carried out by the Walton law (disk–disk and
//! disk–wall or floor), the counters and each disk's recent-collision record.

use super::*;

impl Engine {
    #[inline]
    pub(super) fn body(&self, k: usize) -> Body {
        let d = &self.disks[k];
        Body {
            v: [d.vx, d.vy],
            omega: d.spin,
            radius: self.radius,
            mass: if d.stopped { f64::INFINITY } else { self.mass },
        }
    }

    #[inline]
    pub(super) fn collide_pair(&mut self, i: u32, j: u32) {
        let (iu, ju) = (i as usize, j as usize);
        self.advance(iu);
        self.advance(ju);
        let dx = self.disks[iu].x - self.disks[ju].x;
        let dy = self.disks[iu].y - self.disks[ju].y;
        let dist = (dx * dx + dy * dy).sqrt();
        // Only an overlap can raise the maximum (which starts at 0): no division otherwise.
        let excess = self.cfg.diameter - dist;
        if excess > 0.0 {
            let overlap = excess / self.cfg.diameter;
            if overlap > self.max_overlap {
                self.max_overlap = overlap;
            }
        }
        let n = [dx / dist, dy / dist];
        let mut b1 = self.body(iu);
        let mut b2 = self.body(ju);
        collision::collide(&self.cfg.material, n, &mut b1, &mut b2);
        self.set_body(iu, &b1);
        self.set_body(ju, &b2);
        self.count_collision();
        if self.disks[ju].stopped {
            self.counters.collisions_stopped += 1;
        } else {
            self.counters.collisions_moving += 1;
        }
        if self.lifted[iu] || self.lifted[ju] {
            self.counters.collisions_lifted += 1;
        }
        self.record(iu, ju as u32);
        self.record(ju, iu as u32);
        self.after_collision(i, Partner::Disk(j));
        if !self.disks[ju].stopped {
            self.after_collision(j, Partner::Disk(i));
        }
        self.predict(i);
        self.predict(j);
    }

    #[inline]
    pub(super) fn collide_fixed(&mut self, i: u32, wall: Partner) {
        let iu = i as usize;
        self.advance(iu);
        let r = self.radius;
        let d = &self.disks[iu];
        let (n, gap) = match wall {
            Partner::LeftWall => ([1.0, 0.0], d.x - r),
            Partner::RightWall => ([-1.0, 0.0], self.cfg.width - r - d.x),
            Partner::Floor => ([0.0, 1.0], d.y - r),
            _ => (
                [0.0, -1.0],
                self.cfg.ceiling.unwrap_or(f64::INFINITY) - r - d.y,
            ),
        };
        let overlap = -gap / self.cfg.diameter;
        if overlap > self.max_overlap {
            self.max_overlap = overlap;
        }
        let mut b1 = self.body(iu);
        let mut b2 = Body {
            v: [0.0, 0.0],
            omega: 0.0,
            radius: r,
            mass: f64::INFINITY,
        };
        collision::collide(&self.cfg.material, n, &mut b1, &mut b2);
        self.set_body(iu, &b1);
        self.count_collision();
        if wall == Partner::Floor {
            self.counters.collisions_floor += 1;
        } else {
            self.counters.collisions_wall += 1;
        }
        if self.lifted[iu] {
            self.counters.collisions_lifted += 1;
        }
        let code = wall.code(self.disks.len());
        self.record(iu, code);
        self.after_collision(i, wall);
        self.predict(i);
    }

    /// Counts a collision at the current time (all, zero-time, and its time).
    #[inline]
    pub(super) fn count_collision(&mut self) {
        self.counters.collisions += 1;
        if self.now - self.last_collision < ZERO_TIME {
            self.counters.collisions_zero_time += 1;
        }
        self.last_collision = self.now;
        self.times.add(self.now);
    }

    #[inline]
    pub(super) fn set_body(&mut self, k: usize, b: &Body) {
        let d = &mut self.disks[k];
        if d.stopped {
            return;
        }
        d.vx = b.v[0];
        d.vy = b.v[1];
        d.spin = b.omega;
        d.count += 1;
    }

    #[inline]
    pub(super) fn record(&mut self, k: usize, partner: u32) {
        if self.disks[k].stopped || self.cfg.stopping.is_none() {
            return;
        }
        let h = self.rules.history;
        let d = &self.disks[k];
        let slot = k * h + self.hist_head[k] as usize;
        self.hist[slot] = Record {
            time: self.now,
            speed2: d.vx * d.vx + d.vy * d.vy,
            spin: d.spin.abs(),
            partner,
        };
        let next = self.hist_head[k] as usize + 1;
        self.hist_head[k] = if next == h { 0 } else { next as u32 }; // (head + 1) mod h
        if (self.hist_len[k] as usize) < h {
            self.hist_len[k] += 1;
        }
    }
}
