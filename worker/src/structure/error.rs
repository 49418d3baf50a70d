//! The errors of the structure analysis: bad parameters and packings it cannot analyse.

/// Why a packing cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StructureError {
    /// Fewer than three disks.
    #[error("a packing needs at least 3 disks, got {0}")]
    TooFewDisks(usize),
    /// A coordinate or diameter is NaN or infinite, or a diameter is not positive.
    #[error(
        "disk {index}: {field} = {value} (coordinates must be finite, diameters finite and > 0)"
    )]
    InvalidDisk {
        /// Index of the disk.
        index: usize,
        /// `x`, `y` or `d`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A length is beyond the range the triangulation computes with (its predicates square
    /// and multiply coordinates): the packing must be rescaled.
    #[error(
        "disk {index}: {field} = {value:e} is outside the range of lengths the triangulation \
         handles (|x|, |y|, d ≤ {max:e}, d ≥ {min:e}); rescale the packing (multiply every x, y \
         and d by one factor)"
    )]
    OutOfScale {
        /// Index of the disk.
        index: usize,
        /// `x`, `y` or `d`.
        field: &'static str,
        /// The value.
        value: f64,
        /// The largest length allowed ([`super::MAX_LENGTH`]).
        max: f64,
        /// The smallest diameter allowed ([`super::MIN_DIAMETER`]).
        min: f64,
    },
    /// Two disks overlap beyond the tolerance.
    #[error(
        "disks {i} and {j} overlap: centre distance {ratio:.9} of the touching distance \
         (allowed down to {min_ratio}; see the overlap tolerance)"
    )]
    Overlap {
        /// First disk.
        i: usize,
        /// Second disk.
        j: usize,
        /// Centre distance over (dᵢ + dⱼ)/2.
        ratio: f64,
        /// 1 − tolerance.
        min_ratio: f64,
    },
    /// A disk pokes through a wall or the floor beyond the tolerance.
    #[error("disk {index} at ({x}, {y}) with d = {d} crosses the container's {side}")]
    OutsideContainer {
        /// Index of the disk.
        index: usize,
        /// Centre x.
        x: f64,
        /// Centre y.
        y: f64,
        /// Diameter.
        d: f64,
        /// `left wall`, `right wall` or `floor`.
        side: &'static str,
    },
    /// All centres are on one line: no triangle.
    #[error("all disk centres are collinear: there is no Delaunay triangle")]
    Collinear,
    /// The triangulation library refused the points.
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    /// A parameter is out of range.
    #[error("parameter {name} = {value} is out of range ({allowed})")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A malformed CSV row.
    #[error("line {line}: {reason}: {text:?}")]
    Csv {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
        /// The line.
        text: String,
    },
}
