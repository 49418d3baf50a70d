//! Command-line types (clap only). Parsing of single values (fractions, positive numbers,
//! switches) lives here so that a bad value is reported by clap with the flag's name and exit
//! code 2; cross-field checks happen in [`crate::settings`].

use crate::models::ModelCommand;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Exactly reproducible ensembles of granular-compaction models.
///
/// A coordinator splits an ensemble into seeded work units, hands them to worker processes over
/// iceoryx2 shared memory, averages their binned samples exactly, and writes everything to an
/// MCAP file. Any single realization can be replayed from its seed.
#[derive(Debug, Parser)]
#[command(
    name = "granular",
    version,
    propagate_version = true,
    max_term_width = 100
)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
// Parsed once per process: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an ensemble (a model on built-in thesis defaults, or a TOML config file).
    Run(RunArgs),
    /// Show a run file: config, points, and per point the ensemble table (t, mean, sem, n).
    Inspect(InspectArgs),
    /// Re-run one realization from its seed and check it against the digest in the file.
    Replay(ReplayArgs),
    /// Evaluate the Mittag-Leffler function E_α(−x) to 17 significant digits.
    Ml(MlArgs),
    /// Fit relaxation laws (Mittag-Leffler, KWW, inverse log) to the ensemble curves of a run.
    Fit(FitArgs),
    /// Structure of a disk packing (CSV of x,y,d rows): Voronoi shape factors and classes,
    /// Delaunay free volumes, contact numbers.
    Analyze(crate::analyze::AnalyzeArgs),
    /// Merge the shard files of one run (`run … --shard I/N`) into the run's file: checks they
    /// belong to one run, combines the exact sums, bit-identical to the unsharded run.
    Merge(MergeArgs),
    /// Continue a run whose coordinator was killed: committed units are kept, realizations in
    /// progress continue from their last checkpoint (tapping replicas), the others run again;
    /// the finished file is bit-identical to an uninterrupted run.
    Resume(ResumeArgs),
    /// Every figure and table that fits a run's model (the thesis's figures), as SVG and PNG
    /// with an index.html.
    Report(crate::figures::ReportArgs),
}

/// `granular resume`.
#[derive(Debug, Args)]
pub struct ResumeArgs {
    /// The killed run's file (finished in place).
    pub run: PathBuf,
    /// No progress bar even on a terminal.
    #[arg(long)]
    pub quiet: bool,
}

/// `granular run`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = false, subcommand_required = false)]
pub struct RunArgs {
    /// Read the run's settings from a TOML file (see examples/fractional.toml); flags given on
    /// the command line override the file.
    #[arg(
        long,
        global = true,
        value_name = "FILE.toml",
        help_heading = "Run options (every model)"
    )]
    pub config: Option<PathBuf>,
    /// Settings shared by every model.
    #[command(flatten)]
    pub common: CommonArgs,
    /// The model (may come from the config file instead).
    #[command(subcommand)]
    pub model: Option<ModelCommand>,
}

/// Settings shared by every model.
#[derive(Debug, Args, Default, Clone)]
#[command(next_help_heading = "Run options (every model)")]
pub struct CommonArgs {
    /// Master seed: the key of every realization's random stream [default: 1].
    #[arg(long, global = true)]
    pub seed: Option<u64>,
    /// Worker processes [default: available cores].
    #[arg(long, global = true, value_parser = positive_u32)]
    pub workers: Option<u32>,
    /// Realizations per work unit [default: chosen for load balance]; results do not depend
    /// on it.
    #[arg(long, global = true, value_parser = positive_u64)]
    pub unit_size: Option<u64>,
    /// Output MCAP file [default: runs/<model>-<UTC time>.mcap].
    #[arg(long, global = true, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Overwrite the output file if it exists.
    #[arg(long, global = true)]
    pub force: bool,
    /// Also store every realization's binned series (`/trace/...` channels).
    #[arg(long, global = true)]
    pub traces: bool,
    /// No progress bar even on a terminal.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Checkpoint every K steps (0: never): a tapping replica every K taps (default 20); a
    /// unit of fractional or RSA realizations, which run whole, every K realizations
    /// (default 0: a unit is short). A dead worker's unit, or a killed coordinator's
    /// (`granular resume`), continues from its last checkpoint; results do not depend on K.
    #[arg(long, global = true, value_name = "K")]
    pub checkpoint_every: Option<u64>,
    /// Run only shard I of N (0 ≤ I < N): per point, the I-th of N contiguous blocks of its
    /// realizations, with the seeds they have in the whole run; `granular merge` combines the
    /// N shard files into the whole run, bit for bit.
    #[arg(long, global = true, value_name = "I/N", value_parser = shard_arg)]
    pub shard: Option<Shard>,
}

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

