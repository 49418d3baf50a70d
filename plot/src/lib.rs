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

use std::ffi::OsString;
use std::path::{Path, PathBuf};

mod axis;
mod legend;
mod map;
mod raster;
mod scene;
mod svg;
mod text;

pub use map::{Circle, Polygon, TessellationMap};
pub use text::{FONT_CANDIDATES, FONT_ENV};

/// Errors from writing a chart.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// No font file for PNG text was found.
    #[error(
        "no font for PNG text: tried {tried:?}; install a TrueType font (Debian: \
         `apt-get install fonts-dejavu-core`) or set GRANULAR_PLOT_FONT to a .ttf file"
    )]
    FontNotFound {
        /// The files that were tried.
        tried: Vec<PathBuf>,
    },
    /// A font file was found but could not be parsed.
    #[error("cannot parse font file {path}")]
    FontParse {
        /// The unparsable file.
        path: PathBuf,
    },
    /// The requested PNG size is zero or too large.
    #[error("invalid image size {width}x{height}")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// A series has a number of error bars different from its number of points.
    #[error("series {series:?} has {points} points but {errors} error bars")]
    ErrorBarLength {
        /// Label of the offending series.
        series: String,
        /// Number of points.
        points: usize,
        /// Number of error-bar half-widths.
        errors: usize,
    },
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    PngEncode(String),
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear axis with 1–2–5 ticks.
    #[default]
    Linear,
    /// Base-10 logarithmic axis with decade ticks labelled `10^k` and minor ticks at 2–9.
    Log10,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A polyline through the points.
    #[default]
    Line,
    /// A marker at each point.
    Points,
    /// A polyline and a marker at each point.
    LinePoints,
}

/// Point marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Circle.
    Circle,
    /// Square.
    Square,
    /// Upward triangle.
    TriangleUp,
    /// Diamond.
    Diamond,
    /// Downward triangle.
    TriangleDown,
    /// Diagonal cross (×).
    Cross,
    /// Plus sign (+).
    Plus,
}

impl Marker {
    /// The markers in the order series use them by default.
    pub const ALL: [Marker; 7] = [
        Marker::Circle,
        Marker::Square,
        Marker::TriangleUp,
        Marker::Diamond,
        Marker::TriangleDown,
        Marker::Cross,
        Marker::Plus,
    ];
}

/// Line dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// Solid line.
    #[default]
    Solid,
    /// Dashed line.
    Dashed,
    /// Dotted line.
    Dotted,
    /// Dash-dot line.
    DashDot,
}

/// Legend placement. A legend never hides data: a corner is used only when its box covers no
/// marker, line or error bar of the chart; the asked corner is tried first, then upper right,
/// upper left, lower left, lower right. When every corner covers data, the legend goes
/// outside the axes: to the right of the plot area (which is narrowed for it) or below the
/// x-axis label (the plot area is lowered) when the right would take half its width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// The first free corner in the default order (upper right first).
    #[default]
    Auto,
    /// Upper right corner if free.
    TopRight,
    /// Upper left corner if free.
    TopLeft,
    /// Lower left corner if free.
    BottomLeft,
    /// Lower right corner if free.
    BottomRight,
    /// Outside the axes, to the right of the plot area.
    Right,
    /// No legend.
    None,
}

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Color {
    /// White.
    pub const WHITE: Color = Color::rgb(255, 255, 255);
    /// Black.
    pub const BLACK: Color = Color::rgb(0, 0, 0);

    /// A colour from its components.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Color {
        Color { r, g, b }
    }

    /// `#rrggbb`.
    pub fn hex(&self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
}

/// Default series colours, in order (Okabe–Ito, colour-blind safe, yellow left out).
pub const PALETTE: [Color; 7] = [
    Color::rgb(0x00, 0x72, 0xb2), // blue
    Color::rgb(0xd5, 0x5e, 0x00), // vermillion
    Color::rgb(0x00, 0x9e, 0x73), // bluish green
    Color::rgb(0xcc, 0x79, 0xa7), // reddish purple
    Color::rgb(0xe6, 0x9f, 0x00), // orange
    Color::rgb(0x56, 0xb4, 0xe9), // sky blue
    Color::rgb(0x00, 0x00, 0x00), // black
];

