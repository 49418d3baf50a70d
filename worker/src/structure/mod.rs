//! Structure analysis of a disk packing (thesis ch. 5): Voronoi cells and their shape factor,
//! Delaunay free volumes, contacts. Input is the disks (centres and diameters) and, when known,
//! the container; [`analyze`] returns per-element data and a [`StructureSummary`], and
//! [`summarize`] pools several snapshots (the replicas of one tap) into one summary.
//!
//! - [`voronoi`]: closed cells (how hull, free-surface and wall cells are excluded), area,
//!   perimeter, ζ = C²/(4πS), classes G1–G8;
//! - [`pores`]: the exact free area of each Delaunay triangle, the exponential-tail fit;
//! - [`contacts`]: contact numbers at cutoffs d_c = c·d (the project's only contact counter);
//! - [`csv`]: packings as `x,y,d` text, from experiments or other codes.

pub mod contacts;
pub mod csv;
pub mod delaunay;
mod disk;
mod error;
pub mod grid;
pub mod pores;
pub mod voronoi;

pub use disk::Disk;
pub use error::StructureError;
use rayon::prelude::*;
use serde::Serialize;
pub use voronoi::{ShapeClass, VoronoiCell};

/// The box holding the packing: side walls and floor (open top). Disks must lie inside it
/// (within the overlap tolerance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Container {
    /// Left wall, x.
    pub left: f64,
    /// Right wall, x (> left).
    pub right: f64,
    /// Floor, y.
    pub floor: f64,
}

impl Container {
    /// The tapping model's box: walls at x = 0 and x = `width`, floor at y = 0.
    pub fn tapping_box(width: f64) -> Container {
        Container {
            left: 0.0,
            right: width,
            floor: 0.0,
        }
    }
}

/// Parameters of the analysis. `Default` is the thesis's choice where it made one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureParameters {
    /// Contact cutoffs c, as multiples of the touching distance (d for equal disks): disks
    /// whose centres are at most c·d apart are in contact. Default [1.02, 1.04, 1.06] (thesis
    /// fig. 5.1.1; 1.04 is the thesis's choice for everything else). Each finite, ≥ 1.
    pub cutoffs: Vec<f64>,
    /// Overlap tolerance, relative: a pair closer than (1 − tolerance)·d is refused as
    /// overlapping. Default 1e-6 (rounding of simulation output); positions measured in an
    /// experiment need a larger value (e.g. 0.05). In [0, 1).
    pub overlap_tolerance: f64,
    /// Free-surface threshold, in mean diameters: a Delaunay triangle connected to the outside
    /// through triangles all with circumradius above this is free surface, and cells touching
    /// it are not closed (see [`voronoi`]). Default 1.0 (a void wide enough to hold a disk).
    pub surface_circumradius: f64,
    /// Bin width of P(ζ); bins start at ζ = 1. Default 0.005 (finer than the narrowest class,
    /// G3–G5, 0.005 wide, whose edges it matches).
    pub shape_factor_bin: f64,
    /// Bin width of P(v) (v the free volume over the disk area); bins start at v = 0. Default
    /// 0.005 (resolves the peaks at √3/π − 1/2 ≈ 0.051 and 2/π − 1/2 ≈ 0.137).
    pub free_volume_bin: f64,
    /// Lower end of the exponential tail fit of P(v). Default 0.2 (above both peaks).
    pub tail_from: f64,
}

impl Default for StructureParameters {
    fn default() -> Self {
        StructureParameters {
            cutoffs: vec![1.02, 1.04, 1.06],
            overlap_tolerance: 1e-6,
            surface_circumradius: 1.0,
            shape_factor_bin: 0.005,
            free_volume_bin: 0.005,
            tail_from: 0.2,
        }
    }
}

