//! Publication-quality line and scatter charts, and tessellation maps ([`TessellationMap`]),
//! written as SVG and PNG: the figures library of `granular` (used by `granular analyze` and
//! `granular report`, and by the examples).
//!
//! A [`Chart`] holds axis labels, a title, linear or logarithmic scales and any number of
//! [`Series`] (lines, point markers or both, with optional vertical error bars). The chart is
//! laid out once into a resolution-independent scene that is written either as SVG text or
//! rasterised into a PNG, so both files show the same figure.
//!
//! ```no_run
//! use plot::{Chart, Scale, Series};
//! let chart = Chart::new("Compaction", "t", "1 \u{2212} \u{03c1}(t)")
//!     .with_scales(Scale::Log10, Scale::Log10)
//!     .with_series(Series::line_points("data", vec![(1.0, 0.5), (10.0, 0.2), (100.0, 0.08)])
//!         .with_y_err(vec![0.05, 0.02, 0.01]));
//! chart.write_both(std::path::Path::new("figure"))?; // figure.svg and figure.png
//! # Ok::<(), plot::PlotError>(())
//! ```
//!
//! Points that a scale cannot show (non-finite, or non-positive on a log axis) are skipped;
//! lines are broken there rather than bridged.
//!
//! Text (title, labels, legend entries) is plain except in explicit spans: `_{...}` is a
//! subscript and `^{...}` a superscript (`N_{c}^{(p)}`, `10^{−3}`). A `_` or `^` that does not
//! open a braced span is an ordinary character, so `stop_speed2` or `x^2` print as typed;
//! `\_`, `\^`, `\{`, `\}` and `\\` give the literal characters where a brace follows.
//! Log-axis ticks are labelled 10 with a superscript exponent at whole decades.
//!
//! A title wider than the figure is broken into lines at its spaces (and shrunk if one word
//! is still too wide); an axis label too long for its side is shrunk. The legend never
//! hides data (see [`LegendPos`]).
//!
//! PNG text is drawn from a TrueType font found at run time: [`Chart::font_path`], else the
//! file named by the `GRANULAR_PLOT_FONT` environment variable, else the first existing file
//! in [`FONT_CANDIDATES`] (DejaVu Sans from Debian's `fonts-dejavu-core` first). Without a
//! font, PNG output fails with [`PlotError::FontNotFound`]; SVG output never needs one.

#![deny(missing_docs)]

use std::path::Path;

mod axis;
mod chart;
mod legend;
mod map;
mod raster;
mod scene;
mod svg;
mod text;

pub use chart::{Chart, Color, Dash, LegendPos, Marker, PALETTE, PlotError, Scale, Series, Style};
use chart::{with_suffix, write_file};
pub use map::{Circle, Polygon, TessellationMap};
pub use text::{FONT_CANDIDATES, FONT_ENV};

