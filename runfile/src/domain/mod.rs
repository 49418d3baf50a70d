//! Domain types every layer uses: checked numbers, a shard, a fixed fit parameter, bad input
//! and the checks of output paths, and the exact accumulators of binned samples
//! ([`accumulate::BinSums`], which the runtime fills and the run file stores). They know
//! nothing of the command line.

pub mod accumulate;
pub mod curve;
pub mod fixed;
pub mod input;
pub mod number;
pub mod shard;
pub mod target;
