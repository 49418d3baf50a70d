//! The settle policy (docs/tapping.md#stopping-and-lifting): after a collision, whether the disk
//! stops (speed, rate, support), and the lifting of a disk that keeps hitting one partner.

use super::*;

impl Engine {
    /// Stopping criteria and lifting for moving disk `k` after a collision with `partner`.
    #[inline]
    pub(super) fn after_collision(&mut self, k: u32, partner: Partner) {
        if self.cfg.stopping.is_none() || self.disks[k as usize].stopped {
            return;
        }
        let ku = k as usize;
        let h = self.rules.history;
        if (self.hist_len[ku] as usize) < h {
            return;
        }
        let rules = self.rules;
        let v_thr = (rules.speed_growth * self.cfg.gravity * self.now).min(rules.speed2_max.sqrt());
        let s2_thr = v_thr * v_thr;
        let spin_thr = rules.spin_factor * v_thr / self.cfg.diameter;
        let recs = &self.hist[ku * h..(ku + 1) * h];
        let too_fast = recs.iter().any(|r| r.speed2 > s2_thr || r.spin > spin_thr);
        // The ring is full: its oldest record is at the write position, the newest before it.
        let head = self.hist_head[ku] as usize;
        let t_first = recs[head].time;
        let t_last = recs[if head == 0 { h - 1 } else { head - 1 }].time; // (head − 1) mod h
        let collisions = self.counters.collisions;
        let rate = collisions > rules.rate_min_collisions
            && (t_last - t_first) * rules.rate_factor < self.now / collisions as f64;
        let may_stop = (!too_fast || rate) && self.may_stop(ku);
        if !too_fast && may_stop {
            self.stop(k, StopCause::Speed, true);
        } else if rate && may_stop {
            self.stop(k, StopCause::Rate, true);
        } else if self.same_partner(ku) && self.may_lift_off(partner) {
            let kind = match partner {
                Partner::Disk(j) if !self.disks[j as usize].stopped => 0,
                Partner::Disk(_) => 1,
                Partner::Floor => 2,
                _ => 3,
            };
            self.counters.lifts_off[kind] += 1;
            match rules.lift_move {
                LiftMove::Engine => self.lift(k, partner),
                LiftMove::Program => self.lift_program(k, partner),
                LiftMove::Stop => self.stop(k, StopCause::Lift, true),
            }
        }
    }

    /// Whether the last `history` collisions of disk `k` (a full ring) were all with one partner.
    #[inline]
    pub(super) fn same_partner(&self, k: usize) -> bool {
        let h = self.rules.history;
        let recs = &self.hist[k * h..(k + 1) * h];
        recs.iter().all(|r| r.partner == recs[0].partner)
    }

    /// Freezes disk `k`; with `refresh`, re-predicts its moving neighbours.
    #[inline]
    pub(super) fn stop(&mut self, k: u32, cause: StopCause, refresh: bool) {
        let ku = k as usize;
        self.advance(ku);
        let v_thr = (self.rules.speed_growth * self.cfg.gravity * self.now)
            .min(self.rules.speed2_max.sqrt());
        let d = &mut self.disks[ku];
        if d.vx * d.vx + d.vy * d.vy > v_thr * v_thr {
            self.counters.stopped_moving += 1;
        }
        d.vx = 0.0;
        d.vy = 0.0;
        d.spin = 0.0;
        d.stopped = true;
        d.count += 1;
        self.queue.remove(k);
        self.moving -= 1;
        match cause {
            StopCause::Speed => self.counters.stopped_by_speed += 1,
            StopCause::Rate => self.counters.stopped_by_rate += 1,
            StopCause::Lift => self.counters.stopped_by_lift += 1,
            StopCause::Cap => self.counters.stopped_by_cap += 1,
        }
        if refresh {
            let mut around = Vec::new();
            self.for_neighbours(self.disks[ku].cell, 1, |j| {
                if !self.disks[j as usize].stopped {
                    around.push(j);
                }
            });
            for j in around {
                self.predict(j);
            }
        }
    }

