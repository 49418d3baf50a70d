//! Digest of one realization's sample stream: 64-bit FNV-1a over the quantised values in bin
//! order, observable by observable. Stable across platforms and versions (it is logged in MCAP
//! files and checked by `granular replay`); not cryptographic.

/// Incremental FNV-1a (64 bit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Digest {
    /// Feeds raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Feeds one value (little-endian).
    pub fn value(&mut self, v: i64) {
        self.bytes(&v.to_le_bytes());
    }

    /// The digest so far.
    pub fn finish(&self) -> u64 {
        self.0
    }

    /// A digest that continues from `state`, the [`Digest::finish`] of a digest cut short (a
    /// checkpoint): feeding it the rest of the bytes gives the digest of the whole.
    pub fn resume(state: u64) -> Self {
        Self(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_published_fnv1a_vectors() {
        let mut d = Digest::default();
        d.bytes(b"a");
        assert_eq!(d.finish(), 0xaf63_dc4c_8601_ec8c);
        let mut d = Digest::default();
        d.bytes(b"foobar");
        assert_eq!(d.finish(), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_resumed_digest_equals_the_whole() {
        let mut cut = Digest::default();
        cut.bytes(b"foo");
        let mut rest = Digest::resume(cut.finish());
        rest.bytes(b"bar");
        assert_eq!(rest.finish(), 0x8594_4171_f739_67e8);
    }
}