/// One Delaunay triangle and its free volume.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DelaunayPore {
    /// Its three disks, counterclockwise.
    pub disks: [u32; 3],
    /// Triangle area (length²).
    pub area: f64,
    /// Area of the triangle covered by disks (length²): its three corner disks and any other
    /// disk reaching into it.
    pub covered: f64,
    /// Free volume (area − covered) over the mean disk area π⟨d²⟩/4.
    pub free_volume: f64,
}

/// A probability density on equal bins, normalised to unit area: Σ density·bin_width = 1
/// (1 − overflow/samples when some values lie beyond the last possible bin).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Distribution {
    /// Left edge of the first bin.
    pub lower: f64,
    /// Bin width.
    pub bin_width: f64,
    /// Density per bin (bins reach the largest value, up to [`Distribution::MAX_BINS`]).
    pub density: Vec<f64>,
    /// Values counted.
    pub samples: usize,
    /// Values beyond `MAX_BINS` bins (e.g. a huge triangle of a sparse input's hull): counted
    /// in `samples`, in no bin.
    pub overflow: usize,
}

impl Distribution {
    /// The largest number of bins (so one outlier cannot make the histogram huge).
    pub const MAX_BINS: usize = 10_000;

    /// The histogram of `values` on bins [lower + kw, lower + (k+1)w); values below `lower`
    /// (rounding) go into the first bin.
    pub fn of(values: &[f64], lower: f64, bin_width: f64) -> Distribution {
        let max = values.iter().copied().fold(lower, f64::max);
        let bins = ((((max - lower) / bin_width).floor() + 1.0).min(Self::MAX_BINS as f64)
            as usize)
            .max(1);
        let mut counts = vec![0u64; bins];
        let mut overflow = 0;
        for &v in values {
            let k = ((v - lower) / bin_width).floor().max(0.0);
            if k >= bins as f64 {
                overflow += 1;
            } else {
                counts[k as usize] += 1;
            }
        }
        let n = values.len();
        let norm = if n == 0 {
            0.0
        } else {
            1.0 / (n as f64 * bin_width)
        };
        Distribution {
            lower,
            bin_width,
            density: counts.iter().map(|&c| c as f64 * norm).collect(),
            samples: n,
            overflow,
        }
    }

    /// Bin centres.
    pub fn centres(&self) -> Vec<f64> {
        (0..self.density.len())
            .map(|k| self.lower + (k as f64 + 0.5) * self.bin_width)
            .collect()
    }
}

/// Share of one shape class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassShare {
    /// The class.
    pub class: ShapeClass,
    /// Its ζ range [lower, upper) (upper `null` for G8).
    pub lower: f64,
    /// Upper end (None = ∞).
    pub upper: Option<f64>,
    /// Its colour in figure 5.4.1.
    pub colour: &'static str,
    /// Closed cells in it.
    pub count: usize,
    /// Fraction of the closed cells.
    pub fraction: f64,
}

/// Contact statistics at one cutoff.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactSummary {
    /// Cutoff c (contact when the centre distance ≤ c·d).
    pub cutoff: f64,
    /// Mean coordination number ⟨N_c⟩ over all disks.
    pub mean: f64,
    /// N_c^(p): fraction of disks with exactly p contacts, p = 0..=6.
    pub fractions: [f64; 7],
    /// Fraction with more than 6 (possible only for unequal disks).
    pub above_six: f64,
}

