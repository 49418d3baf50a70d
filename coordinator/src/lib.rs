//! Orchestration of `granular` runs, as a library, in layers whose imports point down only:
//!
//! 1. [`cli`] — the command line: clap types, flags and config files resolved into the
//!    operations' options, the one module that prints, and the exit codes;
//! 2. [`ops`] — the operations, one per subcommand (run, resume, merge, inspect, replay, fit,
//!    analyze, report): typed options in, typed errors out;
//! 3. [`runtime`] — plan, ledger, transport, accumulators, the run loop;
//!
//! and below them the crates `runfile` (the MCAP run file: records and their schemas, writer,
//! reader; and its `domain` types: checked numbers, shards, fixed fit parameters, input errors,
//! the exact accumulators), `worker` and `proto`. `coordinator/tests/layers.rs` fails when a
//! module imports from a layer above its own or modules import each other in a cycle.
#![deny(missing_docs)]

pub mod cli;
pub mod ops;
pub mod runtime;

/// The run file crate, re-exported for the programs that use the coordinator as a library.
pub use runfile;
/// The run file crate's domain types, re-exported.
pub use runfile::domain;
