//! The contract between the `granular` coordinator and its `granular-worker` processes.
//!
//! Everything both sides must agree on lives here and nothing else: the framing of a run's plan
//! (its parameter points; the model parameters are the science crate's), work units, log-spaced time bins, seed derivation, the fixed-size iceoryx2
//! payload types, service names and the protocol version.
#![deny(missing_docs)]

pub mod bins;
pub mod digest;
pub mod model;
pub mod seed;
pub mod wire;

pub use bins::LogBins;
pub use model::{Plan, PointSpec};

/// Version of the coordinator–worker protocol; a worker whose hello carries another version is
/// refused.
pub const PROTOCOL_VERSION: u32 = 1;

/// Version of this program (all crates share it).
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");
