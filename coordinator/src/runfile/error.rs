//! Errors of reading and writing run files.

use std::{
    io::{self},
    path::PathBuf,
};

/// Errors of the run log.
#[derive(Debug, thiserror::Error)]
pub enum McapLogError {
    /// The file to create exists already (remove it first to overwrite).
    #[error("run file {0} already exists")]
    Exists(PathBuf),
    /// Opening, reading or writing the file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The MCAP library refused to write or could not read a record.
    #[error("mcap error on {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// A value could not be encoded as JSON.
    #[error("json encoding: {0}")]
    Encode(#[from] serde_json::Error),
    /// An argument breaks the layout (e.g. digests not one per realization).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The file has no `run` metadata record: it is not a granular run file.
    #[error("{0} is not a granular run file (no `run` metadata record)")]
    NotARun(PathBuf),
    /// A record was read whole but does not have the layout's form.
    #[error("malformed run file {path}: {what}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}
