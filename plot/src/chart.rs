//! The chart as data: its series, styles, axes' scales and legend placement, the builder
//! methods, and the errors of writing it. Rendering (`Chart::to_svg`, `Chart::to_png`) sits in
//! the crate root over the scene, raster and SVG modules, which read these types.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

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
pub(crate) fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = OsString::from(stem.as_os_str());
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

pub(crate) fn write_file(path: &Path, data: &[u8]) -> Result<(), PlotError> {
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

    pub(crate) fn nominal(&self) -> (f64, f64) {
        (f64::from(self.width.max(1)), f64::from(self.height.max(1)))
    }
}
