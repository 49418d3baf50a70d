//! `granular analyze`: structure analysis (thesis ch. 5) of disk packings — Voronoi shape
//! factors and classes G1–G8, Delaunay free volumes, contact numbers — from a plain CSV of
//! `x,y,d` rows (experiments, other codes) or from a tapping run's MCAP packing snapshots
//! (`--snapshot-every K`), pooled per tap across replicas.
//!
//! Every input kind is a [`Snapshot`] source: it yields disks (`&[Disk]`) and the box they sit
//! in; the rest (analysis, per-tap pooling across replicas, reports, files) does not know where
//! they came from.
//!
//! `--json` prints one [`AnalyzeReport`] (its fields document the shape; the summary is a
//! [`StructureSummary`]). `--out DIR` writes `tessellation.svg/.png` (closed cells filled by
//! class, thesis fig. 5.4.1), `shape_factor.svg/.png` (P(ζ)), `free_volume.svg/.png` (P(v))
//! and `distributions.csv`.

use plot::{Chart, Circle, Polygon, Series, TessellationMap};
use runfile::domain::input::InputError;
use runfile::domain::number::Number;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use worker::structure::{
    Container, Disk, Structure, StructureParameters, StructureSummary, analyze_many, csv, summarize,
};

/// What `granular analyze` analyses and where it writes (the CLI's `AnalyzeArgs`, less its
/// output format).
#[derive(Debug, Clone, Default)]
pub struct AnalyzeOptions {
    /// The packing: a CSV of `x,y,d` rows, or a tapping run's MCAP file (its snapshots).
    pub input: PathBuf,
    /// MCAP input: analyse only this parameter point (required when the run has several).
    pub point: Option<u32>,
    /// MCAP input: analyse only this tap.
    pub tap: Option<u64>,
    /// MCAP input: analyse only this replica.
    pub replica: Option<u64>,
    /// Contact cutoffs c (contact when the centre distance is ≤ c·d), each ≥ 1 [default: 1.02, 1.04, 1.06].
    pub cutoff: Option<Vec<Number>>,
    /// The box width W (walls at x = 0 and W, floor at y = 0) [default: no walls].
    pub box_width: Option<Number>,
    /// Relative overlap allowed between disks [default: 1e-6].
    pub overlap_tolerance: Option<Number>,
    /// Write the figures and distributions.csv into this existing directory.
    pub out: Option<PathBuf>,
    /// Overwrite files in `out`.
    pub force: bool,
}

/// Why `granular analyze` failed.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// Bad input (a missing or malformed packing, a bad parameter, an existing output): exit 2.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Writing a figure or the distributions failed.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}

impl AnalyzeError {
    /// Whether this is bad input (exit 2).
    pub fn is_input(&self) -> bool {
        matches!(self, AnalyzeError::Input(_))
    }
}

/// One packing to analyse, from any input kind.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The run's parameter point (None for a single packing).
    pub point: Option<u32>,
    /// Tap index (None for a single packing).
    pub tap: Option<u64>,
    /// Replica index (None for a single packing).
    pub replica: Option<u64>,
    /// The disks.
    pub disks: Vec<Disk>,
    /// The box, when known.
    pub container: Option<Container>,
}

/// Per-tap summary, pooled over the replicas.
#[derive(Debug, Serialize)]
pub struct TapReport {
    /// The parameter point (None for a single packing).
    pub point: Option<u32>,
    /// The point's label (None for a single packing).
    pub label: Option<String>,
    /// Tap (None for a single packing).
    pub tap: Option<u64>,
    /// Replicas pooled.
    pub replicas: usize,
    /// The pooled summary.
    pub summary: StructureSummary,
}

/// One disk's contact numbers.
#[derive(Debug, Serialize)]
pub struct DiskContacts {
    /// Index in the input.
    pub disk: usize,
    /// Contact number at each cutoff, in the order of `parameters.cutoffs`.
    pub contacts: Vec<u32>,
}

