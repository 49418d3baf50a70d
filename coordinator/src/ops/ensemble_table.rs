//! Terminal reports: ensemble tables and the timing summary. Physical values come from the
//! exact sums through the observable's quantum and offset.

pub use runfile::domain::curve::{Row, rows};

/// About `k` bin indices spread evenly over `0..len` (always including the last).
pub fn sample_indices(len: usize, k: usize) -> Vec<usize> {
    if len <= k {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..k).map(|i| i * (len - 1) / (k - 1)).collect();
    v.dedup();
    v
}

/// An axis value as a table prints it: an integer (a tap, a step) as an integer, else in
/// scientific notation with 7 significant digits.
pub fn axis_text(x: f64, integers: bool) -> String {
    if integers {
        format!("{x:.0}")
    } else {
        format!("{x:.6e}")
    }
}

/// A mean to the digits its standard error supports: two significant digits of the error
/// decide the last decimal (0.338626 ± 5.3·10⁻⁵); with no error (one value, or an exact
/// zero), the shortest text that reads back as the same number. Full precision is in `--json`
/// and `--format csv`.
pub fn mean_text(mean: f64, sem: f64) -> String {
    if !mean.is_finite() {
        return format!("{mean}");
    }
    if !(sem.is_finite() && sem > 0.0) {
        return format!("{mean}");
    }
    // the decimal place of the error's second significant digit
    let place = 1 - sem.log10().floor() as i32;
    if mean != 0.0 && (mean.abs() >= 1e7 || mean.abs() < 1e-4) {
        // scientific, with as many significant digits as the error leaves
        let sig = ((mean.abs().log10().floor() as i32) + place).clamp(0, 16) as usize;
        return format!("{mean:.sig$e}");
    }
    let decimals = place.clamp(0, 17) as usize;
    format!("{mean:.decimals$}")
}

/// A standard error to two significant digits.
pub fn sem_text(sem: f64) -> String {
    if sem.is_finite() {
        format!("{sem:.1e}")
    } else {
        format!("{sem}")
    }
}

/// Formats a table of rows (all, or `k` sampled ones) with an optional extra column: axis
/// values as integers where all are, means to the digits their errors support.
pub fn table(
    axis_name: &str,
    rows: &[Row],
    k: Option<usize>,
    extra: Option<(&str, &dyn Fn(&Row) -> String)>,
) -> String {
    let idx = match k {
        Some(k) => sample_indices(rows.len(), k),
        None => (0..rows.len()).collect(),
    };
    let mut out = format!("{:>14} {:>20} {:>12} {:>8}", axis_name, "mean", "sem", "n");
    if let Some((name, _)) = extra {
        out.push_str(&format!(" {name:>12}"));
    }
    out.push('\n');
    let integers = rows
        .iter()
        .all(|r| r.axis.is_finite() && r.axis.fract() == 0.0 && r.axis.abs() < 1e15);
    for i in idx {
        let r = &rows[i];
        out.push_str(&format!(
            "{:>14} {:>20} {:>12} {:>8}",
            axis_text(r.axis, integers),
            mean_text(r.mean, r.sem),
            sem_text(r.sem),
            r.n
        ));
        if let Some((_, f)) = extra {
            out.push_str(&format!(" {:>12}", f(r)));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_with_the_digits_they_have() {
        assert_eq!(axis_text(40.0, true), "40");
        assert_eq!(axis_text(1.030255, false), "1.030255e0");
        assert_eq!(mean_text(0.338626000000000, 5.323e-5), "0.338626");
        assert_eq!(mean_text(16.503615625000002, 0.02), "16.504");
        assert_eq!(mean_text(0.5, f64::NAN), "0.5");
        assert_eq!(mean_text(2.0, 0.0), "2");
        assert_eq!(mean_text(123_456_789.0, 1234.0), "1.234568e8");
        assert_eq!(mean_text(f64::NAN, 0.1), "NaN");
        assert_eq!(sem_text(5.323e-5), "5.3e-5");
        assert_eq!(sem_text(f64::NAN), "NaN");
    }
}