/// `granular merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard files (`granular run … --shard I/N`), in any order.
    #[arg(required = true, value_name = "SHARD.mcap")]
    pub shards: Vec<PathBuf>,
    /// The merged run file.
    #[arg(long, value_name = "RUN.mcap")]
    pub out: PathBuf,
    /// Overwrite the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Merge the shards that are there even if some are missing: the missing ones are named,
    /// and the file is marked partial (metadata `merge`, `partial = true`).
    #[arg(long)]
    pub allow_partial: bool,
}

/// A number typed as a decimal or a fraction, keeping its text for labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    /// As typed (`3/7`).
    pub text: String,
    /// Its value.
    pub value: f64,
}

/// `--switch G1:G2@TW`.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchArg {
    /// γ before.
    pub from: Number,
    /// γ after.
    pub to: Number,
    /// Switch time.
    pub t_w: Number,
}

/// `granular inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The run file.
    pub run: PathBuf,
    /// Machine-readable output: {"config": …, "points": [{point, label, observable, axis_name,
    /// axis, mean, sem, n}]}.
    #[arg(long)]
    pub json: bool,
}

/// `granular replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The run file.
    pub run: PathBuf,
    /// Parameter point index (as listed by `inspect`).
    #[arg(long)]
    pub point: u32,
    /// Realization index within the point.
    #[arg(long)]
    pub realization: u64,
    /// Re-run only the first K steps (taps) of a step-record model (tapping) and compare
    /// them value by value with the replica's records in the file, instead of the whole
    /// realization against its digest.
    #[arg(long, value_name = "K")]
    pub steps: Option<u64>,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
}

/// `granular ml`.
#[derive(Debug, Args)]
pub struct MlArgs {
    /// Order α, in [0.001, 1] (the domain where E_α(−x) is accurate to 1e-14).
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub alpha: Number,
    /// Arguments x ≥ 0 (comma-separated): prints E_α(−x).
    #[arg(long, value_delimiter = ',', required = true, allow_hyphen_values = true, value_parser = finite_number)]
    pub x: Vec<Number>,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
}

/// Laws `granular fit` can fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawArg {
    /// ρ∞ − Δρ·E_α(−(t/τ)^α).
    Ml,
    /// ρ∞ − Δρ·exp(−(t/τ)^α).
    Kww,
    /// ρ∞ + (ρ0 − ρ∞)/(1 + B ln(1 + t/τ)).
    Log,
    /// All three.
    All,
}

/// `granular fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The run file.
    pub run: PathBuf,
    /// Law to fit [default: ml].
    #[arg(long, value_enum, default_value_t = LawArg::Ml)]
    pub law: LawArg,
    /// Fit only bins with t ≥ FROM.
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub from: Option<Number>,
    /// Fit only bins with t ≤ TO (default: up to the last bin). Shorter windows show how the
    /// fit depends on the length of the run.
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub to: Option<Number>,
    /// Hold a parameter at a value instead of fitting it, e.g. `--fix alpha=0.956` (repeat for
    /// several). Names: rho_inf, delta_rho, tau, alpha (ml, kww); rho_inf, rho_0, B, tau
    /// (log); a name applies to the selected laws that have it. Refitting with α (or τ) fixed
    /// at a series of values traces the χ² profile along it.
    #[arg(long = "fix", value_name = "NAME=VALUE", value_parser = parse_fix)]
    pub fix: Vec<FixedParam>,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
}

/// A `--fix NAME=VALUE` of `granular fit`.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedParam {
    /// The parameter's name (as in the fit output).
    pub name: String,
    /// The value it is held at.
    pub value: f64,
}

