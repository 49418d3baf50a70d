//! A shard of a run: one of N contiguous blocks of every point's realizations.

/// `--shard I/N`: shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: u32,
    /// How many shards the run is split into (≥ 1).
    pub count: u32,
}

/// Parses `I/N` with 0 ≤ I < N.
pub fn shard_arg(s: &str) -> Result<Shard, String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("'{s}' is not I/N (e.g. 0/3: the first of three shards)"))?;
    let index: u32 = i
        .trim()
        .parse()
        .map_err(|_| format!("'{s}': shard index '{i}' is not an integer ≥ 0"))?;
    let count: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("'{s}': shard count '{n}' is not an integer ≥ 1"))?;
    if count == 0 || index >= count {
        return Err(format!(
            "'{s}': allowed are 0 ≤ I < N (shards are numbered from 0, as Slurm array tasks)"
        ));
    }
    Ok(Shard { index, count })
}
