//! Text: a tiny markup for super-/subscripts, font discovery and text measurement.

use std::path::{Path, PathBuf};

use super::chart::PlotError;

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

/// Parses the label markup. Markup lives only in explicit spans: `_{...}` is a subscript and
/// `^{...}` a superscript (braces inside must balance; markup inside a span is not nested). A `_` or
/// `^` not followed by `{` is a literal character, so `stop_speed2` and `x^2` print as typed.
/// `\_`, `\^`, `\{`, `\}` and `\\` are the literal characters (only needed before a brace, as
/// in `a\_{b}`); a span whose `{` is never closed is literal text.
pub(crate) fn parse_markup(s: &str) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::new();
    let mut cur = String::new();
    let push = |out: &mut Vec<Span>, text: &mut String, shift: Shift| {
        if !text.is_empty() {
            out.push(Span {
                text: std::mem::take(text),
                shift,
            });
        }
    };
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match c {
            '\\' if matches!(chars.get(i + 1), Some('^' | '_' | '\\' | '{' | '}')) => {
                cur.push(chars[i + 1]);
                i += 2;
            }
            '^' | '_' if chars.get(i + 1) == Some(&'{') => {
                // The matching close brace, if any; escaped braces do not count.
                let mut depth = 0usize;
                let mut close = None;
                let mut j = i + 1;
                while j < chars.len() {
                    match chars[j] {
                        '\\' => j += 1,
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                close = Some(j);
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
                let Some(close) = close else {
                    cur.push(c);
                    i += 1;
                    continue;
                };
                let inner: String = chars[i + 2..close].iter().collect();
                let mut inner = unescape(&inner);
                let shift = if c == '^' { Shift::Super } else { Shift::Sub };
                push(&mut out, &mut cur, Shift::Normal);
                push(&mut out, &mut inner, shift);
                i = close + 1;
            }
            _ => {
                cur.push(c);
                i += 1;
            }
        }
    }
    push(&mut out, &mut cur, Shift::Normal);
    out
}

/// The text of a span's inside with its escapes resolved (nested markup is not shifted again).
fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, chars.peek()) {
            ('\\', Some(&n)) if matches!(n, '^' | '_' | '\\' | '{' | '}') => {
                out.push(n);
                chars.next();
            }
            _ => out.push(c),
        }
    }
    out
}

/// Appends a span to a line, merging it into the last span when the placement is the same.
fn append(line: &mut Vec<Span>, span: Span) {
    match line.last_mut() {
        Some(last) if last.shift == span.shift => last.text.push_str(&span.text),
        _ => line.push(span),
    }
}

/// Breaks `spans` into lines no wider than `max_w` at base size `size`, at the spaces of
/// normal text (a sub- or superscript never breaks), and shrinks the size when a single word
/// is still wider. Returns the lines and the size to draw them at. Text that fits is
/// returned unchanged as one line.
pub(crate) fn wrap(
    spans: &[Span],
    size: f64,
    max_w: f64,
    m: &Measurer<'_>,
) -> (Vec<Vec<Span>>, f64) {
    if spans.is_empty() || m.width(spans, size) <= max_w {
        return (vec![spans.to_vec()], size);
    }
    let mut words: Vec<Vec<Span>> = vec![Vec::new()];
    for s in spans {
        if s.shift == Shift::Normal {
            for (k, part) in s.text.split(' ').enumerate() {
                if k > 0 {
                    words.push(Vec::new());
                }
                if !part.is_empty() {
                    let w = words.last_mut().expect("words is never empty");
                    append(
                        w,
                        Span {
                            text: part.to_string(),
                            shift: Shift::Normal,
                        },
                    );
                }
            }
        } else {
            let w = words.last_mut().expect("words is never empty");
            append(w, s.clone());
        }
    }
    words.retain(|w| !w.is_empty());
    let mut lines: Vec<Vec<Span>> = Vec::new();
    let mut cur: Vec<Span> = Vec::new();
    for w in words {
        let mut cand = cur.clone();
        if !cand.is_empty() {
            append(
                &mut cand,
                Span {
                    text: " ".into(),
                    shift: Shift::Normal,
                },
            );
        }
        for s in &w {
            append(&mut cand, s.clone());
        }
        if cur.is_empty() || m.width(&cand, size) <= max_w {
            cur = cand;
        } else {
            lines.push(std::mem::replace(&mut cur, w));
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    let widest = lines.iter().map(|l| m.width(l, size)).fold(0.0, f64::max);
    (lines, fit(widest, size, max_w))
}

/// The size at which text `w` wide at `size` is at most `max_w` wide (`size` if it fits).
pub(crate) fn fit(w: f64, size: f64, max_w: f64) -> f64 {
    if w > max_w && max_w > 0.0 {
        size * max_w / w
    } else {
        size
    }
}

/// Plain text of spans (the SVG's `<title>`, and tests).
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
        let s = parse_markup("t^{-1/2} x_{0} a\\_{b} 10^{3}");
        assert_eq!(plain(&s), "t-1/2 x0 a_{b} 103");
        assert_eq!(s[1].shift, Shift::Super);
        assert_eq!(s[1].text, "-1/2");
        assert_eq!(s[3].shift, Shift::Sub);
        assert_eq!(s.last().map(|s| s.shift), Some(Shift::Super));
        assert_eq!(plain(&parse_markup("x^")), "x^");
        assert!(parse_markup("").is_empty());
        // Nested braces stay inside the span.
        let s = parse_markup("N_{c}^{(p{q})}");
        assert_eq!(s.len(), 3);
        assert_eq!((s[1].text.as_str(), s[1].shift), ("c", Shift::Sub));
        assert_eq!((s[2].text.as_str(), s[2].shift), ("(p{q})", Shift::Super));
    }

    #[test]
    fn bare_underscore_and_caret_are_literal() {
        for t in [
            "stop_speed2 = 1e-4",
            "x^2 + y_0",
            "a_",
            "ml\\_neg",
            "_{unclosed",
        ] {
            let s = parse_markup(t);
            assert_eq!(s.len(), 1, "{t}: {s:?}");
            assert_eq!(s[0].shift, Shift::Normal, "{t}");
        }
        assert_eq!(plain(&parse_markup("stop_speed2")), "stop_speed2");
        assert_eq!(plain(&parse_markup("ml\\_neg")), "ml_neg");
        assert_eq!(plain(&parse_markup("_{unclosed")), "_{unclosed");
    }
}