fn parse_fix(s: &str) -> Result<FixedParam, String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not NAME=VALUE (e.g. alpha=0.9)"))?;
    Ok(FixedParam {
        name: name.trim().to_string(),
        value: finite_number(value)?.value,
    })
}

/// Parses a decimal or `p/q` fraction; refuses NaN and infinities.
pub fn finite_number(s: &str) -> Result<Number, String> {
    let t = s.trim();
    let value = if let Some((p, q)) = t.split_once('/') {
        let p: f64 = p
            .trim()
            .parse()
            .map_err(|_| format!("'{s}' is not a number or fraction"))?;
        let q: f64 = q
            .trim()
            .parse()
            .map_err(|_| format!("'{s}' is not a number or fraction"))?;
        if q == 0.0 {
            return Err(format!("'{s}': division by zero"));
        }
        p / q
    } else {
        t.parse::<f64>()
            .map_err(|_| format!("'{s}' is not a number"))?
    };
    if !value.is_finite() {
        return Err(format!(
            "'{s}' is not finite (NaN and infinities are not allowed)"
        ));
    }
    Ok(Number {
        text: t.to_string(),
        value,
    })
}

/// A finite number > 0.
pub fn positive_number(s: &str) -> Result<Number, String> {
    let n = finite_number(s)?;
    if n.value > 0.0 {
        Ok(n)
    } else {
        Err(format!("{s} is not > 0 (allowed: finite numbers > 0)"))
    }
}

/// A finite number in (0, 1).
pub fn unit_interval_number(s: &str) -> Result<Number, String> {
    let n = finite_number(s)?;
    if n.value > 0.0 && n.value < 1.0 {
        Ok(n)
    } else {
        Err(format!("{s} is outside the allowed range (0, 1)"))
    }
}

/// An integer ≥ 1 (u32).
pub fn positive_u32(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(0) => Err("0 is not allowed (allowed: integers ≥ 1)".into()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("'{s}' is not an integer in 1..={}", u32::MAX)),
    }
}

/// An integer ≥ 1 (u64).
pub fn positive_u64(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(0) => Err("0 is not allowed (allowed: integers ≥ 1)".into()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("'{s}' is not an integer in 1..={}", u64::MAX)),
    }
}

/// `G1:G2@TW` with G1, G2, TW > 0.
pub fn switch(s: &str) -> Result<SwitchArg, String> {
    let bad = || format!("'{s}' is not of the form G1:G2@TW (e.g. 3/2:3/7@1e4)");
    let (gammas, t_w) = s.split_once('@').ok_or_else(bad)?;
    let (from, to) = gammas.split_once(':').ok_or_else(bad)?;
    let from = positive_number(from).map_err(|e| format!("{}: G1 {e}", bad()))?;
    let to = positive_number(to).map_err(|e| format!("{}: G2 {e}", bad()))?;
    let t_w = positive_number(t_w).map_err(|e| format!("{}: TW {e}", bad()))?;
    Ok(SwitchArg { from, to, t_w })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn numbers_fractions_and_switches_parse() {
        assert!((finite_number("3/7").unwrap().value - 3.0 / 7.0).abs() < 1e-16);
        assert!(finite_number("nan").is_err());
        assert!(finite_number("inf").is_err());
        assert!(positive_number("-1").is_err());
        assert!(positive_number("0").is_err());
        assert!(unit_interval_number("1").is_err());
        let s = switch("3/2:3/7@1e4").unwrap();
        assert_eq!((s.from.value, s.t_w.value), (1.5, 1e4));
        for bad in ["3/2:3/7", "3/2@1e4", "a:b@c", "1:0@5", "1:2@-3"] {
            assert!(switch(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn flags_after_the_model_reach_the_run() {
        let cli = Cli::try_parse_from([
            "granular",
            "run",
            "fractional",
            "--gamma",
            "3/7,1",
            "--workers",
            "2",
            "--out",
            "x.mcap",
        ])
        .unwrap();
        let Command::Run(r) = cli.command else {
            panic!()
        };
        assert_eq!(r.common.workers, Some(2));
        let Some(ModelCommand::Fractional(f)) = r.model else {
            panic!()
        };
        assert_eq!(f.gamma.unwrap().len(), 2);
    }
}
