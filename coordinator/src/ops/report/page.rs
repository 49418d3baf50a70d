//! The pieces a report is made of, shared by every model's figures: sections, figures and
//! comparisons with the thesis, the run as read, ensemble curves and their thinning, the
//! Mittag-Leffler fit as `granular fit` makes it, and `value ± error` text.

use plot::{Chart, PlotError, TessellationMap};
use runfile::domain::input::InputError;
use runfile::records::EnsembleSeries;
use std::path::Path;

/// The sections of one run of a model.
pub type SectionsFn = fn(&RunData) -> Result<Vec<Section>, InputError>;

/// The provenance lines and the sections of several runs of one model pooled into one report
/// (the runs named as the user gave them).
pub type PooledFn = fn(&[(String, &RunData)]) -> Result<(Vec<String>, Vec<Section>), InputError>;

/// A model's report, as the coordinator's registry of models gives it
/// (`cli/models/mod.rs`, from each model's `ModelSettings::REPORT`): `report` and `watch`
/// learn the models' figures from it, so no operation names a model.
#[derive(Debug, Clone, Copy)]
pub struct ModelReport {
    /// The model's name, as the worker's registry spells it (`ModelSpec::name`).
    pub model: &'static str,
    /// The sections of one run.
    pub sections: SectionsFn,
    /// The sections of several runs pooled, for a model whose figures compare runs (rsa:
    /// chapter 9's sweeps need runs of different lengths); `None` refuses several runs.
    pub pooled: Option<PooledFn>,
}

/// The report of `model` among `reports`, or an error naming the models that have one.
pub fn report_of<'a>(
    reports: &'a [ModelReport],
    model: &str,
) -> Result<&'a ModelReport, InputError> {
    reports.iter().find(|r| r.model == model).ok_or_else(|| {
        let names: Vec<&str> = reports.iter().map(|r| r.model).collect();
        InputError(format!(
            "no report for a {model} run (reports exist for {})",
            names.join(", ")
        ))
    })
}

/// A drawable figure.
pub enum Drawing {
    /// A line/scatter chart.
    Chart(Box<Chart>),
    /// A tessellation map.
    Map(Box<TessellationMap>),
}

impl Drawing {
    pub(super) fn write_both(&self, stem: &Path) -> Result<(), PlotError> {
        match self {
            Drawing::Chart(c) => c.write_both(stem),
            Drawing::Map(m) => m.write_both(stem),
        }
    }
}

/// One figure of the report.
pub struct Figure {
    /// File stem inside the output directory (`stem.svg`, `stem.png`).
    pub stem: String,
    /// Caption shown under it (plain text).
    pub caption: String,
    /// The figure.
    pub drawing: Drawing,
}

/// A table row: a quantity, what this run gives, and what the thesis reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The quantity (e.g. `α, ξ = 1 %`).
    pub quantity: String,
    /// This run's value (with its uncertainty), or why there is none.
    pub this_run: String,
    /// The thesis's value, or the exact value when the theory gives one, labelled.
    pub reference: String,
}

/// One section (a group of figures and a table).
pub struct Section {
    /// Heading.
    pub title: String,
    /// Figures, in order.
    pub figures: Vec<Figure>,
    /// Parameters beside the reference values.
    pub comparisons: Vec<Comparison>,
    /// Remarks (plain text paragraphs).
    pub notes: Vec<String>,
}