/// One data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (markup allowed); an empty label keeps the series out of the legend.
    pub label: String,
    /// The (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Optional symmetric vertical error-bar half-widths, one per point. Non-finite or
    /// non-positive entries draw no bar.
    pub y_err: Option<Vec<f64>>,
    /// Lines, markers or both.
    pub style: Style,
    /// Colour; `None` takes the next [`PALETTE`] entry by series index.
    pub color: Option<Color>,
    /// Marker; `None` takes the next of [`Marker::ALL`] by series index.
    pub marker: Option<Marker>,
    /// Whether markers are filled (else white inside, outlined in the series colour).
    pub filled: bool,
    /// Dash pattern of the line.
    pub dash: Dash,
}

impl Series {
    /// A series with the given style and default colour, marker and dash.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series {
            label: label.into(),
            points,
            y_err: None,
            style,
            color: None,
            marker: None,
            filled: true,
            dash: Dash::Solid,
        }
    }

    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series::new(label, points, Style::Line)
    }

    /// A scatter (markers only) series.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series::new(label, points, Style::Points)
    }

    /// A line series with markers.
    pub fn line_points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series::new(label, points, Style::LinePoints)
    }

    /// Adds vertical error bars (half-widths, one per point).
    pub fn with_y_err(mut self, y_err: Vec<f64>) -> Series {
        self.y_err = Some(y_err);
        self
    }

    /// Sets the colour.
    pub fn with_color(mut self, color: Color) -> Series {
        self.color = Some(color);
        self
    }

    /// Sets the marker.
    pub fn with_marker(mut self, marker: Marker) -> Series {
        self.marker = Some(marker);
        self
    }

    /// Draws open (unfilled) markers.
    pub fn open_markers(mut self) -> Series {
        self.filled = false;
        self
    }

    /// Sets the dash pattern.
    pub fn with_dash(mut self, dash: Dash) -> Series {
        self.dash = dash;
        self
    }
}

/// A chart: axes, labels and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title above the plot (markup allowed; empty for none).
    pub title: String,
    /// x-axis label (markup allowed; empty for none).
    pub x_label: String,
    /// y-axis label (markup allowed; empty for none).
    pub y_label: String,
    /// x-axis scale.
    pub x_scale: Scale,
    /// y-axis scale.
    pub y_scale: Scale,
    /// Fixed x range; `None` fits the data (a range the scale cannot show is ignored).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data and error bars.
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Legend placement.
    pub legend: LegendPos,
    /// Light grid lines at the major ticks.
    pub grid: bool,
    /// Nominal size in px: the SVG's size, and the layout size a PNG is scaled from.
    pub width: u32,
    /// Nominal height in px.
    pub height: u32,
    /// Tick-label and legend font size in nominal px (axis labels and title are larger).
    pub font_size: f64,
    /// Scale factor of the PNG written by [`Chart::write_both`] (2 gives 1600×1200 for the
    /// default 800×600).
    pub png_scale: u32,
    /// Font file for PNG text; `None` searches (see the module docs).
    pub font_path: Option<PathBuf>,
}

impl Default for Chart {
    fn default() -> Self {
        Chart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            series: Vec::new(),
            legend: LegendPos::Auto,
            grid: false,
            width: 800,
            height: 600,
            font_size: 16.0,
            png_scale: 2,
            font_path: None,
        }
    }
}

/// `stem` with `.ext` appended (not replacing an existing extension: `fig.v2` → `fig.v2.svg`).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = OsString::from(stem.as_os_str());
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn write_file(path: &Path, data: &[u8]) -> Result<(), PlotError> {
    std::fs::write(path, data).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl Chart {
    /// A linear–linear chart with the given title and axis labels, 800×600 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Chart::default()
        }
    }

    /// Sets both axis scales.
    pub fn with_scales(mut self, x: Scale, y: Scale) -> Chart {
        self.x_scale = x;
        self.y_scale = y;
        self
    }

    /// Fixes the x range.
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Chart {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Chart {
        self.y_range = Some((lo, hi));
        self
    }

    /// Sets the legend placement.
    pub fn with_legend(mut self, legend: LegendPos) -> Chart {
        self.legend = legend;
        self
    }

    /// Turns the major-tick grid on or off.
    pub fn with_grid(mut self, grid: bool) -> Chart {
        self.grid = grid;
        self
    }

    /// Sets the nominal size in px.
    pub fn with_size(mut self, width: u32, height: u32) -> Chart {
        self.width = width;
        self.height = height;
        self
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Chart {
        self.series.push(series);
        self
    }

    /// Adds a series.
    pub fn push(&mut self, series: Series) {
        self.series.push(series);
    }

    fn nominal(&self) -> (f64, f64) {
        (f64::from(self.width.max(1)), f64::from(self.height.max(1)))
    }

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
