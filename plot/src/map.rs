//! Tessellation maps: filled polygons (e.g. closed Voronoi cells coloured by class, thesis
//! fig. 5.4.1) and circle outlines (the disks) in data coordinates, drawn with equal scales on
//! both axes (y up), as SVG text or a PNG. No axes and no text: captions belong to the page that
//! shows the map.

use std::fmt::Write as _;
use std::path::Path;

use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::chart::{Color, PlotError, with_suffix, write_file};

/// A filled polygon.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Vertices in data coordinates, in order (closed implicitly).
    pub vertices: Vec<[f64; 2]>,
    /// Fill colour.
    pub fill: Color,
}

/// A circle outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre, data coordinates.
    pub centre: [f64; 2],
    /// Radius, data units.
    pub radius: f64,
}

/// A map of polygons and circles; see the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct TessellationMap {
    /// Polygons, drawn first (filled, outlined in black).
    pub polygons: Vec<Polygon>,
    /// Circles, drawn over the polygons (grey outlines).
    pub circles: Vec<Circle>,
    /// Extra rectangle `[x0, y0, x1, y1]` the view must include (e.g. the box), if any.
    pub frame: Option<[f64; 4]>,
    /// Width of the picture in pixels (default 1200); the height follows from the data's aspect.
    pub width_px: f64,
    /// Outline width as a fraction of the first circle's diameter (default 0.02), clamped to
    /// 0.3–2 px.
    pub line_fraction: f64,
}

impl TessellationMap {
    /// A map of these polygons and circles, 1200 px wide.
    pub fn new(polygons: Vec<Polygon>, circles: Vec<Circle>) -> TessellationMap {
        TessellationMap {
            polygons,
            circles,
            frame: None,
            width_px: 1200.0,
            line_fraction: 0.02,
        }
    }

    /// Includes the rectangle `[x0, y0, x1, y1]` in the view.
    pub fn with_frame(mut self, frame: [f64; 4]) -> TessellationMap {
        self.frame = Some(frame);
        self
    }

    /// The data bounds `[x0, y0, x1, y1]` and pixel scale, or an error when empty or
    /// degenerate.
    fn layout(&self) -> Result<Layout, PlotError> {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut grow = |x: f64, y: f64| {
            if x.is_finite() && y.is_finite() {
                b[0] = b[0].min(x);
                b[1] = b[1].min(y);
                b[2] = b[2].max(x);
                b[3] = b[3].max(y);
            }
        };
        for c in &self.circles {
            grow(c.centre[0] - c.radius, c.centre[1] - c.radius);
            grow(c.centre[0] + c.radius, c.centre[1] + c.radius);
        }
        for p in &self.polygons {
            for v in &p.vertices {
                grow(v[0], v[1]);
            }
        }
        if let Some(f) = self.frame {
            grow(f[0], f[1]);
            grow(f[2], f[3]);
        }
        let (w, h) = (b[2] - b[0], b[3] - b[1]);
        if !(w > 0.0 && h > 0.0 && self.width_px >= 1.0) {
            return Err(PlotError::InvalidSize {
                width: self.width_px as u32,
                height: 0,
            });
        }
        let scale = self.width_px / w;
        let height_px = (h * scale).ceil().max(1.0);
        if self.width_px * height_px > (1u64 << 28) as f64 {
            return Err(PlotError::InvalidSize {
                width: self.width_px as u32,
                height: height_px as u32,
            });
        }
        let line = self
            .circles
            .first()
            .map_or(1.0, |c| self.line_fraction * 2.0 * c.radius * scale)
            .clamp(0.3, 2.0);
        Ok(Layout {
            x0: b[0],
            y1: b[3],
            scale,
            width_px: self.width_px.round(),
            height_px,
            line,
        })
    }

