//! Command-line types (clap), and their conversion to the operations' options. Parsing of single values (fractions, positive numbers,
//! switches) lives here so that a bad value is reported by clap with the flag's name and exit
//! code 2; cross-field checks happen in [`crate::cli::settings`].

use crate::cli::models::ModelCommand;
use crate::ops::analyze::AnalyzeOptions;
use crate::ops::report::ReportOptions;
use crate::runtime::watchdog::StallLimit;
use clap::{Args, Parser, Subcommand, ValueEnum};
use runfile::domain::fixed::{FixedParam, parse_fix};
use runfile::domain::number::{Number, finite_number, positive_number, positive_u32, positive_u64};
use runfile::domain::shard::{Shard, shard_arg};
use std::path::PathBuf;
use worker::numerics::fit::Law;

/// Exactly reproducible ensembles of granular-compaction models.
///
/// A coordinator splits an ensemble into seeded work units, hands them to worker processes over
/// iceoryx2 shared memory, averages their binned samples exactly, and writes everything to an
/// MCAP file. Any single realization can be replayed from its seed.
#[derive(Debug, Parser)]
#[command(
    name = "granular",
    version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("GRANULAR_REVISION"), ")"),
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
    Analyze(AnalyzeArgs),
    /// Merge the shard files of one run (`run … --shard I/N`) into the run's file: checks they
    /// belong to one run, combines the exact sums, bit-identical to the unsharded run.
    Merge(MergeArgs),
    /// Continue a run whose coordinator was killed: committed units are kept, realizations in
    /// progress continue from their last checkpoint (tapping replicas), the others run again;
    /// the finished file is bit-identical to an uninterrupted run.
    Resume(ResumeArgs),
    /// Every figure and table that fits a run's model (the thesis's figures), as SVG and PNG
    /// with an index.html.
    Report(ReportArgs),
    /// Follow a run file while it is written: per point the realizations done of planned, the
    /// ETA and the current ensemble curve of the main observable with its errors (from the
    /// exact per-unit sums in the file); exits when the run is finished or found killed.
    Watch(WatchArgs),
    /// Print the completion script of a shell for granular (e.g. `granular completions bash >
    /// ~/.local/share/bash-completion/completions/granular`).
    Completions(CompletionsArgs),
    /// Print granular's manual page in roff (e.g. `granular man | man -l -`, or save it as
    /// `granular.1` in a `man1` directory).
    Man,
}

/// `granular completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `granular watch`.
#[derive(Debug, Args)]
pub struct WatchArgs {
    /// The run file (being written by `granular run` or `resume`, killed, or finished).
    pub run: PathBuf,
    /// Seconds between looks at the file.
    #[arg(long, value_name = "SECONDS", default_value = "2", value_parser = positive_number, allow_hyphen_values = true)]
    pub every: Number,
    /// Also write the report's figures of the partial run and an index.html that reloads
    /// itself into this existing directory (its files are replaced at every look).
    #[arg(long, value_name = "DIR")]
    pub html: Option<PathBuf>,
    /// One JSON document per look, one per line, instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Look once and exit.
    #[arg(long)]
    pub once: bool,
}

impl WatchArgs {
    /// The operation's options.
    pub fn options(&self) -> crate::ops::watch::WatchOptions {
        crate::ops::watch::WatchOptions {
            run: self.run.clone(),
            html: self.html.clone(),
            every: self.every.value,
            reports: crate::cli::models::REPORTS,
        }
    }
}

