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
    #[error("i/o error on {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The MCAP library refused to write or could not read a record (an I/O error shows its
    /// own cause, e.g. "No space left on device").
    #[error("mcap error on {}: {}", path.display(), cause(source))]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// A record inside the file does not read although the file ends as a complete MCAP file
    /// does: bytes inside it changed (a file cut short is read up to the cut instead).
    #[error(
        "{} is damaged: {what} (the file ends as a complete run file does, so it was not cut \
         short: bytes inside it changed). It cannot be read or resumed; run it again, or \
         restore it from a copy",
        path.display()
    )]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What does not read (the MCAP library's message).
        what: String,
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

/// The message of an MCAP error, with the cause of an I/O error in place of the library's
/// "I/O error from writing, or reading a compression stream" — and in place of its "Record
/// parse failed", which is what it says when a record's encoder (binrw, writing as well as
/// reading) meets the I/O error, e.g. a full disk in the middle of a record.
fn cause(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => io.to_string(),
        mcap::McapError::Parse(inner) => inner.to_string(),
        e => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_disk_met_inside_a_record_says_so() {
        let full = || std::io::Error::from_raw_os_error(28); // ENOSPC
        for source in [
            mcap::McapError::Io(full()),
            mcap::McapError::Parse(full().into()),
        ] {
            let e = McapLogError::Mcap {
                path: PathBuf::from("run.mcap"),
                source,
            };
            let text = e.to_string();
            assert!(
                text.contains("No space left on device") && !text.contains("parse failed"),
                "{text}"
            );
        }
    }
}
