//! Work units: how a run's realizations are split into units, and the block of them a shard owns.

/// A work unit: a range of realizations of one parameter point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unit {
    /// Unit id (index in the ledger).
    pub id: u64,
    /// Parameter point.
    pub point: u32,
    /// First realization index.
    pub first_realization: u64,
    /// Number of realizations.
    pub realizations: u64,
}

/// Splits each point's realizations into units of at most `unit_size`, point by point.
pub fn plan_units(realizations_per_point: &[u64], unit_size: u64) -> Vec<Unit> {
    plan_shard_units(realizations_per_point, unit_size, 0, 1)
}

/// The realizations of a point with `realizations` of them that shard `index` of `count`
/// owns: the `index`-th of `count` contiguous blocks, `[⌊R·i/n⌋, ⌊R·(i+1)/n⌋)`. The blocks of
/// all shards cover every realization exactly once, and do not depend on the unit size or
/// the worker count.
pub fn shard_block(realizations: u64, index: u32, count: u32) -> std::ops::Range<u64> {
    let at = |i: u32| (u128::from(realizations) * u128::from(i) / u128::from(count)) as u64;
    at(index)..at(index + 1)
}

/// Units of shard `index` of `count` ([`shard_block`] of each point, split into units of at
/// most `unit_size`, point by point); ids count from 0 within the shard.
pub fn plan_shard_units(
    realizations_per_point: &[u64],
    unit_size: u64,
    index: u32,
    count: u32,
) -> Vec<Unit> {
    let mut units = Vec::new();
    for (p, &r) in realizations_per_point.iter().enumerate() {
        let block = shard_block(r, index, count);
        let (mut first, n) = (block.start, block.end);
        while first < n {
            let count = unit_size.min(n - first);
            units.push(Unit {
                id: units.len() as u64,
                point: p as u32,
                first_realization: first,
                realizations: count,
            });
            first += count;
        }
    }
    units
}