    /// The lifting procedure (docs/tapping.md#stopping-and-lifting) for disk `k`, which hit
    /// `partner` `history` times in a row without slowing down (see the module doc).
    #[inline]
    pub(super) fn lift(&mut self, k: u32, partner: Partner) {
        let ku = k as usize;
        self.advance(ku);
        let r = self.radius;
        let dia = self.cfg.diameter;
        let (x, y) = (self.disks[ku].x, self.disks[ku].y);
        let u = match partner {
            Partner::Disk(j) => {
                let (xj, yj, _, _) = self.at(j as usize, self.now);
                let (dx, dy) = (x - xj, y - yj);
                let l = (dx * dx + dy * dy).sqrt();
                [dx / l, dy / l]
            }
            Partner::LeftWall => [1.0, 0.0],
            Partner::RightWall => [-1.0, 0.0],
            Partner::Floor => [0.0, 1.0],
            _ => [0.0, -1.0],
        };
        let mut s = self.rules.lift_max * dia;
        let now = self.now;
        self.for_neighbours(self.disks[ku].cell, 2, |m| {
            if m == k || Partner::Disk(m) == partner {
                return;
            }
            let (xm, ym, _, _) = self.at(m as usize, now);
            let w = [x - xm, y - ym];
            let a = w[0] * w[0] + w[1] * w[1] - dia * dia;
            let b = dia - (w[0] * u[0] + w[1] * u[1]);
            if b > 0.0 {
                s = s.min(0.5 * a / b);
            }
        });
        // Walls and floor: their gap after the move must stay ≥ s.
        let fixed = [
            (Partner::LeftWall, x - r, u[0]),
            (Partner::RightWall, self.cfg.width - r - x, -u[0]),
            (Partner::Floor, y - r, u[1]),
        ];
        for (p, gap, along) in fixed {
            if p != partner && along < 1.0 {
                s = s.min(gap / (1.0 - along));
            }
        }
        if let Some(c) = self.cfg.ceiling
            && partner != Partner::Ceiling
            && -u[1] < 1.0
        {
            s = s.min((c - r - y) / (1.0 + u[1]));
        }
        let mut s = s.max(0.0);
        let g = self.cfg.gravity;
        let d = &mut self.disks[ku];
        let rise = s * u[1];
        if rise > 0.0 && g > 0.0 {
            let v2 = d.vx * d.vx + d.vy * d.vy;
            let cost = 2.0 * g * rise;
            if v2 >= cost {
                let f = ((v2 - cost) / v2).sqrt();
                d.vx *= f;
                d.vy *= f;
            } else {
                s = v2 / (2.0 * g * u[1]);
                d.vx = 0.0;
                d.vy = 0.0;
            }
        }
        d.x += s * u[0];
        d.y += s * u[1];
        self.moved(k);
        let partner_id = match partner {
            Partner::Disk(j) => j,
            _ => k,
        };
        self.slow_down(k, partner_id);
    }

    /// Whether the rules let the speed or rate criterion stop moving disk `k` where it is:
    /// always, or (`stop_support = contacts`) only when it touches the floor, or two stopped
    /// disks or side walls within [`SUPPORT_CUTOFF`]·d ([`super::packing::supported`]). A
    /// refused disk keeps moving, and may still be lifted.
    #[inline]
    pub(super) fn may_stop(&mut self, k: usize) -> bool {
        if self.rules.stop_support == StopSupport::Any {
            return true;
        }
        self.advance(k);
        let (x, y) = (self.disks[k].x, self.disks[k].y);
        let dia = self.cfg.diameter;
        let mut below = Vec::new();
        self.for_neighbours(self.disks[k].cell, 2, |j| {
            let dj = &self.disks[j as usize];
            if dj.stopped && j as usize != k {
                below.push([dj.x, dj.y]);
            }
        });
        let supported = super::super::packing::supported(
            [x, y],
            below.into_iter(),
            dia,
            self.cfg.width,
            SUPPORT_CUTOFF,
            false,
        );
        if !supported {
            self.counters.stops_refused += 1;
        }
        supported
    }

