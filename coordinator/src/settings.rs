//! Settings: command-line flags and an optional TOML file resolved into a validated [`Plan`]
//! and run options. Invalid input stops here, before any file is written, with a message that
//! names the parameter and its allowed range (the CLI exits with code 2).

use crate::cli::{CommonArgs, Number, RunArgs, finite_number};
use crate::models::{COMMAND_NAMES, ModelCommand};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use worker::models::Plan;

/// An input error: bad flags, config file or output path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// An [`InputError`] with message `msg`.
pub fn err<T>(msg: impl Into<String>) -> Result<T, InputError> {
    Err(InputError(msg.into()))
}

/// A validated run.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// What every worker needs.
    pub plan: Plan,
    /// Worker processes.
    pub workers: u32,
    /// Realizations per unit.
    pub unit_size: u64,
    /// Output file.
    pub out: PathBuf,
    /// Overwrite an existing output.
    pub force: bool,
    /// Store traces.
    pub traces: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Run only this shard of the run's realizations.
    pub shard: Option<crate::cli::Shard>,
}

impl RunSettings {
    /// What the run's file stores of these settings.
    pub fn stored(&self) -> StoredConfig {
        StoredConfig {
            plan: self.plan.clone(),
            shard: self.shard,
            traces: self.traces,
            unit_size: self.unit_size,
            workers: self.workers,
        }
    }
}

/// What a run file stores of its run's settings (the metadata record `run`, key `config`):
/// what `resume`, `merge`, `inspect`, `replay` and `report` need to read it back. The fields
/// are in alphabetical order, the order of the JSON files have carried from the first version.
#[derive(Debug, Clone, PartialEq, serde::Serialize, Deserialize)]
pub struct StoredConfig {
    /// The plan every worker ran.
    pub plan: Plan,
    /// The shard this file holds (`run … --shard I/N`); absent for a whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<crate::cli::Shard>,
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

/// A config file: the common settings, and one table per model (`[fractional]`, `[rsa]`, …).
#[derive(Debug, Default, Deserialize)]
struct FileConfig {
    model: Option<String>,
    seed: Option<u64>,
    workers: Option<u32>,
    unit_size: Option<u64>,
    out: Option<PathBuf>,
    force: Option<bool>,
    traces: Option<bool>,
    checkpoint_every: Option<u64>,
    #[serde(flatten)]
    tables: BTreeMap<String, toml::Value>,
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

fn read_file(path: &Path) -> Result<FileConfig, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError(format!("--config {}: {e}", path.display())))?;
    let file: FileConfig = toml::from_str(&text)
        .map_err(|e| InputError(format!("--config {}: {e}", path.display())))?;
    if let Some(k) = file
        .tables
        .keys()
        .find(|k| !COMMAND_NAMES.contains(&k.as_str()))
    {
        return err(format!(
            "--config {}: unknown field `{k}` (allowed: model, seed, workers, unit_size, out, force, traces, checkpoint_every, and a table per model: {})",
            path.display(),
            COMMAND_NAMES.join(", ")
        ));
    }
    Ok(file)
}

/// UTC time as `YYYYmmddTHHMMSSZ` (for default file names), from the system clock.
pub fn utc_stamp(unix_secs: u64) -> String {
    let days = (unix_secs / 86_400) as i64;
    let secs = unix_secs % 86_400;
    // civil-from-days (Howard Hinnant's algorithm)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// Checks that `out` can be created: its directory exists and is writable, and it does not
/// exist unless `force`.
pub fn check_output(out: &Path, force: bool) -> Result<(), InputError> {
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return err(format!(
            "--out {}: directory {} does not exist (create it first)",
            out.display(),
            dir.display()
        ));
    }
    if out.is_dir() {
        return err(format!(
            "--out {} is a directory, not a file",
            out.display()
        ));
    }
    if out.exists() && !force {
        return err(format!(
            "--out {} exists; choose another path or pass --force to overwrite it",
            out.display()
        ));
    }
    let probe = dir.join(format!(".granular-write-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => err(format!(
            "--out {}: directory {} is not writable ({e})",
            out.display(),
            dir.display()
        )),
    }
}

