//! The run's settings as a run file stores them.

use serde::Deserialize;
use worker::models::Plan;

/// What a run file stores of its run's settings (the metadata record `run`, key `config`):
/// what `resume`, `merge`, `inspect`, `replay` and `report` need to read it back. The fields
/// are in alphabetical order, the order of the JSON files have carried from the first version.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
pub struct StoredConfig {
    /// The plan every worker ran.
    pub plan: Plan,
    /// The shard this file holds (`run … --shard I/N`); absent for a whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<crate::domain::shard::Shard>,
    /// The stopping rule of a `--target-sem` run; absent for a run of fixed size (and in
    /// files written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<crate::domain::target::TargetSem>,
    /// Whether traces were stored.
    pub traces: bool,
    /// Realizations per unit.
    pub unit_size: u64,
    /// Worker processes.
    pub workers: u32,
}

impl StoredConfig {
    /// Reads the stored config of a run file's metadata.
    pub fn read(config: &serde_json::Value) -> Result<Self, serde_json::Error> {
        Self::deserialize(config)
    }

    /// The JSON the file stores.
    pub fn to_value(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a plan and plain fields encode as JSON")
    }
}