    /// Whether the rules allow lifting a disk off `partner`.
    #[inline]
    pub(super) fn may_lift_off(&self, partner: Partner) -> bool {
        match self.rules.lift_off {
            LiftOff::Any => true,
            LiftOff::Stopped => {
                matches!(partner, Partner::Disk(j) if self.disks[j as usize].stopped)
            }
        }
    }

    /// Bookkeeping after disk `k` was moved by a lift: its event counter, its cell, the lift
    /// counters.
    #[inline]
    pub(super) fn moved(&mut self, k: u32) {
        let ku = k as usize;
        self.disks[ku].count += 1;
        self.counters.lifts += 1;
        self.lifted[ku] = true;
        let from = self.disks[ku].cell as usize;
        self.disks[ku].cell = self.cell_of(self.disks[ku].x, self.disks[ku].y);
        self.relink(k, from, self.disks[ku].cell as usize);
    }

    /// The time scale a lifted disk's next collision must not come within `1/slow_factor` of:
    /// the longer of the mean time between collisions and the next event of any disk but `k`
    /// and `partner_id`; and `k`'s next event within it.
    #[inline]
    pub(super) fn lift_horizon(&self, k: u32, partner_id: u32) -> (f64, f64, Partner) {
        let mean = self.now / self.counters.collisions.max(1) as f64;
        let others = self.queue.earliest_excluding(k, partner_id) - self.now;
        let limit = mean.max(others);
        let (dt, p) = self.earliest(k, false, 2, limit);
        (limit, dt, p)
    }

    /// Slows lifted disk `k` down by factors of `slow_factor` until its next collision is not
    /// imminent; stops it ("lift failure") if it collides at once or that takes more than
    /// `slow_steps_max` slow-downs.
    #[inline]
    pub(super) fn slow_down(&mut self, k: u32, partner_id: u32) {
        let ku = k as usize;
        let (limit, mut dt, mut p) = self.lift_horizon(k, partner_id);
        let factor = self.rules.slow_factor;
        let mut steps = 0;
        while p != Partner::Nothing && dt * factor < limit {
            let d = &mut self.disks[ku];
            if dt == 0.0 || steps >= self.rules.slow_steps_max || (d.vx == 0.0 && d.vy == 0.0) {
                self.stop(k, StopCause::Lift, true);
                return;
            }
            d.vx /= factor;
            d.vy /= factor;
            steps += 1;
            (dt, p) = self.earliest(k, false, 2, limit);
        }
        // Moving neighbours may now meet k earlier than they predicted: k's own prediction
        // (made by the caller) covers every pair involving k.
    }

    /// The largest move `s ≤ max` of disk `ku` along the unit vector `u` that leaves every
    /// disk the move brings closer at least `s` away (the engine's clearance). A move by `s`
    /// brings a disk closer only if its centre lies more than `s/2` ahead along `u`; the
    /// program checks the disks more than `max/2` ahead, which lets a move cut short by one
    /// disk run into another: here the check is repeated with the shorter move until no new
    /// disk comes into it (the set only grows, so this ends), and no move makes an overlap.
    #[inline]
    pub(super) fn clearance(&self, ku: usize, u: [f64; 2], max: f64) -> f64 {
        let dia = self.cfg.diameter;
        let (x, y) = (self.disks[ku].x, self.disks[ku].y);
        let now = self.now;
        let mut s = max.max(0.0);
        loop {
            let mut next = s;
            self.for_neighbours(self.disks[ku].cell, 2, |m| {
                if m as usize == ku {
                    return;
                }
                let (xm, ym, _, _) = self.at(m as usize, now);
                let w = [x - xm, y - ym];
                let ahead = -(w[0] * u[0] + w[1] * u[1]);
                if ahead > 0.5 * s {
                    let a = w[0] * w[0] + w[1] * w[1] - dia * dia;
                    next = next.min(0.5 * a / (dia + ahead));
                }
            });
            let next = next.max(0.0);
            if next >= s {
                return s;
            }
            s = next;
        }
    }

