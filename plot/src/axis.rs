//! Axis ranges, tick positions and tick labels.

use super::chart::Scale;
use super::text::{Shift, Span};

/// A laid-out axis: its range in data units, and its ticks.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
    /// Labelled ticks: value and label.
    pub major: Vec<(f64, Vec<Span>)>,
    /// Unlabelled ticks.
    pub minor: Vec<f64>,
}

/// Whether `v` can be shown on an axis of this scale.
pub(crate) fn valid(scale: Scale, v: f64) -> bool {
    match scale {
        Scale::Linear => v.is_finite(),
        Scale::Log10 => v.is_finite() && v > 0.0,
    }
}

impl Axis {
    /// Fraction along the axis (0 at `lo`, 1 at `hi`); may fall outside [0, 1].
    pub(crate) fn frac(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log10 => (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10()),
        }
    }

    /// Lays out an axis for the given (already filtered or not) data values and an optional
    /// fixed range. Never panics; falls back to a default range when nothing is usable.
    pub(crate) fn build(scale: Scale, data: &[f64], fixed: Option<(f64, f64)>) -> Axis {
        let fixed = fixed
            .map(|(a, b)| (a.min(b), a.max(b)))
            .filter(|&(a, b)| valid(scale, a) && valid(scale, b) && a < b);
        match scale {
            Scale::Linear => linear(data, fixed),
            Scale::Log10 => log(data, fixed),
        }
    }
}

fn data_range(scale: Scale, data: &[f64]) -> Option<(f64, f64)> {
    let mut it = data.iter().copied().filter(|&v| valid(scale, v));
    let first = it.next()?;
    Some(it.fold((first, first), |(a, b), v| (a.min(v), b.max(v))))
}

/// 1, 2 or 5 times a power of ten, near `raw`; returns (step, mantissa).
fn nice_step(raw: f64) -> (f64, u8) {
    let e = raw.log10().floor();
    let p = 10f64.powf(e);
    let m = raw / p;
    if m < 1.5 {
        (p, 1)
    } else if m < 3.5 {
        (2.0 * p, 2)
    } else if m < 7.5 {
        (5.0 * p, 5)
    } else {
        (10.0 * p, 1)
    }
}

fn linear(data: &[f64], fixed: Option<(f64, f64)>) -> Axis {
    let (lo, hi) = match fixed {
        Some(r) => r,
        None => {
            let (mut a, mut b) = data_range(Scale::Linear, data).unwrap_or((0.0, 1.0));
            if a == b {
                let d = if a == 0.0 { 1.0 } else { a.abs() * 0.1 };
                a -= d;
                b += d;
            }
            let pad = 0.04 * (b - a);
            (a - pad, b + pad)
        }
    };
    // Guard against ranges so narrow (or wide) that the arithmetic below degenerates.
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0 && span > lo.abs().max(hi.abs()) * 1e-12) {
        return Axis {
            scale: Scale::Linear,
            lo: if lo.is_finite() { lo } else { 0.0 },
            hi: if lo.is_finite() { lo + 1.0 } else { 1.0 },
            major: Vec::new(),
            minor: Vec::new(),
        };
    }
    let (step, mant) = nice_step(span / 6.0);
    let minor_div = match mant {
        2 => 4.0,
        _ => 5.0,
    };
    let eps = step * 1e-9;
    let mut major = Vec::new();
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    for k in k0..=k1.min(k0 + 50) {
        let mut v = k as f64 * step;
        if v.abs() < eps {
            v = 0.0;
        }
        major.push((v, linear_label(v, step, lo.abs().max(hi.abs()))));
    }
    let mstep = step / minor_div;
    let mut minor = Vec::new();
    let m0 = (lo / mstep - 1e-9).ceil() as i64;
    let m1 = (hi / mstep + 1e-9).floor() as i64;
    for m in m0..=m1.min(m0 + 500) {
        if m % (minor_div as i64) != 0 {
            minor.push(m as f64 * mstep);
        }
    }
    Axis {
        scale: Scale::Linear,
        lo,
        hi,
        major,
        minor,
    }
}

/// Uses the typographic minus sign.
fn minus(s: String) -> String {
    s.replace('-', "\u{2212}")
}

fn normal(s: String) -> Span {
    Span {
        text: s,
        shift: Shift::Normal,
    }
}

fn sup(s: String) -> Span {
    Span {
        text: s,
        shift: Shift::Super,
    }
}