impl Chart {
    /// The chart as an SVG document. Text is measured with the PNG font when one is found,
    /// else estimated, so it does not need a font.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        self.validate()?;
        let font = text::Font::load(self.font_path.as_deref()).ok();
        let m = text::Measurer::new(font.as_ref());
        let (w, h) = self.nominal();
        let title = text::plain(&text::parse_markup(&self.title));
        Ok(svg::render(&self.scene(w, h, &m), &title))
    }

    /// The chart as PNG bytes of `width` × `height` pixels. The layout is that of the nominal
    /// size scaled uniformly to fit, so a PNG at a multiple of the nominal size looks like
    /// the SVG.
    pub fn to_png(&self, width: u32, height: u32) -> Result<Vec<u8>, PlotError> {
        self.validate()?;
        if width == 0 || height == 0 || u64::from(width) * u64::from(height) > 1 << 28 {
            return Err(PlotError::InvalidSize { width, height });
        }
        let font = text::Font::load(self.font_path.as_deref())?;
        let m = text::Measurer::new(Some(&font));
        let (nw, nh) = self.nominal();
        let s = (f64::from(width) / nw).min(f64::from(height) / nh);
        let scene = self.scene(f64::from(width) / s, f64::from(height) / s, &m);
        raster::render(&scene, &font, width, height, s)
    }

    /// Writes the chart as an SVG file of the nominal size.
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        write_file(path.as_ref(), self.to_svg()?.as_bytes())
    }

    /// Writes the chart as a `width` × `height` PNG file.
    pub fn write_png(
        &self,
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
    ) -> Result<(), PlotError> {
        write_file(path.as_ref(), &self.to_png(width, height)?)
    }

    /// Writes `stem.svg` (nominal size) and `stem.png` (nominal size × [`Chart::png_scale`]).
    /// The SVG is written first, so it exists even when the PNG fails for want of a font.
    pub fn write_both(&self, stem: impl AsRef<Path>) -> Result<(), PlotError> {
        let stem = stem.as_ref();
        self.write_svg(with_suffix(stem, "svg"))?;
        let k = self.png_scale.max(1);
        self.write_png(
            with_suffix(stem, "png"),
            self.width.max(1).saturating_mul(k),
            self.height.max(1).saturating_mul(k),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn temp_dir(tag: &str) -> PathBuf {
        use std::sync::atomic::{AtomicU32, Ordering};
        static N: AtomicU32 = AtomicU32::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "granular-plot-{tag}-{}-{nanos}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
    }

    /// Two log–log series with error bars, one with hostile points.
    fn sample() -> Chart {
        let xs: Vec<f64> = (0..25).map(|i| 10f64.powf(f64::from(i) * 0.2)).collect();
        let a: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 0.8 * x.powf(-0.5))).collect();
        let mut b: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 0.3 / (1.0 + x.ln()))).collect();
        b[3] = (f64::NAN, 0.1);
        b[5] = (10.0, -1.0);
        b[7] = (0.0, 0.2);
        let ea: Vec<f64> = a.iter().map(|p| 0.15 * p.1).collect();
        let eb: Vec<f64> = b.iter().map(|p| 0.6 * p.1.abs()).collect();
        Chart::new("Density relaxation <&>", "time t", "1 \u{2212} \u{03c1}(t)")
            .with_scales(Scale::Log10, Scale::Log10)
            .with_series(Series::line_points("t^{-1/2} law", a).with_y_err(ea))
            .with_series(
                Series::points("logarithmic", b)
                    .with_y_err(eb)
                    .open_markers(),
            )
    }

    /// Checks that the document's elements nest properly (a small XML well-formedness check).
    fn check_xml(doc: &str) {
        let body = doc
            .strip_prefix("<?xml")
            .and_then(|r| r.split_once("?>"))
            .expect("xml decl")
            .1;
        let mut stack: Vec<String> = Vec::new();
        let mut rest = body;
        while let Some(i) = rest.find('<') {
            let text = &rest[..i];
            assert!(!text.contains('>'), "stray '>' in text {text:?}");
            let j = rest[i..].find('>').expect("unclosed tag") + i;
            let tag = &rest[i + 1..j];
            assert!(!tag.contains('<'), "'<' inside tag {tag:?}");
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(name.trim()),
                    "mismatched </{name}>"
                );
            } else if !tag.ends_with('/') {
                let name = tag.split_whitespace().next().expect("tag name");
                stack.push(name.to_string());
            }
            assert_eq!(
                tag.matches('"').count() % 2,
                0,
                "unbalanced quotes in {tag:?}"
            );
            rest = &rest[j + 1..];
        }
        assert!(stack.is_empty(), "unclosed elements {stack:?}");
    }

    fn png_size(data: &[u8]) -> (u32, u32) {
        assert_eq!(&data[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&data[12..16], b"IHDR", "first chunk is IHDR");
        let be = |o: usize| u32::from_be_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]]);
        (be(16), be(20))
    }

    #[test]
    fn svg_and_png_files() {
        let dir = temp_dir("both");
        let chart = sample();
        chart.write_svg(dir.join("c.svg")).expect("svg");
        let svg = std::fs::read_to_string(dir.join("c.svg")).expect("read svg");
        check_xml(&svg);
        assert!(svg.contains("<svg") && svg.contains("</svg>"));
        for s in [
            "time t",
            "law",
            "logarithmic",
            "Density relaxation &lt;&amp;&gt;",
            "\u{03c1}(t)",
        ] {
            assert!(svg.contains(s), "SVG lacks {s:?}");
        }
        // Decade tick labels as 10 with a superscript exponent.
        assert!(
            svg.contains(">10</tspan><tspan font-size=\"11.2\" dy=\"-6.72\">2</tspan>"),
            "{svg}"
        );
        assert!(!svg.contains("NaN") && !svg.contains("inf"));

        match chart.write_png(dir.join("c.png"), 640, 480) {
            Ok(()) => {
                let png = std::fs::read(dir.join("c.png")).expect("read png");
                assert_eq!(png_size(&png), (640, 480));
                chart.write_both(dir.join("fig.v1")).expect("both");
                assert!(dir.join("fig.v1.svg").exists());
                let png = std::fs::read(dir.join("fig.v1.png")).expect("read png");
                assert_eq!(png_size(&png), (1600, 1200));
            }
            // A machine without any font can still check the SVG, but say so loudly.
            Err(e @ PlotError::FontNotFound { .. }) => {
                eprintln!("SKIPPING PNG checks: {e}");
            }
            Err(e) => panic!("png: {e}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn underscores_and_carets_are_literal_in_svg() {
        let chart = Chart::new("rate_factor^2 against x_{0}", "stop_speed2", "y")
            .with_series(Series::points("stop_speed2 = 1e-4", vec![(1.0, 1.0)]));
        let svg = chart.to_svg().expect("svg");
        for literal in [
            "stop_speed2</tspan>",
            "stop_speed2 = 1e-4</tspan>",
            "rate_factor^2",
        ] {
            assert!(svg.contains(literal), "SVG lacks {literal:?}: {svg}");
        }
        // Only the explicit span is shifted: one dy (into the subscript, which ends the title).
        assert_eq!(svg.matches(" dy=\"").count(), 1, "{svg}");
        assert!(
            svg.contains("<title>rate_factor^2 against x0</title>"),
            "{svg}"
        );
    }

    #[test]
    fn png_with_explicit_missing_font_errors() {
        let mut chart = sample();
        chart.font_path = Some(PathBuf::from("no/such/font.ttf"));
        assert!(matches!(
            chart.to_png(100, 100),
            Err(PlotError::FontNotFound { .. })
        ));
        // SVG does not need the font.
        assert!(chart.to_svg().is_ok());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let chart = Chart::new("", "", "")
            .with_series(Series::line("x", vec![(1.0, 1.0)]).with_y_err(vec![]));
        assert!(matches!(
            chart.to_svg(),
            Err(PlotError::ErrorBarLength { .. })
        ));
        let empty = Chart::new("", "", "");
        assert!(empty.to_svg().is_ok());
        assert!(matches!(
            empty.to_png(0, 10),
            Err(PlotError::InvalidSize { .. })
        ));
        let err = empty.write_svg(Path::new("no/such/dir/x.svg")).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");
    }
}
