//! Terminal reports: ensemble tables and the timing summary. Physical values come from the
//! exact sums through the observable's quantum and offset.

pub use crate::domain::curve::{Row, rows};

/// About `k` bin indices spread evenly over `0..len` (always including the last).
pub fn sample_indices(len: usize, k: usize) -> Vec<usize> {
    if len <= k {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..k).map(|i| i * (len - 1) / (k - 1)).collect();
    v.dedup();
    v
}

/// Formats a table of rows (all, or `k` sampled ones) with an optional extra column.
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
    for i in idx {
        let r = &rows[i];
        out.push_str(&format!(
            "{:>14.6e} {:>20.15} {:>12.3e} {:>8}",
            r.axis, r.mean, r.sem, r.n
        ));
        if let Some((_, f)) = extra {
            out.push_str(&format!(" {:>12}", f(r)));
        }
        out.push('\n');
    }
    out
}
