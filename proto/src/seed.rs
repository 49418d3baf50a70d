//! Seed derivation: a realization's random stream depends only on (master seed, model
//! parameters, realization index). ChaCha20 keyed by the master seed (expanded to 256 bits by
//! SplitMix64), with a 64-bit stream id mixed from the model key and the realization index.

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::SeedableRng;

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The 64-bit ChaCha stream id of realization `realization` of the point with `model_key`.
pub fn stream_id(model_key: u64, realization: u64) -> u64 {
    let mut s = model_key ^ realization.rotate_left(32);
    let a = splitmix64(&mut s);
    a ^ splitmix64(&mut (realization.wrapping_mul(0xd6e8_feb8_6659_fd93) ^ a))
}

/// The random stream of one realization.
pub fn realization_rng(master_seed: u64, model_key: u64, realization: u64) -> ChaCha20Rng {
    let mut s = master_seed;
    let mut key = [0u8; 32];
    for chunk in key.chunks_exact_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut s).to_le_bytes());
    }
    let mut rng = ChaCha20Rng::from_seed(key);
    rng.set_stream(stream_id(model_key, realization));
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::Rng;

    #[test]
    fn streams_differ_by_realization_and_key_and_repeat_exactly() {
        let mut a = realization_rng(7, 11, 0);
        let mut b = realization_rng(7, 11, 0);
        let mut c = realization_rng(7, 11, 1);
        let mut d = realization_rng(7, 12, 0);
        let mut e = realization_rng(8, 11, 0);
        let x = a.next_u64();
        assert_eq!(x, b.next_u64());
        assert_ne!(x, c.next_u64());
        assert_ne!(x, d.next_u64());
        assert_ne!(x, e.next_u64());
    }

    #[test]
    fn stream_ids_do_not_collide_over_a_large_ensemble() {
        let mut ids: Vec<u64> = (0..200_000).map(|r| stream_id(42, r)).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), 200_000);
    }
}
