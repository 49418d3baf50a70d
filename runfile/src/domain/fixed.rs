//! A fit parameter held at a value (`granular fit --fix NAME=VALUE`).

use super::number::finite_number;

/// A `--fix NAME=VALUE` of `granular fit`.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedParam {
    /// The parameter's name (as in the fit output).
    pub name: String,
    /// The value it is held at.
    pub value: f64,
}

/// Parses `NAME=VALUE` (a finite value).
pub fn parse_fix(s: &str) -> Result<FixedParam, String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not NAME=VALUE (e.g. alpha=0.9)"))?;
    Ok(FixedParam {
        name: name.trim().to_string(),
        value: finite_number(value)?.value,
    })
}
