use super::super::{Chart, Scale, Series};
use super::*;

#[test]
fn hostile_input_lays_out() {
    let m = Measurer::new(None);
    let mut c = Chart::new("t", "x", "y").with_scales(Scale::Log10, Scale::Log10);
    c.push(Series::line_points(
        "a",
        vec![
            (f64::NAN, 1.0),
            (0.0, 1.0),
            (-1.0, 2.0),
            (f64::INFINITY, 3.0),
            (2.0, -1.0),
        ],
    ));
    c.push(Series::points("", vec![]));
    let s = c.scene(800.0, 600.0, &m);
    assert!(!s.items.is_empty());
    // Tiny canvases and a huge font must not panic either.
    let _ = c.scene(3.0, 2.0, &m);
    let _ = Chart {
        font_size: f64::NAN,
        ..c.clone()
    }
    .scene(100.0, 100.0, &m);
}

#[test]
fn auto_legend_avoids_data() {
    let m = Measurer::new(None);
    let pts: Vec<(f64, f64)> = (0..50).map(|i| (f64::from(i), f64::from(i))).collect();
    let legend_x = |c: &Chart| {
        c.scene(800.0, 600.0, &m)
            .items
            .iter()
            .find_map(|it| match it {
                Item::Text {
                    x,
                    spans,
                    anchor: Anchor::Start,
                    ..
                } if spans[0].text == "rising" => Some(*x),
                _ => None,
            })
            .expect("legend entry")
    };
    // Data along the diagonal fills the upper right and lower left: the legend goes upper left.
    let c = Chart::new("", "x", "y").with_series(Series::points("rising", pts));
    assert!(legend_x(&c) < 400.0);
    let fixed = c.with_legend(LegendPos::BottomRight);
    assert!(legend_x(&fixed) > 400.0);
}

/// The legend box (the only translucent fill) as (x0, y0, x1, y1).
fn legend_rect(s: &Scene) -> (f64, f64, f64, f64) {
    s.items
        .iter()
        .find_map(|it| match it {
            Item::Path {
                cmds,
                fill: Some(Paint { alpha, .. }),
                ..
            } if *alpha < 1.0 => match (cmds[0], cmds[2]) {
                (Cmd::M(a, b), Cmd::L(c, d)) => Some((a, b, c, d)),
                _ => None,
            },
            _ => None,
        })
        .expect("legend box")
}

/// Centres of the data markers (circles clipped to the plot area).
fn data_markers(s: &Scene) -> Vec<(f64, f64)> {
    s.items
        .iter()
        .filter_map(|it| match it {
            Item::Circle {
                cx, cy, clip: true, ..
            } => Some((*cx, *cy)),
            _ => None,
        })
        .collect()
}

fn inside((x0, y0, x1, y1): (f64, f64, f64, f64), (x, y): (f64, f64)) -> bool {
    x >= x0 && x <= x1 && y >= y0 && y <= y1
}

#[test]
fn legend_hides_no_point() {
    let m = Measurer::new(None);
    // A dense grid over the upper right quarter: the default corner is taken.
    let corner: Vec<(f64, f64)> = (0..400)
        .map(|i| {
            (
                50.0 + f64::from(i % 20) * 2.5,
                50.0 + f64::from(i / 20) * 2.5,
            )
        })
        .collect();
    // A grid over the whole plot area: no corner is free.
    let full: Vec<(f64, f64)> = (0..900)
        .map(|i| {
            (
                f64::from(i % 30) * 100.0 / 29.0,
                f64::from(i / 30) * 100.0 / 29.0,
            )
        })
        .collect();
    for (name, pts, want_inside) in [("corner", corner, true), ("full", full, false)] {
        let c = Chart::new("", "x", "y")
            .with_x_range(0.0, 100.0)
            .with_y_range(0.0, 100.0)
            .with_series(Series::points("first series", pts))
            .with_series(Series::points("second", vec![]));
        let s = c.scene(800.0, 600.0, &m);
        let b = legend_rect(&s);
        let pts = data_markers(&s);
        assert!(pts.len() > 300, "{name}");
        let hidden = pts.iter().filter(|&&p| inside(b, p)).count();
        assert_eq!(hidden, 0, "{name}: legend {b:?} hides {hidden} points");
        let (x0, y0, x1, y1) = s.clip;
        assert_eq!(
            inside((x0, y0, x1, y1), (b.0, b.1)) && inside((x0, y0, x1, y1), (b.2, b.3)),
            want_inside,
            "{name}: legend {b:?}, plot area {:?}",
            s.clip
        );
        if !want_inside {
            // Outside, right of the plot area, which gives way: the canvas keeps its size.
            assert!(b.0 > x1 && b.2 <= 800.0 && b.3 <= 600.0, "{name}: {b:?}");
        }
    }
}

