//! Domain types every layer uses: checked numbers, a shard, a fixed fit parameter, bad input
//! and the checks of output paths. They know nothing of the command line.

pub mod fixed;
pub mod input;
pub mod number;
pub mod shard;
pub mod target;