/// Formats a number with `d` decimals, dropping trailing zeros after the point.
fn fmt_fixed(v: f64, d: usize) -> String {
    let mut s = format!("{v:.d$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// Label of a linear tick at `v` with tick spacing `step`; `mag` is the largest magnitude on
/// the axis. Uses `a×10^k` when plain decimals would be unwieldy.
fn linear_label(v: f64, step: f64, mag: f64) -> Vec<Span> {
    if v == 0.0 {
        return vec![normal("0".into())];
    }
    let step_e = step.log10().floor() as i32;
    if mag < 1e5 && step_e >= -4 {
        let d = (-step_e).max(0) as usize;
        return vec![normal(minus(fmt_fixed(v, d)))];
    }
    scientific(v, step_e)
}

/// `a×10^k` with enough mantissa digits to resolve `10^res_e`.
fn scientific(v: f64, res_e: i32) -> Vec<Span> {
    let mut e = v.abs().log10().floor() as i32;
    let d = (e - res_e).clamp(0, 6) as usize;
    let mut m = v / 10f64.powi(e);
    // Rounding may carry into the next decade (9.99 -> 10.0).
    if fmt_fixed(m.abs(), d) == "10" {
        e += 1;
        m = v / 10f64.powi(e);
    }
    let ms = fmt_fixed(m, d);
    let exp = sup(minus(e.to_string()));
    match ms.as_str() {
        "1" => vec![normal("10".into()), exp],
        "-1" => vec![normal("\u{2212}10".into()), exp],
        _ => vec![normal(minus(ms) + "\u{00d7}10"), exp],
    }
}

fn decade_label(k: i32) -> Vec<Span> {
    vec![normal("10".into()), sup(minus(k.to_string()))]
}

fn log(data: &[f64], fixed: Option<(f64, f64)>) -> Axis {
    let (lo, hi) = match fixed {
        Some(r) => r,
        None => {
            let (a, b) = data_range(Scale::Log10, data).unwrap_or((1.0, 10.0));
            let (mut la, mut lb) = (a.log10(), b.log10());
            if la == lb {
                la -= 0.5;
                lb += 0.5;
            }
            let pad = 0.04 * (lb - la);
            la -= pad;
            lb += pad;
            // At least two labelled decades: widen to whole decades otherwise.
            if lb.floor() - la.ceil() < 1.0 {
                la = la.floor();
                lb = lb.ceil();
                if lb - la < 1.0 {
                    lb = la + 1.0;
                }
            }
            (10f64.powf(la), 10f64.powf(lb))
        }
    };
    let (la, lb) = (lo.log10(), hi.log10());
    let bad = |v: f64| !v.is_finite();
    if bad(la) || bad(lb) || lb <= la {
        return Axis {
            scale: Scale::Log10,
            lo: 1.0,
            hi: 10.0,
            major: vec![(1.0, decade_label(0)), (10.0, decade_label(1))],
            minor: Vec::new(),
        };
    }
    let k0 = (la - 1e-9).ceil() as i32;
    let k1 = (lb + 1e-9).floor() as i32;
    let inside = |v: f64| {
        let l = v.log10();
        l >= la - 1e-9 && l <= lb + 1e-9
    };
    let mut major = Vec::new();
    let mut minor = Vec::new();
    if k1 - k0 >= 1 {
        let n = k1 - k0 + 1;
        let every = ((n as f64) / 8.0).ceil().max(1.0) as i32;
        for k in k0..=k1 {
            let v = 10f64.powi(k);
            if k.rem_euclid(every) == 0 {
                major.push((v, decade_label(k)));
            } else {
                minor.push(v);
            }
        }
        if every == 1 {
            for k in (k0 - 1)..=k1 {
                for m in 2..=9 {
                    let v = f64::from(m) * 10f64.powi(k);
                    if inside(v) {
                        minor.push(v);
                    }
                }
            }
        }
    } else {
        // Less than two decades in a fixed range: label 1, 2 and 5 times powers of ten.
        for k in (k0 - 1)..=(k1 + 1) {
            for m in 1..=9 {
                let v = f64::from(m) * 10f64.powi(k);
                if !inside(v) {
                    continue;
                }
                if matches!(m, 1 | 2 | 5) {
                    let label = if k.abs() >= 4 {
                        scientific(v, k)
                    } else {
                        vec![normal(fmt_fixed(v, (-k).max(0) as usize))]
                    };
                    major.push((v, label));
                } else {
                    minor.push(v);
                }
            }
        }
    }
    Axis {
        scale: Scale::Log10,
        lo,
        hi,
        major,
        minor,
    }
}

#[cfg(test)]
mod tests {
    use super::super::text::plain;
    use super::*;

    fn labels(a: &Axis) -> Vec<String> {
        a.major.iter().map(|(_, l)| plain(l)).collect()
    }

    #[test]
    fn log_decades() {
        let a = Axis::build(Scale::Log10, &[1.0, 5e3, f64::NAN, -1.0, 0.0], None);
        assert_eq!(labels(&a), ["100", "101", "102", "103"]);
        assert!(a.lo < 1.0 && a.hi > 5e3);
        assert!(a.minor.contains(&2.0) && a.minor.contains(&2000.0));
        assert!(a.minor.iter().all(|&m| m > a.lo && m < a.hi));
        let neg = Axis::build(Scale::Log10, &[1e-3, 0.5], None);
        assert_eq!(plain(&neg.major[0].1), "10\u{2212}3");
    }

    #[test]
    fn log_narrow_and_wide() {
        let a = Axis::build(Scale::Log10, &[2.0, 3.0], None);
        assert_eq!(labels(&a), ["100", "101"]);
        let f = Axis::build(Scale::Log10, &[], Some((2.0, 30.0)));
        assert_eq!(labels(&f), ["2", "5", "10", "20"]);
        let w = Axis::build(Scale::Log10, &[1e-10, 1e10], None);
        assert!(w.major.len() <= 11 && w.major.len() >= 5);
    }

    #[test]
    fn linear_ticks() {
        let a = Axis::build(Scale::Linear, &[0.0, 1.0], None);
        assert_eq!(labels(&a), ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        let n = Axis::build(Scale::Linear, &[-3.0, 3.0], Some((-3.0, 3.0)));
        assert_eq!(plain(&n.major[0].1), "\u{2212}3");
        let big = Axis::build(Scale::Linear, &[0.0, 3e6], None);
        let bl = labels(&big);
        assert!(
            bl.contains(&"5×105".to_string()) && bl.contains(&"106".to_string()),
            "{bl:?}"
        );
        for d in [
            &[][..],
            &[f64::NAN, f64::INFINITY],
            &[2.0, 2.0],
            &[1e300, -1e300],
        ] {
            let a = Axis::build(Scale::Linear, d, None);
            assert!(a.lo < a.hi);
        }
    }
}
