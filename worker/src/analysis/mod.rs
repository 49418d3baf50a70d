//! The analyses of a model's ensemble curves that the thesis draws its conclusions from, as
//! functions of typed inputs (no run file, no figure): the report draws them, and any program
//! (or the Python package, through `granular`) can call them.
//!
//! - [`rsa`]: chapter 9 — equilibrium coverages, crossings of θ(t) curves, the power law
//!   t_θ ∝ P_des^−γ, P_min(θ) and its exponential fit (docs/rsa.md#analyses).

pub mod rsa;
