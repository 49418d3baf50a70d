//! SVG output of a scene.

use std::fmt::Write as _;

use super::scene::{Anchor, Cmd, Item, Paint, Scene, StrokeSpec};
use super::text::Span;

/// Font stack for SVG text: DejaVu Sans first (what the PNG rasteriser uses and what the
/// layout was measured with, when available), then common look-alikes.
const FONT_FAMILY: &str =
    "'DejaVu Sans', Verdana, 'Bitstream Vera Sans', Arial, Helvetica, sans-serif";

/// Short decimal for coordinates (two decimals, trailing zeros dropped).
fn n(v: f64) -> String {
    let mut s = format!("{:.2}", if v.is_finite() { v } else { 0.0 });
    while s.ends_with('0') {
        s.pop();
    }
    if s.ends_with('.') {
        s.pop();
    }
    if s == "-0" { "0".into() } else { s }
}

pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters are not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}

fn paint_attr(out: &mut String, what: &str, p: &Paint) {
    let _ = write!(out, " {what}=\"{}\"", p.color.hex());
    if p.alpha < 1.0 {
        let _ = write!(out, " {what}-opacity=\"{}\"", n(p.alpha));
    }
}

fn style_attrs(out: &mut String, fill: &Option<Paint>, stroke: &Option<StrokeSpec>) {
    match fill {
        Some(p) => paint_attr(out, "fill", p),
        None => out.push_str(" fill=\"none\""),
    }
    if let Some(s) = stroke {
        paint_attr(out, "stroke", &s.paint);
        let _ = write!(out, " stroke-width=\"{}\"", n(s.width));
        if s.round {
            out.push_str(" stroke-linejoin=\"round\" stroke-linecap=\"round\"");
        }
        if let Some(d) = &s.dash {
            let list: Vec<String> = d.iter().map(|&v| n(v)).collect();
            let _ = write!(out, " stroke-dasharray=\"{}\"", list.join(" "));
        }
    }
}

fn spans_svg(out: &mut String, spans: &[Span], size: f64) {
    let mut cur_dy = 0.0;
    for s in spans {
        let target = s.shift.dy() * size;
        let dy = target - cur_dy;
        cur_dy = target;
        let _ = write!(out, "<tspan font-size=\"{}\"", n(size * s.shift.scale()));
        if dy != 0.0 {
            let _ = write!(out, " dy=\"{}\"", n(dy));
        }
        let _ = write!(out, ">{}</tspan>", escape(&s.text));
    }
}

/// Renders the scene as a standalone SVG document.
pub(crate) fn render(scene: &Scene, title: &str) -> String {
    let (w, h) = (scene.width, scene.height);
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{FONT_FAMILY}\">",
        w = n(w),
        h = n(h),
    );
    if !title.is_empty() {
        let _ = writeln!(out, "<title>{}</title>", escape(title));
    }
    let (x0, y0, x1, y1) = scene.clip;
    let _ = writeln!(
        out,
        "<defs><clipPath id=\"plot-area\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>",
        n(x0),
        n(y0),
        n(x1 - x0),
        n(y1 - y0)
    );
    for item in &scene.items {
        match item {
            Item::Path {
                cmds,
                fill,
                stroke,
                clip,
            } => {
                if cmds.is_empty() {
                    continue;
                }
                out.push_str("<path d=\"");
                for (i, c) in cmds.iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    match *c {
                        Cmd::M(x, y) => {
                            let _ = write!(out, "M{} {}", n(x), n(y));
                        }
                        Cmd::L(x, y) => {
                            let _ = write!(out, "L{} {}", n(x), n(y));
                        }
                        Cmd::Z => out.push('Z'),
                    }
                }
                out.push('"');
                style_attrs(&mut out, fill, stroke);
                if *clip {
                    out.push_str(" clip-path=\"url(#plot-area)\"");
                }
                out.push_str("/>\n");
            }
            Item::Circle {
                cx,
                cy,
                r,
                fill,
                stroke,
                clip,
            } => {
                let _ = write!(
                    out,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"",
                    n(*cx),
                    n(*cy),
                    n(*r)
                );
                style_attrs(&mut out, fill, stroke);
                if *clip {
                    out.push_str(" clip-path=\"url(#plot-area)\"");
                }
                out.push_str("/>\n");
            }
            Item::Text {
                x,
                y,
                spans,
                size,
                anchor,
                rotate,
                color,
            } => {
                let anchor = match anchor {
                    Anchor::Start => "start",
                    Anchor::Middle => "middle",
                    Anchor::End => "end",
                };
                let _ = write!(
                    out,
                    "<text xml:space=\"preserve\" x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{anchor}\" fill=\"{}\"",
                    n(*x),
                    n(*y),
                    n(*size),
                    color.hex()
                );
                if *rotate {
                    let _ = write!(out, " transform=\"rotate(-90 {} {})\"", n(*x), n(*y));
                }
                out.push('>');
                spans_svg(&mut out, spans, *size);
                out.push_str("</text>\n");
            }
        }
    }
    out.push_str("</svg>\n");
    out
}