/// The summary of one packing or of several pooled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureSummary {
    /// Packings pooled.
    pub snapshots: usize,
    /// Disks.
    pub disks: usize,
    /// Closed Voronoi cells.
    pub closed_cells: usize,
    /// Total area of the closed cells.
    pub closed_cell_area: f64,
    /// Disk area of the closed cells' disks over the closed cells' area: a bulk packing
    /// fraction, free of wall and free-surface effects.
    pub packing_fraction: f64,
    /// Mean ζ over closed cells.
    pub shape_factor_mean: f64,
    /// Cells per class G1–G8.
    pub shape_classes: Vec<ClassShare>,
    /// P(ζ), unit area.
    pub shape_factor_distribution: Distribution,
    /// Delaunay triangles.
    pub triangles: usize,
    /// Total triangle area (the convex hull's area).
    pub triangulated_area: f64,
    /// Mean free volume per triangle (in disk areas).
    pub free_volume_mean: f64,
    /// P(v), unit area.
    pub free_volume_distribution: Distribution,
    /// Exponential tail fit of P(v) (None when fewer than two values are in the tail).
    pub free_volume_tail: Option<pores::ExponentialTail>,
    /// Contacts per cutoff.
    pub contacts: Vec<ContactSummary>,
}

/// Everything measured on one packing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Structure {
    /// The summary.
    pub summary: StructureSummary,
    /// Closed Voronoi cells, by disk index.
    pub cells: Vec<VoronoiCell>,
    /// Delaunay triangles with their free volumes.
    pub pores: Vec<DelaunayPore>,
    /// Contact number of each disk, per cutoff: `contact_numbers[k][i]`.
    pub contact_numbers: Vec<Vec<u32>>,
    /// Σ disk area over the closed cells' disks (for pooling).
    pub closed_disk_area: f64,
}

fn check_parameters(p: &StructureParameters) -> Result<(), StructureError> {
    let bad = |name, value, allowed| {
        Err(StructureError::Parameter {
            name,
            value,
            allowed,
        })
    };
    for &c in &p.cutoffs {
        if !(c.is_finite() && c >= 1.0) {
            return bad("cutoff", c, "finite, ≥ 1 (multiples of the diameter)");
        }
    }
    if !(p.overlap_tolerance >= 0.0 && p.overlap_tolerance < 1.0) {
        return bad("overlap tolerance", p.overlap_tolerance, "[0, 1)");
    }
    for (name, v) in [
        ("surface circumradius", p.surface_circumradius),
        ("shape factor bin", p.shape_factor_bin),
        ("free volume bin", p.free_volume_bin),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(name, v, "finite, > 0");
        }
    }
    if !(p.tail_from.is_finite() && p.tail_from >= 0.0) {
        return bad("tail from", p.tail_from, "finite, ≥ 0");
    }
    Ok(())
}

/// The largest |coordinate| or diameter the triangulation handles (spade's bound on
/// coordinates, 2^201 ≈ 3.2e60, rounded down).
pub const MAX_LENGTH: f64 = 1e60;
/// The smallest diameter the triangulation handles: spade flushes coordinates below 2^−142
/// ≈ 1.8e-43 to zero, so disks must be a few orders of magnitude larger.
pub const MIN_DIAMETER: f64 = 1e-40;

/// Checks the disks: count, finite values, container, overlaps. Returns the near pairs up to
/// the largest cutoff (reused for the contacts).
fn check_disks(
    disks: &[Disk],
    container: Option<&Container>,
    p: &StructureParameters,
) -> Result<Vec<contacts::NearPair>, StructureError> {
    for (index, d) in disks.iter().enumerate() {
        for (field, value) in [("x", d.x), ("y", d.y), ("d", d.d)] {
            if !value.is_finite() || (field == "d" && !(value > 0.0)) {
                return Err(StructureError::InvalidDisk {
                    index,
                    field,
                    value,
                });
            }
            if value.abs() > MAX_LENGTH || (field == "d" && value < MIN_DIAMETER) {
                return Err(StructureError::OutOfScale {
                    index,
                    field,
                    value,
                    max: MAX_LENGTH,
                    min: MIN_DIAMETER,
                });
            }
        }
    }
    if disks.len() < 3 {
        return Err(StructureError::TooFewDisks(disks.len()));
    }
    if let Some(c) = container {
        let tol = p.overlap_tolerance;
        for (index, d) in disks.iter().enumerate() {
            let r = 0.5 * d.d * (1.0 - tol);
            let side = if d.x - r < c.left {
                Some("left wall")
            } else if d.x + r > c.right {
                Some("right wall")
            } else if d.y - r < c.floor {
                Some("floor")
            } else {
                None
            };
            if let Some(side) = side {
                return Err(StructureError::OutsideContainer {
                    index,
                    x: d.x,
                    y: d.y,
                    d: d.d,
                    side,
                });
            }
        }
    }
    let reach = p.cutoffs.iter().copied().fold(1.0, f64::max);
    let pairs = contacts::near_pairs(disks, reach);
    let min_ratio = 1.0 - p.overlap_tolerance;
    if let Some(q) = pairs.iter().find(|q| q.gap_ratio < min_ratio) {
        return Err(StructureError::Overlap {
            i: q.i as usize,
            j: q.j as usize,
            ratio: q.gap_ratio,
            min_ratio,
        });
    }
    Ok(pairs)
}

