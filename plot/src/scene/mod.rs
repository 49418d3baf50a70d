//! A resolution-independent display list, and the chart layout that produces it.
//! Both the SVG writer and the PNG rasteriser draw the same scene.

use super::axis::{Axis, valid};
use super::chart::{Chart, Color, Dash, LegendPos, Marker, PALETTE, PlotError, Style};
use super::legend::{Boxed, Placement, data_samples};
use super::text::{Measurer, Span, fit, parse_markup, wrap};

/// A path command in scene coordinates (px, y down).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Cmd {
    M(f64, f64),
    L(f64, f64),
    Z,
}

/// A fill or stroke colour with opacity.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Paint {
    pub color: Color,
    pub alpha: f64,
}

impl From<Color> for Paint {
    fn from(color: Color) -> Self {
        Paint { color, alpha: 1.0 }
    }
}

/// How to stroke a path.
#[derive(Debug, Clone)]
pub(crate) struct StrokeSpec {
    pub paint: Paint,
    pub width: f64,
    pub dash: Option<Vec<f64>>,
    /// Round joins and caps (data lines) rather than miter joins and butt caps (frames, ticks).
    pub round: bool,
}

/// Horizontal anchor of a text item.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

/// One drawing item.
#[derive(Debug, Clone)]
pub(crate) enum Item {
    Path {
        cmds: Vec<Cmd>,
        fill: Option<Paint>,
        stroke: Option<StrokeSpec>,
        clip: bool,
    },
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        fill: Option<Paint>,
        stroke: Option<StrokeSpec>,
        clip: bool,
    },
    Text {
        x: f64,
        y: f64,
        spans: Vec<Span>,
        size: f64,
        anchor: Anchor,
        /// Rotated by −90° (reads bottom to top) about (x, y).
        rotate: bool,
        color: Color,
    },
}

/// The display list of one chart.
#[derive(Debug, Clone)]
pub(crate) struct Scene {
    pub width: f64,
    pub height: f64,
    /// The plot area (x0, y0, x1, y1) to which clipped items are restricted.
    pub clip: (f64, f64, f64, f64),
    pub items: Vec<Item>,
}

const GRID: Color = Color::rgb(0xdd, 0xdd, 0xdd);
const FRAME: Color = Color::rgb(0x22, 0x22, 0x22);
const TEXT: Color = Color::rgb(0x11, 0x11, 0x11);

/// Keeps mapped coordinates of far-away points within what renderers handle well.
fn clamp_px(v: f64) -> f64 {
    v.clamp(-1e6, 1e6)
}

