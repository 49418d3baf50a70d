//! The version number of a model's random stream: how its generator's words become the
//! draws of a step. Version 1 is ChaCha20, what every run used before versions existed; version
//! 2 (the default) is ChaCha8 of the same key and stream id with the model's own, cheaper use
//! of the words. What a version means is each model's: `fractional` (docs/fractional.md, its
//! `stream` module) and `rsa` (docs/rsa.md#stream-versions, `rsa::stream`). A version is part
//! of a point's seed key wherever it is not 1, so every earlier run keeps its seeds.

use serde::{Deserialize, Serialize};

/// A model's random-stream version (module documentation). Serialised as its number; a plan
/// written before versions existed reads as 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(into = "u8", try_from = "u8")]
pub enum StreamVersion {
    /// ChaCha20: every run before version 2.
    V1,
    /// ChaCha8, the model's cheaper layout of the words.
    #[default]
    V2,
}

impl StreamVersion {
    /// The version of a plan written before versions existed.
    pub fn before_versions() -> Self {
        StreamVersion::V1
    }

    /// Its number.
    pub fn number(self) -> u8 {
        match self {
            StreamVersion::V1 => 1,
            StreamVersion::V2 => 2,
        }
    }
}

impl From<StreamVersion> for u8 {
    fn from(v: StreamVersion) -> u8 {
        v.number()
    }
}

impl TryFrom<u8> for StreamVersion {
    type Error = String;
    fn try_from(n: u8) -> Result<Self, String> {
        match n {
            1 => Ok(StreamVersion::V1),
            2 => Ok(StreamVersion::V2),
            _ => Err(format!(
                "stream version {n}: expected 1 (ChaCha20, every run before version 2) or 2 \
                 (ChaCha8, the default)"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_read_and_reject_their_numbers() {
        assert_eq!(StreamVersion::try_from(1), Ok(StreamVersion::V1));
        assert_eq!(StreamVersion::try_from(2), Ok(StreamVersion::V2));
        assert!(StreamVersion::try_from(3).is_err());
        assert_eq!(StreamVersion::default().number(), 2);
        assert_eq!(StreamVersion::before_versions(), StreamVersion::V1);
    }
}