/// One analysed snapshot with its per-element data.
#[derive(Debug, Serialize)]
pub struct SnapshotReport {
    /// The parameter point.
    pub point: Option<u32>,
    /// Tap.
    pub tap: Option<u64>,
    /// Replica.
    pub replica: Option<u64>,
    /// Its summary.
    pub summary: StructureSummary,
    /// Closed Voronoi cells.
    pub cells: Vec<worker::structure::VoronoiCell>,
    /// Delaunay triangles and their free volumes.
    pub pores: Vec<worker::structure::DelaunayPore>,
    /// Contact numbers per disk.
    pub disks: Vec<DiskContacts>,
}

/// The `--json` output.
#[derive(Debug, Serialize)]
pub struct AnalyzeReport {
    /// The input file.
    pub input: String,
    /// `csv` or `mcap`.
    pub format: &'static str,
    /// The analysis parameters.
    pub parameters: StructureParameters,
    /// The box, when given.
    pub container: Option<Container>,
    /// Per tap, pooled over replicas.
    pub taps: Vec<TapReport>,
    /// Every snapshot analysed.
    pub snapshots: Vec<SnapshotReport>,
}

/// The input kinds.
enum InputKind {
    Csv,
    Mcap,
}

fn input_kind(path: &Path) -> InputKind {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("mcap") => InputKind::Mcap,
        _ => InputKind::Csv,
    }
}

fn input_err(msg: impl Into<String>) -> AnalyzeError {
    AnalyzeError::Input(InputError(msg.into()))
}

/// Snapshots of a CSV file: one packing.
fn csv_snapshots(path: &Path, container: Option<Container>) -> Result<Vec<Snapshot>, AnalyzeError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| input_err(format!("cannot read {}: {e}", path.display())))?;
    let disks =
        csv::parse_disks(&text).map_err(|e| input_err(format!("{}: {e}", path.display())))?;
    Ok(vec![Snapshot {
        point: None,
        tap: None,
        replica: None,
        disks,
        container,
    }])
}

/// Every packing snapshot a run file holds, with its point index, as disks in the run's box
/// (in file order). Errors name a snapshot record that does not decode.
pub fn run_snapshots(file: &runfile::reader::RunFile) -> Result<Vec<(u32, Snapshot)>, String> {
    let mut all = Vec::new();
    for r in file.records.iter().filter(|r| r.kind == "snapshot") {
        let s: worker::models::tapping::model::Snapshot =
            serde_json::from_value(r.value.clone())
                .map_err(|e| format!("a packing snapshot: {e}"))?;
        let realization = r.value.get("realization").and_then(|v| v.as_u64());
        all.push((
            r.point,
            Snapshot {
                point: Some(r.point),
                tap: Some(s.tap),
                replica: realization,
                disks: s
                    .centres
                    .iter()
                    .map(|c| Disk {
                        x: c[0],
                        y: c[1],
                        d: s.diameter,
                    })
                    .collect(),
                container: Some(Container::tapping_box(s.width)),
            },
        ));
    }
    Ok(all)
}