fn rect_cmds(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Cmd> {
    vec![
        Cmd::M(x0, y0),
        Cmd::L(x1, y0),
        Cmd::L(x1, y1),
        Cmd::L(x0, y1),
        Cmd::Z,
    ]
}

fn dash_pattern(dash: Dash, lw: f64) -> Option<Vec<f64>> {
    match dash {
        Dash::Solid => None,
        Dash::Dashed => Some(vec![5.0 * lw, 3.0 * lw]),
        Dash::Dotted => Some(vec![1.0 * lw, 2.0 * lw]),
        Dash::DashDot => Some(vec![5.0 * lw, 2.5 * lw, 1.0 * lw, 2.5 * lw]),
    }
}

/// Adds a marker centred at (x, y) with "radius" `r`.
fn marker(items: &mut Vec<Item>, st: &Resolved, (x, y): (f64, f64), r: f64, lw: f64, clip: bool) {
    let (m, color, filled) = (st.marker, st.color, st.filled);
    let fill = Some(if filled {
        color.into()
    } else {
        Color::WHITE.into()
    });
    let stroke = Some(StrokeSpec {
        paint: color.into(),
        width: lw,
        dash: None,
        round: false,
    });
    let poly = |pts: &[(f64, f64)]| {
        let mut c: Vec<Cmd> = pts
            .iter()
            .enumerate()
            .map(|(i, &(dx, dy))| {
                if i == 0 {
                    Cmd::M(x + dx, y + dy)
                } else {
                    Cmd::L(x + dx, y + dy)
                }
            })
            .collect();
        c.push(Cmd::Z);
        c
    };
    match m {
        Marker::Circle => items.push(Item::Circle {
            cx: x,
            cy: y,
            r,
            fill,
            stroke,
            clip,
        }),
        Marker::Square => {
            let h = r * 0.88;
            items.push(Item::Path {
                cmds: poly(&[(-h, -h), (h, -h), (h, h), (-h, h)]),
                fill,
                stroke,
                clip,
            });
        }
        Marker::Diamond => {
            let h = r * 1.25;
            items.push(Item::Path {
                cmds: poly(&[(0.0, -h), (h, 0.0), (0.0, h), (-h, 0.0)]),
                fill,
                stroke,
                clip,
            });
        }
        Marker::TriangleUp | Marker::TriangleDown => {
            let s = if m == Marker::TriangleUp { 1.0 } else { -1.0 };
            let h = r * 1.2;
            items.push(Item::Path {
                cmds: poly(&[
                    (0.0, -s * h),
                    (0.866 * h, s * 0.5 * h),
                    (-0.866 * h, s * 0.5 * h),
                ]),
                fill,
                stroke,
                clip,
            });
        }
        Marker::Cross | Marker::Plus => {
            let h = r * if m == Marker::Plus { 1.15 } else { 0.9 };
            let cmds = if m == Marker::Plus {
                vec![
                    Cmd::M(x - h, y),
                    Cmd::L(x + h, y),
                    Cmd::M(x, y - h),
                    Cmd::L(x, y + h),
                ]
            } else {
                vec![
                    Cmd::M(x - h, y - h),
                    Cmd::L(x + h, y + h),
                    Cmd::M(x - h, y + h),
                    Cmd::L(x + h, y - h),
                ]
            };
            items.push(Item::Path {
                cmds,
                fill: None,
                stroke: Some(StrokeSpec {
                    paint: color.into(),
                    width: lw * 1.3,
                    dash: None,
                    round: false,
                }),
                clip,
            });
        }
    }
}

/// Resolved drawing style of one series.
struct Resolved {
    color: Color,
    marker: Marker,
    lines: bool,
    points: bool,
    dash: Dash,
    filled: bool,
}

impl Chart {
    fn resolved(&self, i: usize) -> Resolved {
        let s = &self.series[i];
        let (lines, points) = match s.style {
            Style::Line => (true, false),
            Style::Points => (false, true),
            Style::LinePoints => (true, true),
        };
        Resolved {
            color: s.color.unwrap_or(PALETTE[i % PALETTE.len()]),
            marker: s.marker.unwrap_or(Marker::ALL[i % Marker::ALL.len()]),
            lines,
            points,
            dash: s.dash,
            filled: s.filled,
        }
    }

    /// Checks the series for inconsistent input.
    pub(crate) fn validate(&self) -> Result<(), PlotError> {
        for s in &self.series {
            if let Some(e) = &s.y_err
                && e.len() != s.points.len()
            {
                return Err(PlotError::ErrorBarLength {
                    series: s.label.clone(),
                    points: s.points.len(),
                    errors: e.len(),
                });
            }
        }
        Ok(())
    }

    /// Lays the chart out on a `width` × `height` px canvas.
    pub(crate) fn scene(&self, width: f64, height: f64, m: &Measurer<'_>) -> Scene {
        let fs = if self.font_size.is_finite() && self.font_size > 0.0 {
            self.font_size
        } else {
            14.0
        };
        let lw = fs / 14.0; // line-width unit
        let label_fs = fs * 1.12;
        let title_fs = fs * 1.3;

        // Data extents, skipping what the scales cannot show; error bars widen the y range.
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            for (i, &(x, y)) in s.points.iter().enumerate() {
                if !(valid(self.x_scale, x) && valid(self.y_scale, y)) {
                    continue;
                }
                xs.push(x);
                ys.push(y);
                if let Some(e) = s.y_err.as_ref().and_then(|e| e.get(i)).copied()
                    && e.is_finite()
                    && e > 0.0
                {
                    ys.push(y + e);
                    if valid(self.y_scale, y - e) {
                        ys.push(y - e);
                    }
                }
            }
        }
        let xa = Axis::build(self.x_scale, &xs, self.x_range);
        let ya = Axis::build(self.y_scale, &ys, self.y_range);

        // Margins.
        let pad = 0.7 * fs;
        let gap = 0.45 * fs;
        let tick_h = fs
            * if xa.major.iter().any(|(_, l)| l.len() > 1) {
                1.35
            } else {
                1.05
            };
        let y_tick_w = ya
            .major
            .iter()
            .map(|(_, l)| m.width(l, fs))
            .fold(0.0, f64::max);
        let xl = parse_markup(&self.x_label);
        let yl = parse_markup(&self.y_label);
        // The title is broken into lines that fit the canvas, inside the outer padding.
        let text_w = (width - 2.0 * pad).max(1.0);
        let (title, title_fs) = wrap(&parse_markup(&self.title), title_fs, text_w, m);
        let title_lines = title.iter().filter(|l| !l.is_empty()).count();
        let title_row = 1.2 * title_fs;
        let top = pad
            + if title_lines == 0 {
                0.5 * fs
            } else {
                title_fs * 1.5 + title_row * (title_lines - 1) as f64
            };
        let left = pad + if yl.is_empty() { 0.0 } else { label_fs * 1.45 } + y_tick_w + gap;
        let x_label_h = if xl.is_empty() { 0.0 } else { label_fs * 1.45 };
        let bottom = pad + x_label_h + tick_h + gap;
        let last_x_w = xa.major.last().map(|(_, l)| m.width(l, fs)).unwrap_or(0.0);
        let right = pad.max(0.5 * last_x_w + 0.3 * fs);
        let x0 = left;
        let y0 = top;
        let mut x1 = (width - right).max(x0 + 1.0);
        let mut y1 = (height - bottom).max(y0 + 1.0);

        // Legend: its size, then a corner that hides no data, else room outside the axes.
        let mr = 0.27 * fs; // marker radius
        let entries: Vec<(usize, Vec<Span>)> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.label.is_empty())
            .map(|(i, s)| (i, parse_markup(&s.label)))
            .collect();
        let row = 1.4 * fs;
        let sample = 2.4 * fs;
        let inner = 0.55 * fs;
        let inset = 0.6 * fs;
        let legend_box = if self.legend != LegendPos::None && !entries.is_empty() {
            let entry_w = entries
                .iter()
                .map(|(_, l)| m.width(l, fs))
                .fold(0.0, f64::max);
            let bw = inner + sample + 0.5 * fs + entry_w + inner;
            let bh = 2.0 * 0.35 * fs + row * entries.len() as f64;
            let samples = data_samples(self, &xa, &ya);
            let boxed = Boxed {
                size: (bw, bh),
                inset,
                margin: mr,
                samples: &samples,
            };
            let (bx, by) = match boxed.place(self.legend, (x0, y0, x1, y1)) {
                Placement::Corner(pos) => boxed.corner(pos, (x0, y0, x1, y1)),
                Placement::Right => {
                    x1 = (x1 - bw - inset).max(x0 + 1.0);
                    (x1 + inset, y0)
                }
                Placement::Below => {
                    y1 = (y1 - bh - inset).max(y0 + 1.0);
                    let bx = (0.5 * (x0 + x1) - 0.5 * bw).min(width - pad - bw).max(pad);
                    (bx, y1 + gap + tick_h + x_label_h + inset)
                }
            };
            Some((bx, by, bw, bh))
        } else {
            None
        };
        let (x1, y1) = (x1, y1);
        let px = |v: f64| clamp_px(x0 + xa.frac(v) * (x1 - x0));
        let py = |v: f64| clamp_px(y1 - ya.frac(v) * (y1 - y0));

        let mut items = vec![Item::Path {
            cmds: rect_cmds(0.0, 0.0, width, height),
            fill: Some(Color::WHITE.into()),
            stroke: None,
            clip: false,
        }];

        // Grid.
        if self.grid {
            let mut cmds = Vec::new();
            for (v, _) in &xa.major {
                cmds.extend([Cmd::M(px(*v), y0), Cmd::L(px(*v), y1)]);
            }
            for (v, _) in &ya.major {
                cmds.extend([Cmd::M(x0, py(*v)), Cmd::L(x1, py(*v))]);
            }
            items.push(Item::Path {
                cmds,
                fill: None,
                stroke: Some(StrokeSpec {
                    paint: GRID.into(),
                    width: 0.8 * lw,
                    dash: None,
                    round: false,
                }),
                clip: true,
            });
        }

        // Series: error bars, then lines, then markers, each series on top of the previous.
        for (si, s) in self.series.iter().enumerate() {
            let r = self.resolved(si);
            let ok = |&(x, y): &(f64, f64)| valid(self.x_scale, x) && valid(self.y_scale, y);
            if let Some(errs) = &s.y_err {
                let mut cmds = Vec::new();
                let cap = 0.8 * mr;
                for (&(x, y), &e) in s.points.iter().zip(errs) {
                    if !ok(&(x, y)) || !e.is_finite() || e <= 0.0 {
                        continue;
                    }
                    let (cx, top_y) = (px(x), py(y + e));
                    // On a log axis a lower end at or below zero runs off the bottom.
                    let (bot_y, bot_cap) = if valid(self.y_scale, y - e) {
                        (py(y - e), true)
                    } else {
                        (y1 + 2.0 * lw, false)
                    };
                    cmds.extend([Cmd::M(cx, top_y), Cmd::L(cx, bot_y)]);
                    cmds.extend([Cmd::M(cx - cap, top_y), Cmd::L(cx + cap, top_y)]);
                    if bot_cap {
                        cmds.extend([Cmd::M(cx - cap, bot_y), Cmd::L(cx + cap, bot_y)]);
                    }
                }
                if !cmds.is_empty() {
                    items.push(Item::Path {
                        cmds,
                        fill: None,
                        stroke: Some(StrokeSpec {
                            paint: r.color.into(),
                            width: 1.1 * lw,
                            dash: None,
                            round: false,
                        }),
                        clip: true,
                    });
                }
            }
            if r.lines {
                // Unshowable points break the line rather than being bridged.
                let mut cmds = Vec::new();
                let mut pen_down = false;
                for p in &s.points {
                    if ok(p) {
                        let (x, y) = (px(p.0), py(p.1));
                        cmds.push(if pen_down { Cmd::L(x, y) } else { Cmd::M(x, y) });
                        pen_down = true;
                    } else {
                        pen_down = false;
                    }
                }
                if cmds.len() > 1 {
                    let w = 1.7 * lw;
                    items.push(Item::Path {
                        cmds,
                        fill: None,
                        stroke: Some(StrokeSpec {
                            paint: r.color.into(),
                            width: w,
                            dash: dash_pattern(r.dash, w),
                            round: true,
                        }),
                        clip: true,
                    });
                }
            }
            if r.points {
                for p in s.points.iter().filter(|p| ok(p)) {
                    marker(&mut items, &r, (px(p.0), py(p.1)), mr, lw, true);
                }
            }
        }

        // Frame and ticks (inward, on all four sides).
        let major_len = 0.45 * fs;
        let minor_len = 0.25 * fs;
        let mut ticks = Vec::new();
        let mut add_ticks =
            |vals: &mut dyn Iterator<Item = f64>, len: f64, horizontal_axis: bool| {
                for v in vals {
                    if horizontal_axis {
                        let x = px(v);
                        if x < x0 - 0.01 || x > x1 + 0.01 {
                            continue;
                        }
                        ticks.extend([
                            Cmd::M(x, y1),
                            Cmd::L(x, y1 - len),
                            Cmd::M(x, y0),
                            Cmd::L(x, y0 + len),
                        ]);
                    } else {
                        let y = py(v);
                        if y < y0 - 0.01 || y > y1 + 0.01 {
                            continue;
                        }
                        ticks.extend([
                            Cmd::M(x0, y),
                            Cmd::L(x0 + len, y),
                            Cmd::M(x1, y),
                            Cmd::L(x1 - len, y),
                        ]);
                    }
                }
            };
        add_ticks(&mut xa.major.iter().map(|t| t.0), major_len, true);
        add_ticks(&mut xa.minor.iter().copied(), minor_len, true);
        add_ticks(&mut ya.major.iter().map(|t| t.0), major_len, false);
        add_ticks(&mut ya.minor.iter().copied(), minor_len, false);
        let frame_stroke = StrokeSpec {
            paint: FRAME.into(),
            width: 1.0 * lw,
            dash: None,
            round: false,
        };
        items.push(Item::Path {
            cmds: ticks,
            fill: None,
            stroke: Some(StrokeSpec {
                width: 0.9 * lw,
                ..frame_stroke.clone()
            }),
            clip: false,
        });
        items.push(Item::Path {
            cmds: rect_cmds(x0, y0, x1, y1),
            fill: None,
            stroke: Some(frame_stroke),
            clip: false,
        });

        // Tick labels. Baselines: cap height of DejaVu Sans is ~0.73 em.
        for (v, l) in &xa.major {
            let x = px(*v);
            if x < x0 - 0.01 || x > x1 + 0.01 {
                continue;
            }
            let base = y1 + gap + fs * if l.len() > 1 { 1.05 } else { 0.75 };
            items.push(Item::Text {
                x,
                y: base,
                spans: l.clone(),
                size: fs,
                anchor: Anchor::Middle,
                rotate: false,
                color: TEXT,
            });
        }
        for (v, l) in &ya.major {
            let y = py(*v);
            if y < y0 - 0.01 || y > y1 + 0.01 {
                continue;
            }
            let shift = if l.len() > 1 { 0.2 } else { 0.36 };
            items.push(Item::Text {
                x: x0 - gap,
                y: y + shift * fs,
                spans: l.clone(),
                size: fs,
                anchor: Anchor::End,
                rotate: false,
                color: TEXT,
            });
        }

        // Axis labels (shrunk to fit their side) and title lines (each centred over the plot
        // area as far as the canvas allows).
        if !xl.is_empty() {
            let size = fit(m.width(&xl, label_fs), label_fs, text_w);
            let half = 0.5 * m.width(&xl, size);
            items.push(Item::Text {
                x: (0.5 * (x0 + x1)).min(width - pad - half).max(pad + half),
                y: y1 + gap + tick_h + label_fs * 1.1,
                spans: xl,
                size,
                anchor: Anchor::Middle,
                rotate: false,
                color: TEXT,
            });
        }
        if !yl.is_empty() {
            let size = fit(
                m.width(&yl, label_fs),
                label_fs,
                (height - 2.0 * pad).max(1.0),
            );
            let half = 0.5 * m.width(&yl, size);
            items.push(Item::Text {
                x: pad + label_fs * 0.85,
                y: (0.5 * (y0 + y1)).min(height - pad - half).max(pad + half),
                spans: yl,
                size,
                anchor: Anchor::Middle,
                rotate: true,
                color: TEXT,
            });
        }
        for (k, line) in title.into_iter().filter(|l| !l.is_empty()).enumerate() {
            let half = 0.5 * m.width(&line, title_fs);
            items.push(Item::Text {
                x: (0.5 * (x0 + x1)).min(width - pad - half).max(pad + half),
                y: pad + title_fs * 0.9 + title_row * k as f64,
                spans: line,
                size: title_fs,
                anchor: Anchor::Middle,
                rotate: false,
                color: TEXT,
            });
        }

        // Legend.
        if let Some((bx, by, bw, bh)) = legend_box {
            items.push(Item::Path {
                cmds: rect_cmds(bx, by, bx + bw, by + bh),
                fill: Some(Paint {
                    color: Color::WHITE,
                    alpha: 0.9,
                }),
                stroke: Some(StrokeSpec {
                    paint: Color::rgb(0x99, 0x99, 0x99).into(),
                    width: 0.8 * lw,
                    dash: None,
                    round: false,
                }),
                clip: false,
            });
            for (k, (si, label)) in entries.into_iter().enumerate() {
                let r = self.resolved(si);
                let cy = by + 0.35 * fs + row * (k as f64 + 0.5);
                let sx0 = bx + inner;
                let sx1 = sx0 + sample;
                if r.lines {
                    let w = 1.7 * lw;
                    items.push(Item::Path {
                        cmds: vec![Cmd::M(sx0, cy), Cmd::L(sx1, cy)],
                        fill: None,
                        stroke: Some(StrokeSpec {
                            paint: r.color.into(),
                            width: w,
                            dash: dash_pattern(r.dash, w),
                            round: true,
                        }),
                        clip: false,
                    });
                }
                if self.series[si].y_err.is_some() {
                    let h = 0.45 * fs;
                    let cap = 0.8 * mr;
                    let cx = 0.5 * (sx0 + sx1);
                    items.push(Item::Path {
                        cmds: vec![
                            Cmd::M(cx, cy - h),
                            Cmd::L(cx, cy + h),
                            Cmd::M(cx - cap, cy - h),
                            Cmd::L(cx + cap, cy - h),
                            Cmd::M(cx - cap, cy + h),
                            Cmd::L(cx + cap, cy + h),
                        ],
                        fill: None,
                        stroke: Some(StrokeSpec {
                            paint: r.color.into(),
                            width: 1.1 * lw,
                            dash: None,
                            round: false,
                        }),
                        clip: false,
                    });
                }
                if r.points {
                    marker(&mut items, &r, (0.5 * (sx0 + sx1), cy), mr, lw, false);
                }
                items.push(Item::Text {
                    x: sx1 + 0.5 * fs,
                    y: cy + 0.36 * fs,
                    spans: label,
                    size: fs,
                    anchor: Anchor::Start,
                    rotate: false,
                    color: TEXT,
                });
            }
        }

        Scene {
            width,
            height,
            clip: (x0, y0, x1, y1),
            items,
        }
    }
}

#[cfg(test)]
mod tests;
