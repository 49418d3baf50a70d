//! Settings: command-line flags and an optional TOML file resolved into a validated [`Plan`]
//! and run options. Invalid input stops here, before any file is written, with a message that
//! names the parameter and its allowed range (the CLI exits with code 2).

use crate::cli::args::CommonArgs;
use crate::cli::args::RunArgs;
use crate::cli::models::COMMAND_NAMES;
use crate::cli::models::ModelCommand;
use crate::cli::models::contract::FileNumber;
use crate::ops::execution::RunSettings;
use runfile::domain::input::{InputError, check_output, err, utc_stamp};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use worker::models::Plan;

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
    target_sem: Option<FileNumber>,
    target_fit: Option<String>,
    target_observable: Option<String>,
    #[serde(flatten)]
    tables: BTreeMap<String, toml::Value>,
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
            "--config {}: unknown field `{k}` (allowed: model, seed, workers, unit_size, out, force, traces, checkpoint_every, target_sem, target_fit, target_observable, and a table per model: {})",
            path.display(),
            COMMAND_NAMES.join(", ")
        ));
    }
    Ok(file)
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
        target_sem,
        target_fit,
        target_observable,
        stall_timeout,
        timing: _,
        json: _,
    } = args.common;
    let target_sem = match (target_sem, &file.target_sem) {
        (Some(s), _) => Some(s.value),
        (None, Some(f)) => Some(f.parse("target_sem")?.value),
        (None, None) => None,
    }
    .map(|s| runfile::domain::target::check_sem("target_sem", s))
    .transpose()?;
    let target_fit = target_fit
        .or(file.target_fit.clone())
        .map(|spec| runfile::domain::target::parse_fit_target(&spec))
        .transpose()?;
    let target_observable = target_observable.or(file.target_observable.clone());
    if target_sem.is_some() && target_fit.is_some() {
        return err("--target-sem and --target-fit are two stopping rules: give one");
    }
    let targeted = target_sem.is_some() || target_fit.is_some();
    if targeted && shard.is_some() {
        return err(
            "--target-sem or --target-fit with --shard is refused: where a point stops \
             depends on all its units in order, which no shard holds; run the target run whole",
        );
    }
    if !targeted && target_observable.is_some() {
        return err("--target-observable needs --target-sem S or --target-fit SPEC");
    }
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
    let limit = crate::runtime::run_loop::max_workers(cores);
    if workers > limit {
        return err(format!(
            "workers = {workers} is far above the {cores} available cores (allowed: 1 … {limit}, \
             i.e. max({}, {} × cores)); workers beyond the cores only share them",
            crate::runtime::run_loop::MIN_WORKER_LIMIT,
            crate::runtime::run_loop::WORKERS_PER_CORE_LIMIT
        ));
    }
    let traces = traces || file.traces.unwrap_or(false);
    let force = force || file.force.unwrap_or(false);
    let model = match (args.model, file.model.as_deref()) {
        (Some(m), Some(name)) if m.name() != name => {
            return err(format!(
                "--config {} is for model = \"{name}\", not the {} run here; run `granular run \
                 {name} --config …`, or change its model",
                args.config.as_deref().unwrap_or(Path::new("")).display(),
                m.name()
            ));
        }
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
    if let Some(other) = tables.keys().next() {
        return err(format!(
            "--config {}: its [{other}] table is for another model than the one run ({}); \
             run `granular run {other}`, or rename the table [{}]",
            args.config.as_deref().unwrap_or(Path::new("")).display(),
            model.name(),
            model.name()
        ));
    }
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
    let target = if targeted {
        Some(target_of(&plan, target_sem, target_fit, target_observable)?)
    } else {
        None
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
    // a target run decides at unit boundaries: its default unit size must not depend on the
    // workers (its result depends on the unit size)
    let unit_size = unit_size.or(file.unit_size).unwrap_or_else(|| {
        if target.is_some() {
            (largest / 100).clamp(1, 500)
        } else {
            (largest / (u64::from(workers) * 16)).clamp(1, 500)
        }
    });
    Ok(RunSettings {
        plan,
        workers,
        unit_size,
        out,
        force,
        traces,
        quiet,
        shard,
        target,
        stall: stall_timeout,
    })
}

/// The target of `--target-sem sem [--target-observable name]`: the observable must be one
/// every point has (default: the first point's first relaxing observable).
fn target_of(
    plan: &Plan,
    sem: Option<f64>,
    fit: Option<runfile::domain::target::FitTarget>,
    observable: Option<String>,
) -> Result<runfile::domain::target::TargetSem, InputError> {
    let first = worker::models::observables(&plan.points[0]);
    let name = match observable {
        Some(n) => n,
        None => crate::runtime::target::default_observable(&first)
            .ok_or_else(|| InputError("the model has no observable for a target".into()))?
            .to_string(),
    };
    for p in &plan.points {
        let obs = worker::models::observables(p);
        if !obs.iter().any(|o| o.name == name) {
            return err(format!(
                "--target-observable {name}: point {} has no such observable (allowed: {})",
                p.label,
                obs.iter().map(|o| o.name).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    if fit.is_some() {
        for p in &plan.points {
            let obs = worker::models::observables(p);
            if obs.iter().any(|o| o.name == name && !o.relaxes) {
                return err(format!(
                    "--target-fit: {name} of point {} is not a relaxation curve (a law cannot be \
                     fitted to it); name one with --target-observable",
                    p.label
                ));
            }
        }
    }
    Ok(runfile::domain::target::TargetSem {
        sem,
        observable: name,
        fit,
    })
}