impl Section {
    /// An empty section.
    pub fn new(title: impl Into<String>) -> Section {
        Section {
            title: title.into(),
            figures: Vec::new(),
            comparisons: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Adds a chart.
    pub fn chart(&mut self, stem: &str, caption: impl Into<String>, chart: Chart) {
        self.figures.push(Figure {
            stem: stem.to_string(),
            caption: caption.into(),
            drawing: Drawing::Chart(Box::new(chart)),
        });
    }

    /// Adds a row to the table.
    pub fn compare(
        &mut self,
        quantity: impl Into<String>,
        this_run: impl Into<String>,
        reference: impl Into<String>,
    ) {
        self.comparisons.push(Comparison {
            quantity: quantity.into(),
            this_run: this_run.into(),
            reference: reference.into(),
        });
    }
}

/// The run as read for a report: the file and its plan (the view `inspect` and `fit` use).
pub type RunData = runfile::view::RunView;

/// A Mittag-Leffler fit of a report, made by `granular fit`'s code ([`crate::ops::fit`]), with
/// the standard errors to quote.
pub struct MlFit {
    /// The fit.
    pub fit: worker::numerics::fit::FitResult,
    /// Per parameter (order of the law's names): the batch standard error when the file holds
    /// batch means and enough batches were fitted, else the fit's own (naive) one.
    pub stderr: [f64; 4],
    /// Whether `stderr` are batch standard errors.
    pub batch: bool,
    /// The intervals and statuses to quote (jackknife over the batches), when the file holds
    /// batch means.
    pub intervals: Option<worker::numerics::intervals::Intervals>,
}

impl MlFit {
    /// Value and quoted standard error of parameter `name` (NaN for a name the law lacks).
    pub fn param(&self, name: &str) -> (f64, f64) {
        self.fit
            .params
            .iter()
            .position(|p| p.name == name)
            .map_or((f64::NAN, f64::NAN), |j| {
                (self.fit.params[j].value, self.stderr[j])
            })
    }

    /// Parameter `name` as the report quotes it: value, 68 % interval and status from the
    /// intervals, or, without them, the value ± its naive error, marked so.
    pub fn quote(&self, name: &str) -> String {
        let Some(j) = self.fit.params.iter().position(|p| p.name == name) else {
            return "–".into();
        };
        match &self.intervals {
            Some(iv) => worker::numerics::intervals::describe(&iv.params[j]),
            None => format!(
                "{} (naive error: the file has no batch means)",
                pm(self.fit.params[j].value, self.fit.params[j].stderr)
            ),
        }
    }
}

/// The Mittag-Leffler fit of `observable` at `point` over the bins with t ≥ `from` (and
/// t > 0), as `granular fit --from FROM` makes it; `None` without that series, `Err` with why
/// the fit failed.
pub fn ml_fit(
    run: &RunData,
    point: usize,
    observable: &str,
    from: f64,
) -> Option<Result<MlFit, String>> {
    use worker::numerics::fit::{FitOptions, Law};
    let e = run.series(point, observable)?;
    let options = FitOptions {
        from,
        ..FitOptions::default()
    };
    let mut c = crate::ops::fit::fit_series(run, e, &[(Law::MittagLeffler, options)]);
    let (_, result) = c.fits.pop()?;
    let batch = c.batch_errors.pop().flatten().and_then(|b| b.stderr);
    let intervals = c.intervals.pop().flatten();
    Some(result.map(|fit| {
        let own: [f64; 4] = std::array::from_fn(|j| fit.params[j].stderr);
        match batch {
            Some(se) => MlFit {
                stderr: std::array::from_fn(|j| se[j]),
                batch: true,
                intervals,
                fit,
            },
            None => MlFit {
                stderr: own,
                batch: false,
                intervals,
                fit,
            },
        }
    }))
}

/// A curve of an ensemble series: (axis, mean, sem) rows with a finite mean.
pub fn curve(series: &EnsembleSeries) -> Vec<(f64, f64, f64)> {
    series
        .rows
        .iter()
        .filter(|r| r.mean.is_finite() && r.n > 0)
        .map(|r| (r.axis, r.mean, r.sem))
        .collect()
}

/// At most about `n` rows of a curve, evenly spread in index (the first and last kept), for
/// markers that stay readable; fits and laws use every row.
pub fn thin(c: &[(f64, f64, f64)], n: usize) -> Vec<(f64, f64, f64)> {
    if c.len() <= n || n < 2 {
        return c.to_vec();
    }
    let step = c.len().div_ceil(n);
    let mut v: Vec<_> = c.iter().copied().step_by(step).collect();
    if let (Some(l), Some(last)) = (v.last(), c.last())
        && l.0 != last.0
    {
        v.push(*last);
    }
    v
}

/// At most about `n` rows of a curve with positive axis values, evenly spread in ln(axis) (the
/// first and last kept): markers for a log axis whose bins are linear, such as taps, where
/// [`thin`] would leave the early, fast part with one marker.
pub fn thin_log(c: &[(f64, f64, f64)], n: usize) -> Vec<(f64, f64, f64)> {
    let pos: Vec<_> = c.iter().copied().filter(|r| r.0 > 0.0).collect();
    let (Some(first), Some(last)) = (pos.first(), pos.last()) else {
        return Vec::new();
    };
    if pos.len() <= n || n < 2 {
        return pos;
    }
    let step = (last.0.ln() - first.0.ln()) / (n - 1) as f64;
    let mut v = vec![*first];
    for r in &pos[1..] {
        if r.0.ln() >= v.last().expect("first kept").0.ln() + step || r.0 == last.0 {
            v.push(*r);
        }
    }
    v
}

/// `value ± stderr` with the precision the error allows (two significant digits of it).
pub fn pm(value: f64, stderr: f64) -> String {
    if !value.is_finite() {
        return "–".to_string();
    }
    if !(stderr.is_finite() && stderr > 0.0) {
        return format!("{value:.4}");
    }
    let digits = (1 - stderr.log10().floor() as i32).clamp(0, 12) as usize;
    format!("{value:.digits$} ± {stderr:.digits$}")
}

/// At most `n` items of `v`, evenly spread, the first and the last kept.
pub fn spread<T: Copy>(v: &[T], n: usize) -> Vec<T> {
    if v.len() <= n {
        return v.to_vec();
    }
    if n < 2 {
        return v.iter().copied().take(n).collect();
    }
    (0..n).map(|k| v[k * (v.len() - 1) / (n - 1)]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_keeps_the_ends_and_at_most_n() {
        let v: Vec<u32> = (0..19).collect();
        assert_eq!(spread(&v, 4), vec![0, 6, 12, 18]);
        assert_eq!(spread(&v[..3], 7), vec![0, 1, 2]);
        assert_eq!(spread(&v, 1), vec![0]);
    }
}