/// Snapshots of a tapping run: each stored packing as disks in the run's box, filtered by
/// `tap` and `replica`.
fn mcap_snapshots(
    path: &Path,
    point: Option<u32>,
    tap: Option<u64>,
    replica: Option<u64>,
) -> Result<(Vec<Snapshot>, Option<String>), AnalyzeError> {
    let file = runfile::reader::read_run(path)
        .map_err(|e| input_err(format!("{}: {e}", path.display())))?;
    let mut all: Vec<Snapshot> = run_snapshots(&file)
        .map_err(|e| input_err(format!("{}: {e}", path.display())))?
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    // the points with snapshots, and their labels: a run of several is never pooled
    let labels: Vec<(u32, String)> = runfile::config::StoredConfig::read(&file.meta.config)
        .map(|c| {
            c.plan
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, p.label.clone()))
                .collect()
        })
        .unwrap_or_default();
    let mut with_snaps: Vec<u32> = all.iter().filter_map(|s| s.point).collect();
    with_snaps.sort_unstable();
    with_snaps.dedup();
    let name = |p: u32| {
        labels
            .iter()
            .find(|(i, _)| *i == p)
            .map_or(format!("{p}"), |(_, l)| format!("{p} ({l})"))
    };
    let chosen = match point {
        Some(p) if with_snaps.contains(&p) => p,
        Some(p) => {
            return Err(input_err(format!(
                "--point {p}: the run holds snapshots of points {} only",
                with_snaps
                    .iter()
                    .map(|&q| name(q))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        None if with_snaps.len() > 1 => {
            return Err(input_err(format!(
                "{}: the run holds snapshots of {} points ({}); choose one with --point P \
                 (points are never pooled)",
                path.display(),
                with_snaps.len(),
                with_snaps
                    .iter()
                    .map(|&q| name(q))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        None => with_snaps.first().copied().unwrap_or(0),
    };
    all.retain(|s| s.point == Some(chosen));
    let label = labels
        .iter()
        .find(|(i, _)| *i == chosen)
        .map(|(_, l)| l.clone());
    if all.is_empty() {
        return Err(input_err(format!(
            "{}: the run holds no packing snapshots (a tapping run stores them with --snapshot-every K)",
            path.display()
        )));
    }
    let list = |v: Vec<u64>| {
        let mut v = v;
        v.sort_unstable();
        v.dedup();
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(t) = tap
        && !all.iter().any(|s| s.tap == Some(t))
    {
        return Err(input_err(format!(
            "--tap {t}: the run holds snapshots of taps {} only",
            list(all.iter().filter_map(|s| s.tap).collect())
        )));
    }
    if let Some(r) = replica
        && !all.iter().any(|s| s.replica == Some(r))
    {
        return Err(input_err(format!(
            "--replica {r}: the run holds replicas {} only",
            list(all.iter().filter_map(|s| s.replica).collect())
        )));
    }
    all.retain(|s| {
        tap.is_none_or(|t| s.tap == Some(t)) && replica.is_none_or(|r| s.replica == Some(r))
    });
    all.sort_by_key(|s| (s.tap, s.replica));
    Ok((all, label))
}

fn parameters(args: &AnalyzeOptions) -> Result<StructureParameters, AnalyzeError> {
    let mut p = StructureParameters::default();
    if let Some(c) = &args.cutoff {
        if let Some(bad) = c.iter().find(|c| c.value < 1.0) {
            return Err(input_err(format!(
                "--cutoff {} is below 1 (cutoffs are multiples of the diameter, ≥ 1)",
                bad.text
            )));
        }
        p.cutoffs = c.iter().map(|c| c.value).collect();
    }
    if let Some(t) = &args.overlap_tolerance {
        if !(t.value >= 0.0 && t.value < 1.0) {
            return Err(input_err(format!(
                "--overlap-tolerance {} is outside the allowed range [0, 1)",
                t.text
            )));
        }
        p.overlap_tolerance = t.value;
    }
    Ok(p)
}

const OUTPUT_FILES: [&str; 7] = [
    "tessellation.svg",
    "tessellation.png",
    "shape_factor.svg",
    "shape_factor.png",
    "free_volume.svg",
    "free_volume.png",
    "distributions.csv",
];

fn check_out(args: &AnalyzeOptions) -> Result<(), AnalyzeError> {
    let Some(dir) = &args.out else { return Ok(()) };
    runfile::domain::input::check_output_dir(dir)?;
    if !args.force
        && let Some(f) = OUTPUT_FILES
            .iter()
            .map(|f| dir.join(f))
            .find(|f| f.exists())
    {
        return Err(input_err(format!(
            "--out: {} exists (use --force to overwrite)",
            f.display()
        )));
    }
    Ok(())
}

/// `granular analyze`: analyses the packings of `args.input` (and writes the `--out` files);
/// the report is what `--json` prints, its `taps` what the text form shows ([`describe`]).
pub fn analyze(args: &AnalyzeOptions) -> Result<AnalyzeReport, AnalyzeError> {
    let params = parameters(args)?;
    check_out(args)?;
    let container = args
        .box_width
        .as_ref()
        .map(|w| Container::tapping_box(w.value));
    let (format, snapshots, label) = match input_kind(&args.input) {
        InputKind::Csv => {
            if args.tap.is_some() || args.replica.is_some() || args.point.is_some() {
                return Err(input_err(
                    "--point, --tap and --replica select snapshots of an MCAP run; a CSV holds \
                     one packing",
                ));
            }
            ("csv", csv_snapshots(&args.input, container)?, None)
        }
        InputKind::Mcap => {
            let (s, label) = mcap_snapshots(&args.input, args.point, args.tap, args.replica)?;
            ("mcap", s, label)
        }
    };
    if snapshots.is_empty() {
        return Err(input_err(format!(
            "{}: no packing matches --tap/--replica",
            args.input.display()
        )));
    }
    let input: Vec<(Vec<Disk>, Option<Container>)> = snapshots
        .iter()
        .map(|s| (s.disks.clone(), s.container))
        .collect();
    let mut structures: Vec<Structure> = Vec::with_capacity(snapshots.len());
    for (s, r) in snapshots.iter().zip(analyze_many(&input, &params)) {
        let label = match (s.tap, s.replica) {
            (Some(t), Some(r)) => format!(" (tap {t}, replica {r})"),
            _ => String::new(),
        };
        structures.push(r.map_err(|e| input_err(format!("{}{label}: {e}", args.input.display())))?);
    }
    // per tap, pooled over replicas (taps in increasing order; None first)
    let mut taps: Vec<Option<u64>> = snapshots.iter().map(|s| s.tap).collect();
    taps.sort();
    taps.dedup();
    let tap_reports: Vec<TapReport> = taps
        .iter()
        .map(|&tap| {
            let parts: Vec<&Structure> = snapshots
                .iter()
                .zip(&structures)
                .filter(|(s, _)| s.tap == tap)
                .map(|(_, st)| st)
                .collect();
            TapReport {
                point: snapshots.first().and_then(|s| s.point),
                label: label.clone(),
                tap,
                replicas: parts.len(),
                summary: summarize(&parts, &params),
            }
        })
        .collect();
    if let Some(dir) = &args.out {
        write_files(dir, &snapshots[0], &structures[0], &tap_reports[0].summary)?;
    }
    Ok(AnalyzeReport {
        input: args.input.display().to_string(),
        format,
        parameters: params.clone(),
        container,
        taps: tap_reports,
        snapshots: snapshots
            .iter()
            .zip(structures)
            .map(|(snap, st)| SnapshotReport {
                point: snap.point,
                tap: snap.tap,
                replica: snap.replica,
                disks: (0..snap.disks.len())
                    .map(|i| DiskContacts {
                        disk: i,
                        contacts: st.contact_numbers.iter().map(|c| c[i]).collect(),
                    })
                    .collect(),
                summary: st.summary,
                cells: st.cells,
                pores: st.pores,
            })
            .collect(),
    })
}

/// The text report of one (pooled) summary.
pub fn describe(t: &TapReport) -> String {
    let s = &t.summary;
    let mut o = String::new();
    if let Some(tap) = t.tap {
        let point = match (t.point, &t.label) {
            (Some(p), Some(l)) => format!("point {p} ({l}), "),
            (Some(p), None) => format!("point {p}, "),
            _ => String::new(),
        };
        let _ = writeln!(o, "{point}tap {tap} ({} replicas)", t.replicas);
    }
    let _ = writeln!(o, "disks                 {}", s.disks);
    let _ = writeln!(
        o,
        "closed Voronoi cells  {}  (area {:.6e}, packing fraction {:.6})",
        s.closed_cells, s.closed_cell_area, s.packing_fraction
    );
    let _ = writeln!(o, "mean shape factor ζ   {:.6}", s.shape_factor_mean);
    let _ = writeln!(o, "class  ζ range         colour    cells   fraction");
    for c in &s.shape_classes {
        let hi = c.upper.map_or("∞".to_string(), |u| format!("{u:.3}"));
        let _ = writeln!(
            o,
            "{:<6} [{:.3}, {:>5})  {:<8} {:>6}   {:.4}",
            format!("{:?}", c.class),
            c.lower,
            hi,
            c.colour,
            c.count,
            c.fraction
        );
    }
    let _ = writeln!(
        o,
        "Delaunay triangles    {}  (area {:.6e}), mean free volume {:.6} disk areas",
        s.triangles, s.triangulated_area, s.free_volume_mean
    );
    match &s.free_volume_tail {
        Some(f) => {
            let _ = writeln!(
                o,
                "P(v) tail v ≥ {}: v0 = {:.5} ± {:.5}  ({} triangles, maximum likelihood)",
                f.from, f.v0, f.v0_error, f.samples
            );
        }
        None => {
            let _ = writeln!(o, "P(v) tail: fewer than 2 triangles in it, no fit");
        }
    }
    let _ = writeln!(
        o,
        "cutoff   <N_c>     N_c^(0)  N_c^(1)  N_c^(2)  N_c^(3)  N_c^(4)  N_c^(5)  N_c^(6)  >6"
    );
    for c in &s.contacts {
        let _ = write!(o, "{:<6}   {:.4}", format!("{}d", c.cutoff), c.mean);
        for f in c.fractions {
            let _ = write!(o, "   {f:.4}");
        }
        let _ = writeln!(o, "   {:.4}", c.above_six);
    }
    o
}

fn write_files(
    dir: &Path,
    snap: &Snapshot,
    st: &Structure,
    summary: &StructureSummary,
) -> Result<(), plot::PlotError> {
    let mut csv_text = String::from("quantity,bin_lower,bin_upper,density\n");
    for (name, d) in [
        ("shape_factor", &summary.shape_factor_distribution),
        ("free_volume", &summary.free_volume_distribution),
    ] {
        for (k, p) in d.density.iter().enumerate() {
            let lo = d.lower + k as f64 * d.bin_width;
            let _ = writeln!(csv_text, "{name},{lo:?},{:?},{p:?}", lo + d.bin_width);
        }
    }
    let csv_path = dir.join("distributions.csv");
    std::fs::write(&csv_path, csv_text).map_err(|source| plot::PlotError::Io {
        path: csv_path.clone(),
        source,
    })?;
    tessellation_map(&snap.disks, snap.container, st).write_both(dir.join("tessellation"))?;
    let chart = |title: &str, x: &str, d: &worker::structure::Distribution| {
        let pts: Vec<(f64, f64)> = d
            .centres()
            .into_iter()
            .zip(d.density.iter().copied())
            .collect();
        Chart::new(title, x, "density").with_series(Series::line("P", pts))
    };
    chart(
        "Voronoi shape factor",
        "\u{03b6}",
        &summary.shape_factor_distribution,
    )
    .write_both(dir.join("shape_factor"))?;
    chart(
        "Delaunay free volume",
        "v (disk areas)",
        &summary.free_volume_distribution,
    )
    .write_both(dir.join("free_volume"))?;
    Ok(())
}

/// Figure 5.4.1: closed cells filled by class, all disks outlined, the box included.
pub fn tessellation_map(
    disks: &[Disk],
    container: Option<Container>,
    st: &Structure,
) -> TessellationMap {
    let polygons = st
        .cells
        .iter()
        .map(|cell| {
            let [r, g, b] = cell.class.colour();
            Polygon {
                vertices: cell.vertices.clone(),
                fill: plot::Color::rgb(r, g, b),
            }
        })
        .collect();
    let circles = disks
        .iter()
        .map(|d| Circle {
            centre: [d.x, d.y],
            radius: 0.5 * d.d,
        })
        .collect();
    let map = TessellationMap::new(polygons, circles);
    match container {
        Some(c) => {
            let top = disks.iter().map(|d| d.y + d.d).fold(c.floor, f64::max);
            map.with_frame([c.left, c.floor, c.right, top])
        }
        None => map,
    }
}
