//! A disk of a packing: centre and diameter, the input of every structure analysis.

use serde::Serialize;

/// One disk: centre and diameter (any length unit; the tapping model uses L = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Disk {
    /// Centre, x.
    pub x: f64,
    /// Centre, y (height above the floor in the tapping box).
    pub y: f64,
    /// Diameter (> 0).
    pub d: f64,
}