fn model_keeps_series(model: &ModelCommand) -> bool {
    worker::models::ModelSpec::keeps_series(model.name())
}

/// Resolves `granular run` flags (and the config file they name) into validated settings.
pub fn resolve(args: RunArgs) -> Result<RunSettings, InputError> {
    let file = args
        .config
        .as_deref()
        .map(read_file)
        .transpose()?
        .unwrap_or_default();
    let CommonArgs {
        seed,
        workers,
        unit_size,
        out,
        force,
        traces,
        quiet,
        shard,
        checkpoint_every,
    } = args.common;
    let checkpoint_every = checkpoint_every.or(file.checkpoint_every);
    let seed = seed.or(file.seed).unwrap_or(1);
    let workers = workers.or(file.workers).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get() as u32)
            .unwrap_or(1)
    });
    if workers == 0 {
        return err("workers = 0 is not allowed (allowed: integers ≥ 1)");
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let limit = crate::run::max_workers(cores);
    if workers > limit {
        return err(format!(
            "workers = {workers} is far above the {cores} available cores (allowed: 1 … {limit}, \
             i.e. max({}, {} × cores)); workers beyond the cores only share them",
            crate::run::MIN_WORKER_LIMIT,
            crate::run::WORKERS_PER_CORE_LIMIT
        ));
    }
    let traces = traces || file.traces.unwrap_or(false);
    let force = force || file.force.unwrap_or(false);
    let model = match (args.model, file.model.as_deref()) {
        (Some(m), _) => m,
        (None, Some(name)) => ModelCommand::named(name).ok_or_else(|| {
            InputError(format!(
                "model = \"{name}\" is unknown (allowed: {})",
                COMMAND_NAMES.join(", ")
            ))
        })?,
        (None, None) => {
            return err(format!(
                "no model given: use `granular run <model>` ({}) or a --config file with model = \"…\"",
                COMMAND_NAMES.join(", ")
            ));
        }
    };
    // a step-record model's per-realization series are part of its output
    let traces = traces || model_keeps_series(&model);
    let mut tables = file.tables;
    let table = tables.remove(model.name());
    let mut points = model.points(table)?;
    if let Some(k) = checkpoint_every {
        for p in &mut points {
            p.checkpoint_every = k;
        }
    }
    let plan = Plan {
        master_seed: seed,
        points,
        traces,
    };
    let plan_bytes = plan.to_bytes().len();
    if plan_bytes > proto::wire::PLAN_CAPACITY {
        return err(format!(
            "the sweep is too large to send to workers ({plan_bytes} bytes > {}); split it into several runs",
            proto::wire::PLAN_CAPACITY
        ));
    }
    let model_name = plan.points[0].model.name();
    let out = match out.or(file.out) {
        Some(p) => p,
        None => {
            let secs = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            let dir = PathBuf::from("runs");
            std::fs::create_dir_all(&dir)
                .map_err(|e| InputError(format!("cannot create runs/: {e}")))?;
            dir.join(format!("{model_name}-{}.mcap", utc_stamp(secs)))
        }
    };
    check_output(&out, force)?;
    let largest = plan
        .points
        .iter()
        .map(|p| p.realizations)
        .max()
        .unwrap_or(1);
    let unit_size = unit_size
        .or(file.unit_size)
        .unwrap_or_else(|| (largest / (u64::from(workers) * 16)).clamp(1, 500));
    Ok(RunSettings {
        plan,
        workers,
        unit_size,
        out,
        force,
        traces,
        quiet,
        shard,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamp_matches_known_dates() {
        assert_eq!(utc_stamp(0), "19700101T000000Z");
        assert_eq!(utc_stamp(951_782_400), "20000229T000000Z");
        assert_eq!(utc_stamp(1_796_083_200 + 3661), "20261201T010101Z");
    }
}