/// Analyses one packing. `container` (walls and floor), when known, is checked to hold every
/// disk; which cells are closed does not depend on it (see [`voronoi`]).
pub fn analyze(
    disks: &[Disk],
    container: Option<&Container>,
    params: &StructureParameters,
) -> Result<Structure, StructureError> {
    check_parameters(params)?;
    if let Some(c) = container
        && !(c.left.is_finite() && c.right.is_finite() && c.floor.is_finite() && c.right > c.left)
    {
        return Err(StructureError::Parameter {
            name: "container width",
            value: c.right - c.left,
            allowed: "finite walls, right > left",
        });
    }
    let pairs = check_disks(disks, container, params)?;
    let contact_numbers: Vec<Vec<u32>> = params
        .cutoffs
        .iter()
        .map(|&c| contacts::contact_numbers(disks.len(), &pairs, c))
        .collect();
    let tri = delaunay::triangulate(disks)?;
    let cells = voronoi::closed_cells(disks, &tri, params.surface_circumradius);
    let mean_disk_area = std::f64::consts::FRAC_PI_4 * disks.iter().map(|d| d.d * d.d).sum::<f64>()
        / disks.len() as f64;
    let r_max = 0.5 * disks.iter().map(|d| d.d).fold(0.0, f64::max);
    let grid = grid::CellGrid::new(disks, 2.0 * r_max);
    let circle = |i: u32| pores::Circle {
        c: [disks[i as usize].x, disks[i as usize].y],
        r: 0.5 * disks[i as usize].d,
    };
    let mut circles = Vec::with_capacity(8);
    let pores: Vec<DelaunayPore> = tri
        .triangles
        .iter()
        .map(|&t| {
            let p = t.map(|i| [disks[i as usize].x, disks[i as usize].y]);
            // the corner disks, and any other disk reaching into the triangle
            circles.clear();
            circles.extend(t.map(circle));
            let lo = [0, 1].map(|k| p.iter().map(|q| q[k]).fold(f64::INFINITY, f64::min) - r_max);
            let hi =
                [0, 1].map(|k| p.iter().map(|q| q[k]).fold(f64::NEG_INFINITY, f64::max) + r_max);
            grid.in_box(lo, hi, |j| {
                let c = circle(j);
                if !t.contains(&j) && pores::distance_to_triangle(c.c, &p) < c.r {
                    circles.push(c);
                }
            });
            let area = pores::polygon_area(&p);
            // rounding can put a sliver's covered area a few ulps outside [0, area]
            let covered = pores::covered_area(&p, &circles).clamp(0.0, area.max(0.0));
            DelaunayPore {
                disks: t,
                area,
                covered,
                free_volume: (area - covered) / mean_disk_area,
            }
        })
        .collect();
    let closed_disk_area = cells
        .iter()
        .map(|c| std::f64::consts::FRAC_PI_4 * disks[c.disk].d.powi(2))
        .sum();
    let mut s = Structure {
        summary: empty_summary(params),
        cells,
        pores,
        contact_numbers,
        closed_disk_area,
    };
    s.summary = summarize(&[&s], params);
    Ok(s)
}

