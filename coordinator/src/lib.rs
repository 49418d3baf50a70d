//! Orchestration of `granular` runs, as a library: the CLI's types, the plan, the transports,
//! the ledger and exact accumulators, the MCAP log, reports and fits.
//!
//! Library functions return values and typed errors (`thiserror` enums; [`error::AppError`]'s
//! exit code follows from its type) and print nothing; [`app`] is the CLI layer, the one
//! module that prints results and errors.
#![deny(missing_docs)]

pub mod accumulate;
pub mod analyze;
pub mod app;
pub mod cli;
pub mod error;
pub mod figures;
pub mod fitcmd;
pub mod ledger;
pub mod mcaplog;
pub mod merge;
pub mod models;
pub mod output;
pub mod report;
pub mod run;
pub mod settings;
pub mod transport;