#[test]
fn a_tall_legend_goes_right_of_full_axes() {
    let m = Measurer::new(None);
    let full: Vec<(f64, f64)> = (0..900)
        .map(|i| (f64::from(i % 30), f64::from(i / 30)))
        .collect();
    let mut c = Chart::new("", "x", "y").with_series(Series::points("data", full));
    for k in 0..9 {
        c.push(Series::line(format!("entry {k}"), vec![]));
    }
    let s = c.scene(800.0, 600.0, &m);
    let b = legend_rect(&s);
    assert!(
        b.0 > s.clip.2 && b.2 <= 800.0,
        "legend {b:?}, area {:?}",
        s.clip
    );
    assert!(data_markers(&s).iter().all(|&p| !inside(b, p)));
}

#[test]
fn legend_avoids_error_bars_and_lines() {
    let m = Measurer::new(None);
    // Markers only in the lower half; an error bar and a two-point line reach up through
    // the upper right and upper left corners, the lower corners hold markers.
    let mut low: Vec<(f64, f64)> = (0..=20).map(|i| (f64::from(i) * 5.0, 0.0)).collect();
    low.extend((0..=20).map(|i| (f64::from(i) * 5.0, 10.0)));
    let errs: Vec<f64> = low
        .iter()
        .map(|&(x, _)| if x == 95.0 { 200.0 } else { 0.0 })
        .collect();
    let c = Chart::new("", "x", "y")
        .with_y_range(0.0, 100.0)
        .with_series(Series::points("with an error bar", low).with_y_err(errs))
        .with_series(Series::line("line", vec![(0.0, 100.0), (50.0, 0.0)]));
    let s = c.scene(800.0, 600.0, &m);
    let b = legend_rect(&s);
    let (x0, y0, x1, y1) = s.clip;
    let fx = |x: f64| x0 + x / 100.0 * (x1 - x0);
    let fy = |y: f64| y1 - y / 100.0 * (y1 - y0);
    for k in 0..=100 {
        let t = f64::from(k) / 100.0;
        let bar = (fx(95.0), fy(100.0 * t));
        let line = (fx(50.0 * t), fy(100.0 * (1.0 - t)));
        assert!(
            !inside(b, bar),
            "legend {b:?} covers the error bar at {bar:?}"
        );
        assert!(!inside(b, line), "legend {b:?} covers the line at {line:?}");
    }
}

#[test]
fn long_title_lines_fit_the_width() {
    let m = Measurer::new(None);
    let title = "Type A, ξ = 3 %: cost of a tap against the density reached (taps 11–20), \
                 one point per setting of stop_speed2 and of the rate factor";
    for width in [800.0, 500.0] {
        let c = Chart::new(title, "x", "y").with_series(Series::line("", vec![(0.0, 0.0)]));
        let s = c.scene(width, 600.0, &m);
        let (y0, pad) = (s.clip.1, 0.7 * c.font_size);
        let lines: Vec<(f64, f64, String)> = s
            .items
            .iter()
            .filter_map(|it| match it {
                Item::Text {
                    x, y, spans, size, ..
                } if *y < y0 => Some((*x, m.width(spans, *size), super::super::text::plain(spans))),
                _ => None,
            })
            .collect();
        assert!(lines.len() >= 2, "width {width}: {lines:?}");
        for (x, w, text) in &lines {
            assert!(
                x - 0.5 * w >= pad - 1e-9 && x + 0.5 * w <= width - pad + 1e-9,
                "width {width}: line {text:?} spans {}..{}",
                x - 0.5 * w,
                x + 0.5 * w
            );
        }
        let joined: Vec<String> = lines.iter().map(|l| l.2.clone()).collect();
        assert_eq!(joined.join(" "), title, "width {width}");
    }
    // A short title stays one line at the full size.
    let c = Chart::new("Short", "x", "y");
    let s = c.scene(800.0, 600.0, &m);
    let n = s
        .items
        .iter()
        .filter(|it| matches!(it, Item::Text { y, .. } if *y < s.clip.1))
        .count();
    assert_eq!(n, 1);
}