/// `granular analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The packing: a CSV of `x,y,d` rows (header and `#` comments allowed), or a tapping
    /// run's MCAP file (its packing snapshots, stored with `--snapshot-every K`).
    pub input: PathBuf,
    /// MCAP input: analyse only this parameter point (required when the run has several:
    /// points are never pooled).
    #[arg(long, value_name = "P")]
    pub point: Option<u32>,
    /// MCAP input: analyse only this tap.
    #[arg(long)]
    pub tap: Option<u64>,
    /// MCAP input: analyse only this replica.
    #[arg(long)]
    pub replica: Option<u64>,
    /// Contact cutoffs c (contact when the centre distance is ≤ c·d), comma-separated, each
    /// ≥ 1 [default: 1.02,1.04,1.06].
    #[arg(long, value_delimiter = ',', value_parser = finite_number, allow_hyphen_values = true)]
    pub cutoff: Option<Vec<Number>>,
    /// The box: walls at x = 0 and x = W, floor at y = 0; disks must lie inside it, and the
    /// figure shows it [default: no walls].
    #[arg(long, value_name = "W", value_parser = positive_number, allow_hyphen_values = true)]
    pub box_width: Option<Number>,
    /// Relative overlap allowed between disks: pairs closer than (1 − TOL)·d are refused
    /// [default: 1e-6; measured positions need more, e.g. 0.05].
    #[arg(long, value_name = "TOL", value_parser = finite_number, allow_hyphen_values = true)]
    pub overlap_tolerance: Option<Number>,
    /// Machine-readable output: summaries and per-cell, per-triangle, per-disk data.
    #[arg(long)]
    pub json: bool,
    /// Write the tessellation figure, P(ζ) and P(v) charts and distributions.csv into this
    /// (existing) directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite files in --out.
    #[arg(long)]
    pub force: bool,
}

impl AnalyzeArgs {
    /// The operation's options.
    pub fn options(&self) -> AnalyzeOptions {
        AnalyzeOptions {
            input: self.input.clone(),
            point: self.point,
            tap: self.tap,
            replica: self.replica,
            cutoff: self.cutoff.clone(),
            box_width: self.box_width.clone(),
            overlap_tolerance: self.overlap_tolerance.clone(),
            out: self.out.clone(),
            force: self.force,
        }
    }
}

/// `granular report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The run file (from `granular run`). Several rsa run files are pooled into one report
    /// (chapter 9 compares sweeps that need runs of different lengths).
    #[arg(required = true, num_args = 1..)]
    pub runs: Vec<PathBuf>,
    /// Directory to write the figures (SVG and PNG) and `index.html` into (created if missing,
    /// once the runs have been read).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite files already in --out.
    #[arg(long)]
    pub force: bool,
    /// Print what was written as one JSON document (directory, index page, files, wall time).
    #[arg(long)]
    pub json: bool,
}

impl ReportArgs {
    /// The operation's options.
    pub fn options(&self) -> ReportOptions {
        ReportOptions {
            runs: self.runs.clone(),
            out: self.out.clone(),
            force: self.force,
            reports: crate::cli::models::REPORTS,
        }
    }
}

/// `granular resume`.
#[derive(Debug, Args)]
pub struct ResumeArgs {
    /// The killed run's file (finished in place).
    pub run: PathBuf,
    /// No progress bar even on a terminal.
    #[arg(long)]
    pub quiet: bool,
    /// The stall limit (its help is [`STALL_HELP`]).
    #[arg(long, value_name = "SECONDS|auto|off", default_value = "auto", help = STALL_HELP)]
    pub stall_timeout: StallLimit,
    /// Also print the timing report (always stored in the file's `timing` metadata).
    #[arg(long)]
    pub timing: bool,
    /// Print what was written as one JSON document instead of the tables.
    #[arg(long)]
    pub json: bool,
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
    /// Also print the timing report (wall and kernel time, latencies, ingest rate, memory;
    /// always stored in the file's `timing` metadata).
    #[arg(long, global = true)]
    pub timing: bool,
    /// Print what was written as one JSON document (file, points, realizations, state, wall
    /// time, timing) instead of the tables.
    #[arg(long, global = true)]
    pub json: bool,
    /// Checkpoint every K steps (0: never): a tapping replica every K taps (default 20); a
    /// unit of fractional or RSA realizations, which run whole, every K realizations
    /// (default 0: a unit is short). A dead worker's unit, or a killed coordinator's
    /// (`granular resume`), continues from its last checkpoint; results do not depend on K.
    #[arg(long, global = true, value_name = "K")]
    pub checkpoint_every: Option<u64>,
    /// Run only shard I of N (0 ≤ I < N): per point, the I-th of N contiguous blocks of its
    /// realizations, with the seeds they have in the whole run; `granular merge` combines the
    /// N shard files into the whole run, bit for bit.
    #[arg(long, global = true, value_name = "I/N", value_parser = shard_arg, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
    /// Stop at a target precision: per point, add units in realization order until the
    /// largest standard error over the bins of the target observable is ≤ S; the point's
    /// realizations (`--realizations`, `--lattices`, `--replicas`) are then a cap. The result
    /// depends only on the seed, S, the cap and the unit size [default unit size: cap/100,
    /// whatever the workers]. Not with --shard.
    #[arg(long, global = true, value_name = "S", value_parser = positive_number, allow_hyphen_values = true)]
    pub target_sem: Option<Number>,
    /// Stop at a target precision of the fitted relaxation law: per point, add units in
    /// realization order until the Mittag-Leffler law fitted to the target observable's
    /// ensemble has every named parameter determined (not undetermined, not on a bound) with
    /// a 68 % jackknife interval no wider than asked, e.g. `tau=10%,alpha=0.02` (half-widths, `%`:
    /// of the estimate; names rho_inf, delta_rho, tau, alpha; optional window `from=T`,
    /// `to=T`). As --target-sem: the realizations are a cap, the result depends only on the
    /// seed, the target, the cap and the unit size. Not with --target-sem or --shard.
    #[arg(long, global = true, value_name = "SPEC", allow_hyphen_values = true)]
    pub target_fit: Option<String>,
    /// The observable of --target-sem or --target-fit [default: the model's first relaxing
    /// one: `density` (fractional, tapping), `coverage` (rsa)].
    #[arg(long, global = true, value_name = "NAME")]
    pub target_observable: Option<String>,
    /// The stall limit (its help is [`STALL_HELP`]).
    #[arg(long, global = true, value_name = "SECONDS|auto|off", default_value = "auto", help = STALL_HELP)]
    pub stall_timeout: StallLimit,
}

