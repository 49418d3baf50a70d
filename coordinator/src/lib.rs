//! Orchestration of `granular` runs, as a library: the CLI's types, the plan, the transports,
//! the ledger and exact accumulators, the MCAP log, reports and fits.
#![deny(missing_docs)]

pub mod cli;
pub mod mcaplog;
pub mod plot;
