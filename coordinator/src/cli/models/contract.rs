//! What a model's settings provide (docs/architecture.md): the [`ModelSettings`] trait its
//! flags and config table implement, and the values and checks they share. Each model's
//! settings module uses this contract; `models/mod.rs` registers them and is used by none.

use runfile::domain::input::{InputError, err};
use runfile::domain::number::{Number, finite_number};
use serde::Deserialize;
use worker::models::PointSpec;

/// One model's settings: its flags (clap), its config-file table, and how they become points.
pub trait ModelSettings: clap::Args + Clone + Default {
    /// The `[<model>]` table of a config file.
    type File: serde::de::DeserializeOwned + Default;

    /// The file's table as flags (so both are checked by the same code).
    fn from_file(file: Self::File) -> Result<Self, InputError>;

    /// Flags given on the command line override the file, field by field.
    fn overlay(self, file: Self) -> Self;

    /// The validated parameter points (defaults from the model's `Params::default()`, which
    /// are the thesis's values). The message of an error names the flag.
    fn points(self) -> Result<Vec<PointSpec>, InputError>;
}

/// Checks a point with its model's own validation, the message prefixed with its label.
pub fn validated(point: PointSpec) -> Result<PointSpec, InputError> {
    point
        .model
        .validate(point.bins.as_ref())
        .map_err(|e| InputError(format!("point {}: {e}", point.label)))?;
    Ok(point)
}

/// A number in a TOML file: a float, an integer, or a string such as "3/7".
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum FileNumber {
    /// A float.
    Float(f64),
    /// An integer.
    Int(i64),
    /// A string, e.g. a fraction.
    Text(String),
}

impl FileNumber {
    /// The number, with `field` named in the error.
    pub fn parse(&self, field: &str) -> Result<Number, InputError> {
        let text = match self {
            FileNumber::Float(v) => format!("{v}"),
            FileNumber::Int(v) => format!("{v}"),
            FileNumber::Text(s) => s.clone(),
        };
        finite_number(&text).map_err(|e| InputError(format!("{field}: {e}")))
    }
}

/// A count from a config file (`lattices`, `replicas`, `realizations`, `taps`, `disks`,
/// `objects`): ≥ 1, as the command line's flags require; else an error naming `field`.
pub fn count(field: &str, n: Option<u64>) -> Result<Option<u64>, InputError> {
    match n {
        Some(0) => err(format!(
            "{field} = 0 is not allowed (allowed: integers ≥ 1)"
        )),
        n => Ok(n),
    }
}

/// `n` if it is > 0, else an error naming `field`.
pub fn positive(field: &str, n: Number) -> Result<Number, InputError> {
    if n.value > 0.0 {
        Ok(n)
    } else {
        err(format!(
            "{field} = {} is not > 0 (allowed: finite numbers > 0)",
            n.text
        ))
    }
}

/// A model's random-stream version from its number (`--stream`).
pub fn stream_version<V: TryFrom<u8, Error = String>>(s: &str) -> Result<V, String> {
    let n: u8 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a stream version (allowed: 1, 2)"))?;
    V::try_from(n)
}
