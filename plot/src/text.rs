//! Text: a tiny markup for super-/subscripts, font discovery and text measurement.

use std::path::{Path, PathBuf};

use super::PlotError;

/// Environment variable naming a TrueType/OpenType font file to use for PNG text.
pub const FONT_ENV: &str = "GRANULAR_PLOT_FONT";

/// Font files tried, in order, when neither [`super::Chart::font_path`] nor [`FONT_ENV`] is set.
/// These are the usual locations of DejaVu Sans (Debian/Ubuntu `fonts-dejavu-core`, Arch,
/// Fedora) and of a few common sans-serif fonts on other systems.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/local/share/fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Vertical placement of a run of text relative to the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shift {
    Normal,
    Super,
    Sub,
}

impl Shift {
    /// Font-size factor of the run.
    pub(crate) fn scale(self) -> f64 {
        match self {
            Shift::Normal => 1.0,
            Shift::Super | Shift::Sub => 0.7,
        }
    }
    /// Baseline offset in units of the base font size, positive = down (screen coordinates).
    pub(crate) fn dy(self) -> f64 {
        match self {
            Shift::Normal => 0.0,
            Shift::Super => -0.42,
            Shift::Sub => 0.22,
        }
    }
}

/// A run of text with one placement.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Span {
    pub text: String,
    pub shift: Shift,
}

/// Parses the label markup: `^x` or `^{...}` is a superscript, `_x` or `_{...}` a subscript,
/// `\^`, `\_`, `\\`, `\{` and `\}` are literal characters. Everything else is plain text.
pub(crate) fn parse_markup(s: &str) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::new();
    let mut cur = String::new();
    let mut chars = s.chars().peekable();
    let push = |out: &mut Vec<Span>, text: &mut String, shift: Shift| {
        if !text.is_empty() {
            out.push(Span {
                text: std::mem::take(text),
                shift,
            });
        }
    };
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.peek() {
                Some(&n) if matches!(n, '^' | '_' | '\\' | '{' | '}') => {
                    cur.push(n);
                    chars.next();
                }
                _ => cur.push('\\'),
            },
            '^' | '_' => {
                let shift = if c == '^' { Shift::Super } else { Shift::Sub };
                let mut inner = String::new();
                match chars.peek() {
                    Some('{') => {
                        chars.next();
                        let mut depth = 1usize;
                        for n in chars.by_ref() {
                            match n {
                                '{' => depth += 1,
                                '}' => {
                                    depth -= 1;
                                    if depth == 0 {
                                        break;
                                    }
                                }
                                _ => {}
                            }
                            inner.push(n);
                        }
                    }
                    Some(_) => inner.push(chars.next().unwrap_or(' ')),
                    None => {
                        cur.push(c);
                        continue;
                    }
                }
                push(&mut out, &mut cur, Shift::Normal);
                push(&mut out, &mut inner, shift);
            }
            _ => cur.push(c),
        }
    }
    push(&mut out, &mut cur, Shift::Normal);
    out
}

/// Plain text of spans (for tests and SVG titles).
#[cfg(test)]
pub(crate) fn plain(spans: &[Span]) -> String {
    spans.iter().map(|s| s.text.as_str()).collect()
}

/// A loaded font file.
pub(crate) struct Font {
    data: Vec<u8>,
    path: PathBuf,
}

impl Font {
    /// Loads a font: `explicit` if given, else [`FONT_ENV`], else the first of
    /// [`FONT_CANDIDATES`] that exists.
    pub(crate) fn load(explicit: Option<&Path>) -> Result<Font, PlotError> {
        let mut tried = Vec::new();
        let env = std::env::var_os(FONT_ENV).filter(|v| !v.is_empty());
        let candidates: Vec<PathBuf> = if let Some(p) = explicit {
            vec![p.to_path_buf()]
        } else if let Some(p) = env {
            vec![PathBuf::from(p)]
        } else {
            FONT_CANDIDATES.iter().map(PathBuf::from).collect()
        };
        for path in candidates {
            match std::fs::read(&path) {
                Ok(data) => {
                    if ttf_parser::Face::parse(&data, 0).is_err() {
                        return Err(PlotError::FontParse { path });
                    }
                    return Ok(Font { data, path });
                }
                Err(_) => tried.push(path),
            }
        }
        Err(PlotError::FontNotFound { tried })
    }

    /// The parsed face (parsing is cheap: it only reads the table directory).
    pub(crate) fn face(&self) -> ttf_parser::Face<'_> {
        // `load` checked that the data parses.
        ttf_parser::Face::parse(&self.data, 0).expect("font was validated on load")
    }

    /// Where the font was loaded from.
    #[allow(dead_code)]
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
}

/// Measures text: with a font's advance widths if available, else with rough DejaVu-like
/// per-character estimates.
pub(crate) struct Measurer<'a> {
    face: Option<ttf_parser::Face<'a>>,
}

impl<'a> Measurer<'a> {
    pub(crate) fn new(font: Option<&'a Font>) -> Self {
        Measurer {
            face: font.map(Font::face),
        }
    }

    /// Advance width of one character in em units.
    fn char_em(&self, c: char) -> f64 {
        if let Some(face) = &self.face {
            let upem = f64::from(face.units_per_em().max(1));
            let gid = face.glyph_index(c).unwrap_or(ttf_parser::GlyphId(0));
            return f64::from(face.glyph_hor_advance(gid).unwrap_or(0)) / upem;
        }
        match c {
            ' ' | '.' | ',' | ':' | ';' | 'i' | 'l' | 'j' | '!' | '|' | '\'' => 0.32,
            'f' | 't' | 'r' | '(' | ')' | '[' | ']' | 'I' => 0.4,
            'm' | 'w' | 'M' | 'W' => 0.9,
            c if c.is_ascii_uppercase() => 0.7,
            c if c.is_ascii_digit() => 0.64,
            '−' | '+' | '×' | '=' | '<' | '>' => 0.84,
            _ => 0.6,
        }
    }

    /// Width of the spans at base font size `size`.
    pub(crate) fn width(&self, spans: &[Span], size: f64) -> f64 {
        spans
            .iter()
            .map(|s| {
                let k = size * s.shift.scale();
                s.text.chars().map(|c| self.char_em(c) * k).sum::<f64>()
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup() {
        let s = parse_markup("t^{-1/2} x_0 a\\_b 10^3");
        assert_eq!(plain(&s), "t-1/2 x0 a_b 103");
        assert_eq!(s[1].shift, Shift::Super);
        assert_eq!(s[1].text, "-1/2");
        assert_eq!(s[3].shift, Shift::Sub);
        assert_eq!(s.last().map(|s| s.shift), Some(Shift::Super));
        assert_eq!(plain(&parse_markup("x^")), "x^");
        assert!(parse_markup("").is_empty());
    }
}
