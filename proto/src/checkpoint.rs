//! The checkpoint envelope: a realization cut between two slices of the science crate's `Model::advance` — how many of
//! the model's steps it has done, the digest of the samples it has sent so far, and the
//! model's serialised state (random stream position included). The worker sends it to the
//! coordinator (batches of kind `CHECKPOINT`), the coordinator stores it and hands it to the
//! worker that continues the realization, which feeds the same digest on, so that the
//! realization's digest, and hence the run, does not depend on where it was cut.

use serde::{Deserialize, Serialize};

/// A realization's checkpoint.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Steps of the model done (for tapping: records produced, the initial packing included).
    pub step: u64,
    /// [`crate::digest::Digest::finish`] of the samples sent before the cut.
    pub digest: u64,
    /// The model's state, postcard-encoded by the science crate.
    pub state: Vec<u8>,
}

impl Checkpoint {
    /// Postcard encoding (what travels and what is stored).
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_allocvec(self).expect("a checkpoint always serialises")
    }

    /// Decodes [`Checkpoint::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let c = Checkpoint {
            step: 40,
            digest: 0xdead_beef_0123_4567,
            state: (0..=255).collect(),
        };
        assert_eq!(Checkpoint::from_bytes(&c.to_bytes()).unwrap(), c);
        assert!(Checkpoint::from_bytes(&c.to_bytes()[..10]).is_err());
    }
}
