//! `granular report RUN.mcap… --out DIR`: a run (or several rsa runs pooled) shown as the
//! thesis's figures. Every figure that fits the run's model is built in memory first
//! ([`Report`]), then the output directory is checked (every file the report would write must be absent, unless `--force`), and only then
//! are the files written: each figure as `stem.svg` and `stem.png`, and `index.html`, which
//! shows the PNGs with captions, links the SVGs, and puts the fitted parameters beside the
//! thesis's values (those come from [`thesis_reference`], never from a computation).
//!
//! The per-model figures live in [`fractional`] (ch. 8), [`rsa`] (ch. 9: also a library of the
//! chapter's analyses) and [`tapping`] (ch. 4–6).

pub mod fractional;
pub mod page;
pub mod rsa;
mod rsa_conventions;
mod rsa_p_min;
pub mod tapping;
pub mod thesis_reference;

use plot::PlotError;
use proto::model::Plan;
use runfile::domain::input::InputError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use worker::models::ModelSpec;

pub use page::{
    Comparison, Drawing, Figure, MlFit, ModelReport, PooledFn, RunData, Section, SectionsFn, curve,
    ml_fit, pm, report_of, thin, thin_log,
};

/// What `granular report` reads and where it writes it (the CLI's `ReportArgs`).
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The run files: one run, or several rsa runs pooled into one report (chapter 9 compares
    /// sweeps that need runs of different lengths).
    pub runs: Vec<PathBuf>,
    /// The existing directory the figures and `index.html` go into.
    pub out: PathBuf,
    /// Overwrite files already in `out`.
    pub force: bool,
    /// The models' reports (the coordinator's registry, `cli::models::REPORTS`).
    pub reports: &'static [ModelReport],
}

/// Why `granular report` failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Bad input (not a run file, no output directory, files in the way): exit 2.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Writing a figure or the page failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl ReportError {
    /// Whether this is bad input (exit 2).
    pub fn is_input(&self) -> bool {
        matches!(self, ReportError::Input(_))
    }
}

/// A whole report.
pub struct Report {
    /// Page title.
    pub title: String,
    /// What run it shows (file name, model, seed, command line).
    pub provenance: Vec<String>,
    /// Sections.
    pub sections: Vec<Section>,
}

fn input_err(msg: impl Into<String>) -> InputError {
    InputError(msg.into())
}

/// Reads a run file for a report; a missing file or one that is not a run is an input error.
pub fn open_run(path: &Path) -> Result<RunData, InputError> {
    if !path.is_file() {
        return Err(input_err(format!("{}: no such file", path.display())));
    }
    if let Some(pid) = runfile::lock::live_holder(path) {
        return Err(input_err(format!(
            "{} is in use by process {pid} (a run, resume or merge writing it): report it once \
             it ends, or follow it with `granular watch {} --html DIR`",
            path.display(),
            path.display()
        )));
    }
    let file = runfile::reader::read_run(path)
        .map_err(|e| input_err(format!("{}: not a granular run file: {e}", path.display())))?;
    let plan: Plan<ModelSpec> = runfile::config::StoredConfig::read(&file.meta.config)
        .map_err(|e| {
            input_err(format!(
                "{}: the run config holds no plan of a known model: {e}",
                path.display()
            ))
        })?
        .plan;
    if plan.points.is_empty() {
        return Err(input_err(format!(
            "{}: the run has no points",
            path.display()
        )));
    }
    let run = RunData::new(file, plan, None);
    if run.file.ensembles.is_empty() {
        return Err(input_err(format!(
            "{}: the run ({}) holds no committed unit yet: nothing to show",
            path.display(),
            run.state
        )));
    }
    Ok(run)
}

/// Builds the report of a run (nothing is written), with the sections `reports` gives its
/// model.
pub fn build(run: &RunData, name: &str, reports: &[ModelReport]) -> Result<Report, InputError> {
    let model = run.plan.points[0].model.name();
    if run.plan.points.iter().any(|p| p.model.name() != model) {
        return Err(input_err("the run mixes models; a report shows one model"));
    }
    let sections = (report_of(reports, model)?.sections)(run)?;
    let m = &run.file.meta;
    let mut provenance = vec![
        format!("run file: {name}"),
        format!(
            "model: {model}; {} points; master seed {}",
            run.plan.points.len(),
            m.master_seed
        ),
        format!(
            "program {}; run {} started {}",
            m.program_version, m.run_id, m.started
        ),
        format!("command line: {}", m.command_line),
    ];
    if run.partial() {
        let (done, planned) = run.realizations();
        provenance.push(format!(
            "{} run, PARTIAL: the figures show its {} committed units ({done} of {planned} \
             realizations); `granular resume` finishes it",
            run.state,
            run.file.units.len()
        ));
    }
    Ok(Report {
        title: format!("granular report: {model} run {name}"),
        provenance,
        sections,
    })
}

