//! PNG output of a scene, rasterised with tiny-skia; text from glyph outlines via ttf-parser.

use tiny_skia::{
    FillRule, LineCap, LineJoin, Mask, Paint as SkPaint, PathBuilder, Pixmap, Stroke, StrokeDash,
    Transform,
};

use super::chart::PlotError;
use super::scene::{Anchor, Cmd, Item, Paint, Scene, StrokeSpec};
use super::text::{Font, Measurer, Span};

fn sk_paint(p: &Paint) -> SkPaint<'static> {
    let mut paint = SkPaint::default();
    let a = (p.alpha.clamp(0.0, 1.0) * 255.0).round() as u8;
    paint.set_color_rgba8(p.color.r, p.color.g, p.color.b, a);
    paint.anti_alias = true;
    paint
}

fn sk_stroke(s: &StrokeSpec) -> Stroke {
    let mut st = Stroke {
        width: s.width.max(0.0) as f32,
        ..Stroke::default()
    };
    if s.round {
        st.line_cap = LineCap::Round;
        st.line_join = LineJoin::Round;
    }
    if let Some(d) = &s.dash {
        st.dash = StrokeDash::new(d.iter().map(|&v| v as f32).collect(), 0.0);
    }
    st
}

fn path_of(cmds: &[Cmd]) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    for c in cmds {
        match *c {
            Cmd::M(x, y) => pb.move_to(x as f32, y as f32),
            Cmd::L(x, y) => pb.line_to(x as f32, y as f32),
            Cmd::Z => pb.close(),
        }
    }
    pb.finish()
}

fn draw(
    pixmap: &mut Pixmap,
    path: &tiny_skia::Path,
    fill: &Option<Paint>,
    stroke: &Option<StrokeSpec>,
    ts: Transform,
    mask: Option<&Mask>,
) {
    if let Some(f) = fill {
        pixmap.fill_path(path, &sk_paint(f), FillRule::Winding, ts, mask);
    }
    if let Some(s) = stroke {
        pixmap.stroke_path(path, &sk_paint(&s.paint), &sk_stroke(s), ts, mask);
    }
}

/// Collects glyph outlines into a path builder, scaled and flipped to y-down.
struct Outline<'a> {
    pb: &'a mut PathBuilder,
    ox: f32,
    oy: f32,
    k: f32,
}

impl ttf_parser::OutlineBuilder for Outline<'_> {
    fn move_to(&mut self, x: f32, y: f32) {
        self.pb.move_to(self.ox + x * self.k, self.oy - y * self.k);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.pb.line_to(self.ox + x * self.k, self.oy - y * self.k);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.pb.quad_to(
            self.ox + x1 * self.k,
            self.oy - y1 * self.k,
            self.ox + x * self.k,
            self.oy - y * self.k,
        );
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.pb.cubic_to(
            self.ox + x1 * self.k,
            self.oy - y1 * self.k,
            self.ox + x2 * self.k,
            self.oy - y2 * self.k,
            self.ox + x * self.k,
            self.oy - y * self.k,
        );
    }
    fn close(&mut self) {
        self.pb.close();
    }
}

/// The outline of a text in local coordinates: origin at the anchor point on the baseline.
fn text_path(
    face: &ttf_parser::Face<'_>,
    m: &Measurer<'_>,
    spans: &[Span],
    size: f64,
    anchor: Anchor,
) -> Option<tiny_skia::Path> {
    let width = m.width(spans, size);
    let mut pen = match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => -0.5 * width,
        Anchor::End => -width,
    };
    let upem = f64::from(face.units_per_em().max(1));
    let mut pb = PathBuilder::new();
    for s in spans {
        let sz = size * s.shift.scale();
        let k = sz / upem;
        let oy = s.shift.dy() * size;
        for c in s.text.chars() {
            let gid = face.glyph_index(c).unwrap_or(ttf_parser::GlyphId(0));
            let mut o = Outline {
                pb: &mut pb,
                ox: pen as f32,
                oy: oy as f32,
                k: k as f32,
            };
            let _ = face.outline_glyph(gid, &mut o);
            pen += f64::from(face.glyph_hor_advance(gid).unwrap_or(0)) * k;
        }
    }
    pb.finish()
}

/// Rasterises the scene (laid out in logical px) at `scale` device px per logical px.
pub(crate) fn render(
    scene: &Scene,
    font: &Font,
    width: u32,
    height: u32,
    scale: f64,
) -> Result<Vec<u8>, PlotError> {
    let mut pixmap = Pixmap::new(width, height).ok_or(PlotError::InvalidSize { width, height })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let base = Transform::from_scale(scale as f32, scale as f32);
    let (x0, y0, x1, y1) = scene.clip;
    let mut mask = Mask::new(width, height).ok_or(PlotError::InvalidSize { width, height })?;
    if let Some(r) = tiny_skia::Rect::from_ltrb(x0 as f32, y0 as f32, x1 as f32, y1 as f32) {
        mask.fill_path(&PathBuilder::from_rect(r), FillRule::Winding, true, base);
    }
    let face = font.face();
    let m = Measurer::new(Some(font));
    for item in &scene.items {
        match item {
            Item::Path {
                cmds,
                fill,
                stroke,
                clip,
            } => {
                if let Some(p) = path_of(cmds) {
                    draw(&mut pixmap, &p, fill, stroke, base, clip.then_some(&mask));
                }
            }
            Item::Circle {
                cx,
                cy,
                r,
                fill,
                stroke,
                clip,
            } => {
                if let Some(p) = PathBuilder::from_circle(*cx as f32, *cy as f32, *r as f32) {
                    draw(&mut pixmap, &p, fill, stroke, base, clip.then_some(&mask));
                }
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
                let Some(p) = text_path(&face, &m, spans, *size, *anchor) else {
                    continue;
                };
                let mut ts = base.pre_translate(*x as f32, *y as f32);
                if *rotate {
                    ts = ts.pre_rotate(-90.0);
                }
                pixmap.fill_path(&p, &sk_paint(&(*color).into()), FillRule::Winding, ts, None);
            }
        }
    }
    pixmap
        .encode_png()
        .map_err(|e| PlotError::PngEncode(e.to_string()))
}
