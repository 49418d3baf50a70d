//! Settings: command-line flags and an optional TOML file resolved into a validated [`Plan`]
//! and run options. Invalid input stops here, before any file is written, with a message that
//! names the parameter and its allowed range (the CLI exits with code 2).

use crate::cli::{
    AlgorithmArg, CommonArgs, EstimatorArg, FractionalArgs, ModelCommand, Number, RsaArgs, RunArgs,
    SwitchArg, finite_number,
};
use proto::{Estimator, FractionalParams, LogBins, ModelSpec, Plan, PointSpec, RsaParams, Switch};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use worker::models::fractional::{alpha_of_gamma, relaxation_time};
use worker::numerics::mittag_leffler::ml_neg;

/// An input error: bad flags, config file or output path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, InputError> {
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
    /// The full validated settings, as stored in the file's `run` metadata.
    pub config: serde_json::Value,
}

/// A number in a TOML file: a float, an integer, or a string such as "3/7".
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum FileNumber {
    Float(f64),
    Int(i64),
    Text(String),
}

impl FileNumber {
    fn parse(&self, field: &str) -> Result<Number, InputError> {
        let text = match self {
            FileNumber::Float(v) => format!("{v}"),
            FileNumber::Int(v) => format!("{v}"),
            FileNumber::Text(s) => s.clone(),
        };
        finite_number(&text).map_err(|e| InputError(format!("{field}: {e}")))
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    model: Option<String>,
    seed: Option<u64>,
    workers: Option<u32>,
    unit_size: Option<u64>,
    out: Option<PathBuf>,
    force: Option<bool>,
    traces: Option<bool>,
    fractional: Option<FileFractional>,
    rsa: Option<FileRsa>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFractional {
    gamma: Option<Vec<FileNumber>>,
    objects: Option<u32>,
    ratio: Option<FileNumber>,
    omega: Option<FileNumber>,
    realizations: Option<u64>,
    bins: Option<u32>,
    t_min: Option<FileNumber>,
    t_max: Option<FileNumber>,
    estimator: Option<EstimatorArg>,
    switch: Option<Vec<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRsa {
    lattice: Option<u64>,
    lattices: Option<u64>,
    protocol: Option<Vec<String>>,
    theta_start: Option<FileNumber>,
    bins: Option<u32>,
    t_min: Option<FileNumber>,
    t_max: Option<FileNumber>,
    algorithm: Option<AlgorithmArg>,
}

fn positive(field: &str, n: Number) -> Result<Number, InputError> {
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
    toml::from_str(&text).map_err(|e| InputError(format!("--config {}: {e}", path.display())))
}

fn fractional_from_file(f: FileFractional) -> Result<FractionalArgs, InputError> {
    let num = |v: Option<FileNumber>, name: &str| v.map(|v| v.parse(name)).transpose();
    Ok(FractionalArgs {
        gamma: f
            .gamma
            .map(|g| g.iter().map(|v| v.parse("fractional.gamma")).collect())
            .transpose()?,
        objects: f.objects,
        ratio: num(f.ratio, "fractional.ratio")?,
        omega: num(f.omega, "fractional.omega")?,
        realizations: f.realizations,
        bins: f.bins,
        t_min: num(f.t_min, "fractional.t_min")?,
        t_max: num(f.t_max, "fractional.t_max")?,
        estimator: f.estimator,
        switches: f
            .switch
            .unwrap_or_default()
            .iter()
            .map(|s| {
                crate::cli::switch(s).map_err(|e| InputError(format!("fractional.switch: {e}")))
            })
            .collect::<Result<_, _>>()?,
    })
}

fn rsa_from_file(f: FileRsa) -> Result<RsaArgs, InputError> {
    let num = |v: Option<FileNumber>, name: &str| v.map(|v| v.parse(name)).transpose();
    Ok(RsaArgs {
        lattice: f.lattice,
        lattices: f.lattices,
        protocol: f.protocol.unwrap_or_default(),
        theta_start: num(f.theta_start, "rsa.theta_start")?,
        bins: f.bins,
        t_min: num(f.t_min, "rsa.t_min")?,
        t_max: num(f.t_max, "rsa.t_max")?,
        algorithm: f.algorithm,
    })
}

/// Flags override the file, field by field.
fn overlay_fractional(cli: FractionalArgs, file: FractionalArgs) -> FractionalArgs {
    FractionalArgs {
        gamma: cli.gamma.or(file.gamma),
        objects: cli.objects.or(file.objects),
        ratio: cli.ratio.or(file.ratio),
        omega: cli.omega.or(file.omega),
        realizations: cli.realizations.or(file.realizations),
        bins: cli.bins.or(file.bins),
        t_min: cli.t_min.or(file.t_min),
        t_max: cli.t_max.or(file.t_max),
        estimator: cli.estimator.or(file.estimator),
        switches: if cli.switches.is_empty() {
            file.switches
        } else {
            cli.switches
        },
    }
}

fn overlay_rsa(cli: RsaArgs, file: RsaArgs) -> RsaArgs {
    RsaArgs {
        lattice: cli.lattice.or(file.lattice),
        lattices: cli.lattices.or(file.lattices),
        protocol: if cli.protocol.is_empty() {
            file.protocol
        } else {
            cli.protocol
        },
        theta_start: cli.theta_start.or(file.theta_start),
        bins: cli.bins.or(file.bins),
        t_min: cli.t_min.or(file.t_min),
        t_max: cli.t_max.or(file.t_max),
        algorithm: cli.algorithm.or(file.algorithm),
    }
}

/// Fraction of the relaxation still to go at the default `t_max`.
pub const DEFAULT_RELAXATION_LEFT: f64 = 0.01;

/// The smallest t at which E_α(−(t/τ_r)^α) ≤ `left` (bisection on x = (t/τ_r)^α; E_α(−x) is
/// monotone decreasing).
pub fn relaxation_done_time(omega: f64, alpha: f64, left: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while ml_neg(alpha, hi) > left {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ml_neg(alpha, mid) > left {
            lo = mid
        } else {
            hi = mid
        }
        if hi - lo <= hi * 1e-15 {
            break;
        }
    }
    relaxation_time(omega, alpha) * hi.powf(1.0 / alpha)
}

fn fractional_plan(a: FractionalArgs, seed: u64, traces: bool) -> Result<Plan, InputError> {
    let objects = a.objects.unwrap_or(100);
    let ratio = a.ratio.map(|r| r.value).unwrap_or(1.0 / 3.0);
    if !(ratio > 0.0 && ratio < 1.0) {
        return err(format!(
            "--ratio {ratio} is outside the allowed range (0, 1)"
        ));
    }
    let omega = positive(
        "--omega",
        a.omega.unwrap_or(Number {
            text: "0.01".into(),
            value: 1e-2,
        }),
    )?;
    let realizations = a.realizations.unwrap_or(10_000);
    let bins = a.bins.unwrap_or(500);
    if bins == 0 {
        return err("--bins 0 is not allowed (allowed: integers ≥ 1)");
    }
    if realizations == 0 {
        return err("--realizations 0 is not allowed (allowed: integers ≥ 1)");
    }
    if objects == 0 {
        return err("--objects 0 is not allowed (allowed: integers ≥ 1)");
    }
    if objects > 1 << 30 {
        return err(format!(
            "--objects {objects} is too large (allowed: 1..=2^30)"
        ));
    }
    let t_min = positive(
        "--t-min",
        a.t_min.unwrap_or(Number {
            text: "1".into(),
            value: 1.0,
        }),
    )?;
    let t_max = a.t_max.map(|t| positive("--t-max", t)).transpose()?;
    let estimator = match a.estimator.unwrap_or(EstimatorArg::Point) {
        EstimatorArg::Point => Estimator::Point,
        EstimatorArg::Thesis => Estimator::Thesis,
    };
    let gammas_given = a.gamma.is_some();
    let gammas = a.gamma.unwrap_or_else(|| {
        ["3/7", "2/3", "1", "3/2"]
            .iter()
            .map(|g| finite_number(g).expect("literal"))
            .collect()
    });
    for g in &gammas {
        positive("--gamma", g.clone())?;
    }
    let mut points: Vec<(String, f64, Option<Switch>)> = Vec::new();
    if gammas_given || a.switches.is_empty() {
        for g in &gammas {
            points.push((format!("gamma={}", g.text), g.value, None));
        }
    }
    for SwitchArg { from, to, t_w } in &a.switches {
        points.push((
            format!("gamma={}->{}@{}", from.text, to.text, t_w.text),
            from.value,
            Some(Switch {
                gamma_from: from.value,
                gamma_to: to.value,
                t_w: t_w.value,
            }),
        ));
    }
    let mut specs = Vec::new();
    for (label, gamma, switch) in points {
        if specs.iter().any(|s: &PointSpec| s.label == label) {
            return err(format!("parameter point {label} is given twice"));
        }
        let end = match &t_max {
            Some(t) => t.value,
            None => {
                let done = |g: f64| {
                    relaxation_done_time(omega.value, alpha_of_gamma(g), DEFAULT_RELAXATION_LEFT)
                };
                match switch {
                    None => done(gamma),
                    Some(s) => done(s.gamma_from).max(done(s.gamma_to)).max(10.0 * s.t_w),
                }
            }
        };
        if !(t_min.value < end) {
            return err(format!(
                "--t-min {} must be smaller than --t-max {end} (point {label})",
                t_min.text
            ));
        }
        specs.push(PointSpec {
            label,
            model: ModelSpec::Fractional(FractionalParams {
                objects,
                ratio,
                omega: omega.value,
                gamma,
                switch,
                estimator,
            }),
            bins: LogBins {
                t_min: t_min.value,
                t_max: end,
                count: bins,
            },
            realizations,
        });
    }
    Ok(Plan {
        master_seed: seed,
        points: specs,
        traces,
    })
}

fn rsa_plan(a: RsaArgs, seed: u64, traces: bool) -> Result<Plan, InputError> {
    let lattice = a.lattice.unwrap_or(100_000);
    let lattices = a.lattices.unwrap_or(100);
    let t_min = positive(
        "--t-min",
        a.t_min.unwrap_or(Number {
            text: "0.01".into(),
            value: 0.01,
        }),
    )?;
    let t_max = positive(
        "--t-max",
        a.t_max.unwrap_or(Number {
            text: "100000".into(),
            value: 1e5,
        }),
    )?;
    if !(t_min.value < t_max.value) {
        return err(format!(
            "--t-min {} must be smaller than --t-max {}",
            t_min.text, t_max.text
        ));
    }
    let bins = a.bins.unwrap_or(200);
    let theta_start = a.theta_start.map(|n| n.value).unwrap_or(0.87);
    let algorithm = match a.algorithm.unwrap_or(AlgorithmArg::Fast) {
        AlgorithmArg::Literal => "literal",
        AlgorithmArg::Fast => "fast",
    };
    let protocols = if a.protocol.is_empty() {
        vec!["const:0.01".to_string()]
    } else {
        a.protocol
    };
    let mut points = Vec::new();
    for protocol in protocols {
        let params = RsaParams {
            lattice,
            protocol: protocol.clone(),
            algorithm: algorithm.to_string(),
            theta_start,
        };
        let point_bins = LogBins {
            t_min: t_min.value,
            t_max: t_max.value,
            count: bins,
        };
        worker::models::rsa::validate_with_bins(&params, &point_bins).map_err(InputError)?;
        let label = format!("protocol={protocol}");
        if points.iter().any(|p: &PointSpec| p.label == label) {
            return err(format!("--protocol {protocol} is given twice"));
        }
        points.push(PointSpec {
            label,
            model: ModelSpec::Rsa(params),
            bins: LogBins {
                t_min: t_min.value,
                t_max: t_max.value,
                count: bins,
            },
            realizations: lattices,
        });
    }
    Ok(Plan {
        master_seed: seed,
        points,
        traces,
    })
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
    } = args.common;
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
        (None, Some("fractional")) => ModelCommand::Fractional(FractionalArgs::default()),
        (None, Some("rsa")) => ModelCommand::Rsa(RsaArgs::default()),
        (None, Some(other)) => {
            return err(format!(
                "model = \"{other}\" is unknown (allowed: fractional, rsa)"
            ));
        }
        (None, None) => {
            return err(
                "no model given: use `granular run fractional`, `granular run rsa`, or a --config file with model = \"…\"",
            );
        }
    };
    let plan = match model {
        ModelCommand::Fractional(cli) => {
            let from_file = fractional_from_file(file.fractional.unwrap_or_default())?;
            fractional_plan(overlay_fractional(cli, from_file), seed, traces)?
        }
        ModelCommand::Rsa(cli) => {
            let from_file = rsa_from_file(file.rsa.unwrap_or_default())?;
            rsa_plan(overlay_rsa(cli, from_file), seed, traces)?
        }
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
    let config = serde_json::json!({
        "plan": plan,
        "workers": workers,
        "unit_size": unit_size,
        "traces": traces,
    });
    Ok(RunSettings {
        plan,
        workers,
        unit_size,
        out,
        force,
        traces,
        quiet,
        config,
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