    /// The map as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let l = self.layout()?;
        let (w, h) = (l.width_px, l.height_px);
        let mut svg = String::new();
        let _ = writeln!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
        );
        let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
        for p in &self.polygons {
            let pts: Vec<String> = p
                .vertices
                .iter()
                .map(|&v| {
                    let (x, y) = l.map(v);
                    format!("{x:.2},{y:.2}")
                })
                .collect();
            let _ = writeln!(
                svg,
                r#"<polygon points="{}" fill="{}" stroke="black" stroke-width="{:.2}"/>"#,
                pts.join(" "),
                p.fill.hex(),
                l.line
            );
        }
        for c in &self.circles {
            let (x, y) = l.map(c.centre);
            let _ = writeln!(
                svg,
                r#"<circle cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="none" stroke="gray" stroke-width="{:.2}"/>"#,
                c.radius * l.scale,
                0.5 * l.line
            );
        }
        svg.push_str("</svg>\n");
        Ok(svg)
    }

    /// The map as PNG bytes (`width_px` wide).
    pub fn to_png(&self) -> Result<Vec<u8>, PlotError> {
        let l = self.layout()?;
        let mut pixmap =
            Pixmap::new(l.width_px as u32, l.height_px as u32).ok_or(PlotError::InvalidSize {
                width: l.width_px as u32,
                height: l.height_px as u32,
            })?;
        pixmap.fill(tiny_skia::Color::WHITE);
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        let stroke = Stroke {
            width: l.line as f32,
            ..Stroke::default()
        };
        for p in &self.polygons {
            let mut pb = PathBuilder::new();
            for (k, &v) in p.vertices.iter().enumerate() {
                let (x, y) = l.map(v);
                if k == 0 {
                    pb.move_to(x as f32, y as f32);
                } else {
                    pb.line_to(x as f32, y as f32);
                }
            }
            pb.close();
            if let Some(path) = pb.finish() {
                paint.set_color_rgba8(p.fill.r, p.fill.g, p.fill.b, 255);
                pixmap.fill_path(
                    &path,
                    &paint,
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
                paint.set_color_rgba8(0, 0, 0, 255);
                pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
            }
        }
        paint.set_color_rgba8(128, 128, 128, 255);
        let thin = Stroke {
            width: (0.5 * l.line) as f32,
            ..Stroke::default()
        };
        for c in &self.circles {
            let (x, y) = l.map(c.centre);
            if let Some(path) =
                PathBuilder::from_circle(x as f32, y as f32, (c.radius * l.scale) as f32)
            {
                pixmap.stroke_path(&path, &paint, &thin, Transform::identity(), None);
            }
        }
        pixmap
            .encode_png()
            .map_err(|e| PlotError::PngEncode(e.to_string()))
    }

    /// Writes `stem.svg` and `stem.png`.
    pub fn write_both(&self, stem: impl AsRef<Path>) -> Result<(), PlotError> {
        let stem = stem.as_ref();
        write_file(&with_suffix(stem, "svg"), self.to_svg()?.as_bytes())?;
        write_file(&with_suffix(stem, "png"), &self.to_png()?)
    }
}

struct Layout {
    x0: f64,
    y1: f64,
    scale: f64,
    width_px: f64,
    height_px: f64,
    line: f64,
}

impl Layout {
    fn map(&self, p: [f64; 2]) -> (f64, f64) {
        ((p[0] - self.x0) * self.scale, (self.y1 - p[1]) * self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_map() -> TessellationMap {
        TessellationMap::new(
            vec![Polygon {
                vertices: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
                fill: Color::rgb(255, 0, 0),
            }],
            vec![Circle {
                centre: [0.5, 0.5],
                radius: 0.5,
            }],
        )
        .with_frame([0.0, 0.0, 2.0, 1.0])
    }

    #[test]
    fn aspect_follows_the_data_and_the_fill_lands_where_the_polygon_is() {
        let png = square_map().to_png().unwrap();
        let pix = Pixmap::decode_png(&png).unwrap();
        // 2 × 1 data units at 1200 px wide: 600 px high.
        assert_eq!((pix.width(), pix.height()), (1200, 600));
        // (0.25, 0.75) in data is inside the red square, between the circle and the corner.
        let p = pix.pixel(60, 60).unwrap();
        assert_eq!((p.red(), p.green(), p.blue()), (255, 0, 0));
        // (1.5, 0.5) is outside every polygon: white.
        let q = pix.pixel(900, 300).unwrap();
        assert_eq!((q.red(), q.green(), q.blue()), (255, 255, 255));
        let svg = square_map().to_svg().unwrap();
        assert!(svg.contains(r##"fill="#ff0000""##) && svg.contains("<circle"));
        assert!(svg.contains(r#"height="600""#));
    }

    #[test]
    fn empty_or_degenerate_maps_are_refused() {
        assert!(TessellationMap::new(vec![], vec![]).to_png().is_err());
        let flat = TessellationMap::new(
            vec![Polygon {
                vertices: vec![[0.0, 0.0], [1.0, 0.0]],
                fill: Color::BLACK,
            }],
            vec![],
        );
        assert!(flat.to_svg().is_err());
    }
}