/// Builds the report of several runs of one model pooled (nothing is written), for a model
/// whose report pools runs ([`ModelReport::pooled`]; rsa); runs of several models, or of a
/// model whose figures are per run, are refused.
pub fn build_pooled(
    runs: &[(String, &RunData)],
    reports: &[ModelReport],
) -> Result<Report, InputError> {
    let Some((_, first)) = runs.first() else {
        return Err(input_err("no run to report"));
    };
    let model = first.plan.points[0].model.name();
    for (name, run) in runs {
        if let Some(p) = run.plan.points.iter().find(|p| p.model.name() != model) {
            return Err(input_err(format!(
                "{name}: a {} run among {model} runs; runs of one model are pooled",
                p.model.name()
            )));
        }
    }
    let Some(pooled) = report_of(reports, model)?.pooled else {
        let can: Vec<&str> = reports
            .iter()
            .filter(|r| r.pooled.is_some())
            .map(|r| r.model)
            .collect();
        return Err(input_err(format!(
            "{model} runs are not pooled into one report (give one run file; {} runs are)",
            can.join(", ")
        )));
    };
    let (provenance, sections) = pooled(runs)?;
    Ok(Report {
        title: format!("granular report: {} {model} runs pooled", runs.len()),
        provenance,
        sections,
    })
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Report {
    /// Every file the report writes, relative to the output directory.
    pub fn files(&self) -> Vec<String> {
        let mut f = vec!["index.html".to_string()];
        for s in &self.sections {
            for g in &s.figures {
                f.push(format!("{}.svg", g.stem));
                f.push(format!("{}.png", g.stem));
            }
        }
        f
    }

    /// The index page.
    pub fn html(&self) -> String {
        let mut h = String::new();
        let _ = writeln!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>",
            html_escape(&self.title)
        );
        h.push_str(
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}\
             figure{margin:1.5em 0}img{max-width:100%;border:1px solid #ddd}\
             figcaption{font-size:0.95em;color:#333}table{border-collapse:collapse}\
             td,th{border:1px solid #bbb;padding:0.2em 0.6em;text-align:left}\
             .ref{color:#555}</style>\n</head>\n<body>\n",
        );
        let _ = writeln!(h, "<h1>{}</h1>", html_escape(&self.title));
        h.push_str("<ul>\n");
        for p in &self.provenance {
            let _ = writeln!(h, "<li>{}</li>", html_escape(p));
        }
        h.push_str("</ul>\n");
        for s in &self.sections {
            let _ = writeln!(h, "<h2>{}</h2>", html_escape(&s.title));
            for n in &s.notes {
                let _ = writeln!(h, "<p>{}</p>", html_escape(n));
            }
            if !s.comparisons.is_empty() {
                h.push_str(
                    "<table>\n<tr><th>quantity</th><th>this run</th>\
                     <th class=\"ref\">reference (thesis or exact, as labelled)</th></tr>\n",
                );
                for c in &s.comparisons {
                    let _ = writeln!(
                        h,
                        "<tr><td>{}</td><td>{}</td><td class=\"ref\">{}</td></tr>",
                        html_escape(&c.quantity),
                        html_escape(&c.this_run),
                        html_escape(&c.reference)
                    );
                }
                h.push_str("</table>\n");
            }
            for (k, g) in s.figures.iter().enumerate() {
                let stem = html_escape(&g.stem);
                let _ = writeln!(
                    h,
                    "<figure id=\"{stem}\">\n<img src=\"{stem}.png\" alt=\"{}\">\n\
                     <figcaption><b>{}.</b> {} (<a href=\"{stem}.svg\">SVG</a>)</figcaption>\n</figure>",
                    html_escape(&g.caption),
                    k + 1,
                    html_escape(&g.caption)
                );
            }
        }
        h.push_str("</body>\n</html>\n");
        h
    }

    /// Writes every figure (SVG and PNG) into `dir`, not the index page.
    pub fn write_figures(&self, dir: &Path) -> Result<(), PlotError> {
        for s in &self.sections {
            for g in &s.figures {
                g.drawing.write_both(&dir.join(&g.stem))?;
            }
        }
        Ok(())
    }

    /// Writes every figure and the index page into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), PlotError> {
        self.write_figures(dir)?;
        let index = dir.join("index.html");
        std::fs::write(&index, self.html()).map_err(|source| PlotError::Io {
            path: index,
            source,
        })
    }
}

/// What `granular report` wrote (`granular report --json` prints it). Fields in alphabetical
/// order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Written {
    /// Figures written (each as SVG and PNG).
    pub figures: usize,
    /// The index page.
    pub index: PathBuf,
}

/// `granular report`: builds the report of `args.runs` (one run, or several rsa runs pooled)
/// and writes it into `args.out`.
pub fn report(args: &ReportOptions) -> Result<Written, ReportError> {
    let runs = args
        .runs
        .iter()
        .map(|r| open_run(r))
        .collect::<Result<Vec<_>, _>>()?;
    // a missing --out directory is created, but only once the runs have been read and the
    // report built (bad input writes nothing); a file there is refused
    if args.out.exists() {
        runfile::domain::input::check_output_dir(&args.out)?;
    }
    let name = |p: &PathBuf| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let report = match &runs[..] {
        [run] => build(run, &name(&args.runs[0]), args.reports)?,
        _ => {
            let named: Vec<(String, &RunData)> =
                args.runs.iter().map(name).zip(runs.iter()).collect();
            build_pooled(&named, args.reports)?
        }
    };
    if !args.force
        && let Some(f) = report
            .files()
            .iter()
            .map(|f| args.out.join(f))
            .find(|f| f.exists())
    {
        return Err(input_err(format!(
            "--out: {} exists (use --force to overwrite)",
            f.display()
        ))
        .into());
    }
    if !args.out.exists() {
        std::fs::create_dir_all(&args.out).map_err(|e| {
            input_err(format!(
                "--out {}: cannot create it: {e}",
                args.out.display()
            ))
        })?;
    }
    runfile::domain::input::check_writable(&args.out, &format!("--out {}", args.out.display()))?;
    report.write(&args.out)?;
    Ok(Written {
        figures: report.sections.iter().map(|s| s.figures.len()).sum(),
        index: args.out.join("index.html"),
    })
}

#[cfg(test)]
mod tests {
    /// Taps 1…500 thinned for a log axis: the first taps are all kept, the late ones sparse,
    /// the ends kept, and never more than about the asked number.
    #[test]
    fn thin_log_spreads_markers_evenly_in_log_time() {
        let c: Vec<(f64, f64, f64)> = (0..=500).map(|t| (f64::from(t), 0.0, 0.0)).collect();
        let v = super::thin_log(&c, 60);
        let taps: Vec<f64> = v.iter().map(|r| r.0).collect();
        assert_eq!(taps[..4], [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(*taps.last().unwrap(), 500.0);
        assert!(
            taps.len() <= 61 && taps.len() >= 40,
            "{} markers",
            taps.len()
        );
        // consecutive markers at least a log step apart (but for the last)
        let step = 500f64.ln() / 59.0;
        for w in taps[..taps.len() - 1].windows(2) {
            assert!(w[1].ln() - w[0].ln() >= step - 1e-12, "{w:?}");
        }
    }

    use super::*;
    use plot::Chart;

    #[test]
    fn thin_keeps_ends_and_bounds_the_count() {
        let c: Vec<(f64, f64, f64)> = (0..500).map(|k| (k as f64, 0.0, 0.0)).collect();
        let t = thin(&c, 40);
        assert!(t.len() <= 41 && t.len() >= 38, "{}", t.len());
        assert_eq!((t[0].0, t[t.len() - 1].0), (0.0, 499.0));
        assert_eq!(thin(&c[..10], 40).len(), 10);
    }

    #[test]
    fn pm_rounds_to_the_error() {
        assert_eq!(pm(0.87654, 0.0012), "0.8765 ± 0.0012");
        assert_eq!(pm(163.2, 12.0), "163 ± 12");
        assert_eq!(pm(f64::NAN, 1.0), "–");
    }

    #[test]
    fn html_escapes_captions_and_lists_every_figure() {
        let mut s = Section::new("a < b");
        s.chart("one", "ρ & θ", Chart::new("t", "x", "y"));
        s.compare("α", "0.5", "thesis 0.6");
        let r = Report {
            title: "T".into(),
            provenance: vec![],
            sections: vec![s],
        };
        let h = r.html();
        assert!(h.contains("a &lt; b") && h.contains("ρ &amp; θ"));
        assert!(h.contains("<img src=\"one.png\""));
        assert_eq!(r.files(), vec!["index.html", "one.svg", "one.png"]);
    }
}
