//! The two conventions of an elementary step of reversible dimer RSA (docs/rsa.md#conventions).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The rules of an elementary step (module documentation). Serialised as its name (`thesis`,
/// `text`), which is also what the seed derivation hashes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Convention {
    /// The rules the thesis's numbers follow: adsorption tries the other direction when the
    /// first neighbour is occupied; each dimer leaves at rate P_des (only its origin counts).
    Thesis,
    /// The thesis's algorithm paragraph to the letter: one direction per attempt; either
    /// covered site may be picked, so each dimer leaves at rate 2·P_des.
    Text,
}

impl Convention {
    /// Both conventions, the default first.
    pub const ALL: [Convention; 2] = [Convention::Thesis, Convention::Text];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Convention::Thesis => "thesis",
            Convention::Text => "text",
        }
    }

    /// The convention of a plan written before conventions existed.
    pub fn before_conventions() -> Self {
        Convention::Text
    }

    /// Expected number of sites a desorption attempt can pick per dimer: 1 (its origin) for
    /// `thesis`, 2 (either covered site) for `text`.
    #[inline]
    pub fn sites_per_dimer(self) -> u64 {
        match self {
            Convention::Thesis => 1,
            Convention::Text => 2,
        }
    }
}

impl fmt::Display for Convention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Convention {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "thesis" => Ok(Convention::Thesis),
            "text" => Ok(Convention::Text),
            other => Err(format!(
                "convention `{other}`: expected `thesis` (the rules of the thesis's numbers) or \
                 `text` (its algorithm paragraph to the letter)"
            )),
        }
    }
}

impl TryFrom<String> for Convention {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<Convention> for String {
    fn from(c: Convention) -> String {
        c.name().to_string()
    }
}
