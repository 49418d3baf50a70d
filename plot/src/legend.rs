//! Where the legend goes: the places the data covers, and the first corner of the plot area
//! whose legend box covers none of them, else a place outside the axes.

use super::axis::{Axis, valid};
use super::chart::{Chart, LegendPos, Style};

/// Greatest distance between two samples along a line or an error bar, as a fraction of the
/// plot area's width or height (about 3 px on an 800 × 600 chart, less than a marker radius).
const STEP: f64 = 0.004;

/// Where the legend box is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Placement {
    /// In this corner of the plot area.
    Corner(LegendPos),
    /// Outside the axes, to the right of the plot area (which is narrowed for it).
    Right,
    /// Outside the axes, below the x-axis label (the plot area is lowered for it).
    Below,
}

/// The segment from `a` to `b` clipped to the unit square (Liang–Barsky), if any of it is in.
fn clip_unit(a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0), (dx, 1.0 - a.0), (-dy, a.1), (dy, 1.0 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Samples of the part of segment `a`–`b` inside the plot area, at most [`STEP`] apart.
fn sample_segment(out: &mut Vec<(f64, f64)>, a: (f64, f64), b: (f64, f64)) {
    if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
        return;
    }
    let Some((a, b)) = clip_unit(a, b) else {
        return;
    };
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / STEP)
        .ceil()
        .max(1.0) as usize;
    for k in 0..=n {
        let f = k as f64 / n as f64;
        out.push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
    }
}

/// What the data covers, in fractions of the plot area (x from the left, y from the bottom):
/// marker centres, and samples along lines and error bars, inside the plot area.
pub(crate) fn data_samples(chart: &Chart, xa: &Axis, ya: &Axis) -> Vec<(f64, f64)> {
    let ok = |&(x, y): &(f64, f64)| valid(chart.x_scale, x) && valid(chart.y_scale, y);
    let at = |(x, y): (f64, f64)| (xa.frac(x), ya.frac(y));
    let mut out = Vec::new();
    for s in &chart.series {
        let (lines, points) = match s.style {
            Style::Line => (true, false),
            Style::Points => (false, true),
            Style::LinePoints => (true, true),
        };
        if points {
            // A marker just outside the range still shows its inner half.
            out.extend(
                s.points
                    .iter()
                    .filter(|p| ok(p))
                    .map(|&p| at(p))
                    .filter(|&(fx, fy)| {
                        (-0.02..=1.02).contains(&fx) && (-0.02..=1.02).contains(&fy)
                    }),
            );
        }
        if lines {
            for w in s.points.windows(2) {
                if ok(&w[0]) && ok(&w[1]) {
                    sample_segment(&mut out, at(w[0]), at(w[1]));
                }
            }
        }
        if let Some(errs) = &s.y_err {
            for (&(x, y), &e) in s.points.iter().zip(errs) {
                if !ok(&(x, y)) || !e.is_finite() || e <= 0.0 {
                    continue;
                }
                let fx = xa.frac(x);
                // On a log axis a lower end at or below zero runs off the bottom.
                let lo = if valid(chart.y_scale, y - e) {
                    ya.frac(y - e)
                } else {
                    -0.01
                };
                sample_segment(&mut out, (fx, lo), (fx, ya.frac(y + e)));
            }
        }
    }
    out
}

/// The legend's box and what it must keep clear of.
pub(crate) struct Boxed<'a> {
    /// Box width and height, px.
    pub size: (f64, f64),
    /// Distance of a corner box from the frame, px.
    pub inset: f64,
    /// How close (px) a sample may come to the box: the marker radius.
    pub margin: f64,
    /// [`data_samples`].
    pub samples: &'a [(f64, f64)],
}

impl Boxed<'_> {
    /// Top left of the box in corner `pos` of the plot area `(x0, y0, x1, y1)`.
    pub(crate) fn corner(
        &self,
        pos: LegendPos,
        (x0, y0, x1, y1): (f64, f64, f64, f64),
    ) -> (f64, f64) {
        let (bw, bh) = self.size;
        let i = self.inset;
        match pos {
            LegendPos::TopLeft => (x0 + i, y0 + i),
            LegendPos::BottomLeft => (x0 + i, y1 - i - bh),
            LegendPos::BottomRight => (x1 - i - bw, y1 - i - bh),
            _ => (x1 - i - bw, y0 + i),
        }
    }

    /// Whether the box in corner `pos` fits in the area and hides no sample.
    fn free(&self, pos: LegendPos, area: (f64, f64, f64, f64)) -> bool {
        let (x0, y0, x1, y1) = area;
        let (bw, bh) = self.size;
        if bw + 2.0 * self.inset > x1 - x0 || bh + 2.0 * self.inset > y1 - y0 {
            return false;
        }
        let (bx, by) = self.corner(pos, area);
        let m = self.margin;
        !self.samples.iter().any(|&(fx, fy)| {
            let (x, y) = (x0 + fx * (x1 - x0), y1 - fy * (y1 - y0));
            x > bx - m && x < bx + bw + m && y > by - m && y < by + bh + m
        })
    }

    /// Where the legend goes for the chart's setting `pref` (not [`LegendPos::None`]): a
    /// corner, the asked one first, whose box hides no data; else outside the axes, to the
    /// right when that keeps half the plot area's width, else below.
    pub(crate) fn place(&self, pref: LegendPos, area: (f64, f64, f64, f64)) -> Placement {
        const ORDER: [LegendPos; 4] = [
            LegendPos::TopRight,
            LegendPos::TopLeft,
            LegendPos::BottomLeft,
            LegendPos::BottomRight,
        ];
        if pref != LegendPos::Right {
            let first = ORDER.iter().copied().filter(|&p| p == pref);
            let rest = ORDER.iter().copied().filter(|&p| p != pref);
            if let Some(p) = first.chain(rest).find(|&p| self.free(p, area)) {
                return Placement::Corner(p);
            }
        }
        // Outside: to the right while that keeps half the plot area's width, else below.
        if self.size.0 + self.inset <= 0.5 * (area.2 - area.0) {
            Placement::Right
        } else {
            Placement::Below
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping() {
        assert_eq!(
            clip_unit((-1.0, 0.5), (2.0, 0.5)),
            Some(((0.0, 0.5), (1.0, 0.5)))
        );
        assert_eq!(clip_unit((-1.0, 2.0), (-0.5, 3.0)), None);
        let mut v = Vec::new();
        sample_segment(&mut v, (0.0, 0.0), (1.0, 1.0));
        assert!(v.len() > 250);
        assert!(
            v.windows(2)
                .all(|w| (w[1].0 - w[0].0).abs() <= STEP + 1e-12)
        );
    }
}