    /// The program's lifting of disk `k`, which hit `partner` `history` times in a row: never
    /// off a side wall (or the ceiling); off the floor a vertical lift by up to d/2; off a disk,
    /// each moving disk of the pair is shoved horizontally away from the other by
    /// `PROGRAM_SHOVE·(d − 0.9|Δx|)` (at most half its gap to the wall on that side), and if
    /// its next collision is still imminent, lifted by up to `PROGRAM_LIFT·d` and slowed
    /// down.
    #[inline]
    pub(super) fn lift_program(&mut self, k: u32, partner: Partner) {
        let dia = self.cfg.diameter;
        match partner {
            Partner::Floor => {
                self.advance(k as usize);
                self.raise(k, PROGRAM_FLOOR_LIFT * dia);
                self.slow_down(k, k);
            }
            Partner::Disk(j) => {
                self.advance(k as usize);
                self.advance(j as usize);
                let (xk, xj) = (self.disks[k as usize].x, self.disks[j as usize].x);
                let (left, right) = if xk <= xj { (k, j) } else { (j, k) };
                let shove = PROGRAM_SHOVE * (dia - PROGRAM_SHOVE_OVERLAP * (xk - xj).abs());
                for (m, other, dir) in [(left, right, -1.0), (right, left, 1.0)] {
                    if !self.disks[m as usize].stopped {
                        self.shove(m, other, dir, shove);
                    }
                }
            }
            _ => {}
        }
    }

    /// The program's sideways shove of disk `m` (direction `dir` = ±1) away from `other`.
    #[inline]
    pub(super) fn shove(&mut self, m: u32, other: u32, dir: f64, max: f64) {
        let mu = m as usize;
        let r = self.radius;
        let x = self.disks[mu].x;
        let wall_gap = if dir < 0.0 {
            x - r
        } else {
            self.cfg.width - r - x
        };
        let s = self.clearance(mu, [dir, 0.0], max.min(0.5 * wall_gap));
        self.disks[mu].x += dir * s;
        self.moved(m);
        let (limit, dt, p) = self.lift_horizon(m, other);
        if p == Partner::Nothing || dt * self.rules.slow_factor >= limit {
            return;
        }
        self.raise(m, PROGRAM_LIFT * self.cfg.diameter);
        self.slow_down(m, other);
    }

    /// The program's vertical lift of disk `k` by up to `max`, checked against the disks above
    /// (and the ceiling) and no higher than the speed pays for; the height is paid from v_y²
    /// if it suffices (v_y becomes the positive root), else from the whole speed (v_y = 0, v_x
    /// the positive root; at rest if the lift took it all).
    #[inline]
    pub(super) fn raise(&mut self, k: u32, max: f64) {
        let ku = k as usize;
        let g = self.cfg.gravity;
        let mut room = match self.cfg.ceiling {
            Some(c) => max.min(0.5 * (c - self.radius - self.disks[ku].y)),
            None => max,
        };
        // no higher than the speed pays for (the clearance is then checked for the move made)
        let (vx, vy) = (self.disks[ku].vx, self.disks[ku].vy);
        if g > 0.0 {
            room = room.min((vx * vx + vy * vy) / (2.0 * g));
        }
        let mut s = self.clearance(ku, [0.0, 1.0], room);
        let cost = 2.0 * g * s;
        let d = &mut self.disks[ku];
        let vy2 = d.vy * d.vy;
        if vy2 >= cost {
            d.vy = (vy2 - cost).sqrt();
        } else {
            let rest = vy2 + d.vx * d.vx - cost;
            d.vy = 0.0;
            if rest >= 0.0 {
                d.vx = rest.sqrt();
            } else {
                // only by rounding: the move is no longer than the speed pays for
                s = (s + rest / (2.0 * g)).max(0.0);
                d.vx = 0.0;
            }
        }
        d.y += s;
        self.moved(k);
    }
}
