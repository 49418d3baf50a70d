//! The contract between the `granular` coordinator and its `granular-worker` processes.
//!
//! Everything both sides must agree on lives here and nothing else: the framing of a run's plan
//! (its parameter points; the model parameters are the science crate's), work units, log-spaced time bins, seed derivation, the checkpoint
//! envelope, the fixed-size iceoryx2 payload types, service names and the protocol version.
#![deny(missing_docs)]

pub mod bins;
pub mod checkpoint;
pub mod digest;
pub mod model;
pub mod seed;
pub mod wire;

pub use bins::LogBins;
pub use checkpoint::Checkpoint;
pub use model::{Plan, PointSpec};

/// Version of the coordinator–worker protocol; a worker whose hello carries another version is
/// refused. 2: checkpoints (a `CHECKPOINT` batch kind, the checkpoint fetch request, and the
/// checkpoint length of a lease). 3: the RSA parameters carry their convention (the plan's
/// postcard encoding gained a field).
pub const PROTOCOL_VERSION: u32 = 3;

/// Exit code of a worker whose model failed on its parameters or state (a deterministic
/// failure: a fresh worker would fail the same way, so the coordinator stops the run instead of
/// replacing it).
pub const EXIT_MODEL_FAILED: u8 = 4;

/// Version of this program (all crates share it).
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");