/// Analyses many packings in parallel (rayon), each with its own container; results in input
/// order.
pub fn analyze_many(
    snapshots: &[(Vec<Disk>, Option<Container>)],
    params: &StructureParameters,
) -> Vec<Result<Structure, StructureError>> {
    snapshots
        .par_iter()
        .map(|(disks, container)| analyze(disks, container.as_ref(), params))
        .collect()
}

fn empty_summary(params: &StructureParameters) -> StructureSummary {
    summarize(&[], params)
}

/// Pools several analysed packings (e.g. the replicas at one tap) into one summary: counts and
/// areas are summed, distributions and the tail fit use every cell and triangle of all of
/// them, ⟨N_c⟩ and N_c^(p) are over all their disks.
pub fn summarize(parts: &[&Structure], params: &StructureParameters) -> StructureSummary {
    let zeta: Vec<f64> = parts
        .iter()
        .flat_map(|s| s.cells.iter().map(|c| c.shape_factor))
        .collect();
    let v: Vec<f64> = parts
        .iter()
        .flat_map(|s| s.pores.iter().map(|p| p.free_volume))
        .collect();
    let closed_cells = zeta.len();
    let closed_cell_area: f64 = parts
        .iter()
        .flat_map(|s| s.cells.iter().map(|c| c.area))
        .sum();
    let closed_disk_area: f64 = parts.iter().map(|s| s.closed_disk_area).sum();
    let mut class_counts = [0usize; 8];
    for s in parts {
        for c in &s.cells {
            class_counts[c.class.index()] += 1;
        }
    }
    let frac = |k: usize, n: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let shape_classes = ShapeClass::ALL
        .iter()
        .map(|&class| {
            let (lo, hi) = class.range();
            ClassShare {
                class,
                lower: lo,
                upper: hi.is_finite().then_some(hi),
                colour: class.colour_name(),
                count: class_counts[class.index()],
                fraction: frac(class_counts[class.index()], closed_cells),
            }
        })
        .collect();
    let disks: usize = parts
        .iter()
        .map(|s| s.contact_numbers.first().map_or(0, Vec::len))
        .sum();
    let contacts = params
        .cutoffs
        .iter()
        .enumerate()
        .map(|(k, &cutoff)| {
            let mut hist = [0usize; 8];
            let mut total = 0u64;
            for s in parts {
                for &n in &s.contact_numbers[k] {
                    hist[(n as usize).min(7)] += 1;
                    total += u64::from(n);
                }
            }
            let mut fractions = [0.0; 7];
            for p in 0..7 {
                fractions[p] = frac(hist[p], disks);
            }
            ContactSummary {
                cutoff,
                mean: if disks == 0 {
                    0.0
                } else {
                    total as f64 / disks as f64
                },
                fractions,
                above_six: frac(hist[7], disks),
            }
        })
        .collect();
    let mean = |x: &[f64]| {
        if x.is_empty() {
            f64::NAN
        } else {
            x.iter().sum::<f64>() / x.len() as f64
        }
    };
    StructureSummary {
        snapshots: parts.len(),
        disks,
        closed_cells,
        closed_cell_area,
        packing_fraction: closed_disk_area / closed_cell_area,
        shape_factor_mean: mean(&zeta),
        shape_classes,
        shape_factor_distribution: Distribution::of(&zeta, 1.0, params.shape_factor_bin),
        triangles: v.len(),
        triangulated_area: parts
            .iter()
            .flat_map(|s| s.pores.iter().map(|p| p.area))
            .sum(),
        free_volume_mean: mean(&v),
        free_volume_distribution: Distribution::of(&v, 0.0, params.free_volume_bin),
        free_volume_tail: pores::exponential_tail(v.iter().copied(), params.tail_from),
        contacts,
    }
}