/// The help of `--stall-timeout` (`run` and `resume`).
const STALL_HELP: &str = "Kill and replace a worker that holds work and sends nothing (no \
sample, checkpoint or request) for this long; its unit continues from its last checkpoint on \
another worker, and the results are those of an uninterrupted run. `auto`: once the run has a \
pace (a worker's first sample after a silence), max(600 s, 20 × the longest silence before a \
sample seen so far), doubled after each stall; `off`: wait forever.";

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
    /// Print what was written as one JSON document (file, shards merged and missing, wall
    /// time) instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// `granular inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The run file.
    pub run: PathBuf,
    /// Machine-readable output: {"config": …, "points": [{point, label, observable, axis_name,
    /// axis, mean, sem, n}]} (the same as `--format json`).
    #[arg(long)]
    pub json: bool,
    /// Only the curves of point P (as listed by `inspect`).
    #[arg(long, value_name = "P")]
    pub point: Option<u32>,
    /// Only the curves of this observable (e.g. `density`, `coverage`, `global_density`).
    #[arg(long, value_name = "NAME")]
    pub observable: Option<String>,
    /// `table` (the run, then its curves, means to the digits their errors support), `csv`
    /// (one row per point, observable and bin: point,label,observable,axis_name,axis,mean,sem,n
    /// at full precision, empty where not finite) or `json` [default: table].
    #[arg(long, value_enum)]
    pub format: Option<InspectFormat>,
}

/// What `inspect` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InspectFormat {
    /// The run and its curves, for reading.
    Table,
    /// One row per point, observable and bin.
    Csv,
    /// The `inspect --json` document.
    Json,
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
    /// Also store a snapshot of the packing every K taps (and of the last) while replaying,
    /// printed with `--json`: a look at a realization of a run made without snapshots (tapping
    /// runs of stream v2, whose seed does not hold them).
    #[arg(long, value_name = "K", value_parser = positive_u64)]
    pub snapshot_every: Option<u64>,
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

impl LawArg {
    /// The laws `--law` selects.
    pub fn laws(self) -> Vec<Law> {
        match self {
            LawArg::Ml => vec![Law::MittagLeffler],
            LawArg::Kww => vec![Law::Kww],
            LawArg::Log => vec![Law::InverseLog],
            LawArg::All => vec![Law::MittagLeffler, Law::Kww, Law::InverseLog],
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use runfile::domain::number::unit_interval_number;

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
        use crate::cli::models::fractional::switch;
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
