//! The operations, one per subcommand: typed options in, typed errors out, nothing printed
//! (the CLI prints what they return).
//!
//! - [`run`]: `granular run` — a run end to end, its file and terminal summary;
//! - [`resume`]: `granular resume` — continues a killed run;
//! - [`merge`]: `granular merge` — shard files into the whole run, bit for bit;
//! - [`inspect`]: `granular inspect` — what a run file holds;
//! - [`replay`]: `granular replay` — one realization re-run from its seed;
//! - [`fit`]: `granular fit` — relaxation laws fitted to a run's ensembles;
//! - [`ml`]: `granular ml` — the Mittag-Leffler function at given points;
//! - [`analyze`]: `granular analyze` — structure of disk packings;
//! - [`report`]: `granular report` — the thesis's figures and tables of a run;
//! - [`watch`]: `granular watch` — a run followed while it is written;
//! - [`execution`]: what `run`, `resume` and `merge` share: settings, services, the drive of
//!   the run loop into the file, the results written at its end;
//! - [`ensemble_table`]: the ensemble table that `run` and `inspect` print;
//! - [`error`]: [`error::OpError`], the error of run, resume, inspect and replay.

pub mod analyze;
pub mod ensemble_table;
pub mod error;
pub mod execution;
pub mod fit;
pub mod inspect;
pub mod merge;
pub mod ml;
pub mod replay;
pub mod report;
pub mod resume;
pub mod run;
pub mod watch;

/// The source revision of this build (`git describe --always --dirty` at build time, from
/// `coordinator/build.rs`), which `run` and `merge` store in a file's `run` metadata
/// (`runfile::records::RunMeta::source_revision`).
pub const SOURCE_REVISION: &str = env!("GRANULAR_REVISION");
