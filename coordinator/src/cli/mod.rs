//! The CLI layer: each subcommand is one function from parsed arguments to an exit code that
//! calls the library and prints what it returns. This is the only module that prints results
//! (stdout) and errors; the library returns values and typed errors (progress goes to stderr
//! through the bar and `tracing`). `main` is a thin wrapper around [`main_with_args`].

pub mod args;
pub mod error;
pub mod models;
pub mod reference;
pub mod settings;

use crate::cli::args::Cli;
use crate::cli::args::Command;
use crate::cli::args::FitArgs;
use crate::cli::args::InspectArgs;
use crate::cli::args::MergeArgs;
use crate::cli::args::MlArgs;
use crate::cli::args::ReplayArgs;
use crate::cli::args::RunArgs;
use crate::ops::execution::RunSettings;
use runfile::domain::input::InputError;
use std::io::IsTerminal;
use std::process::ExitCode;

pub use crate::cli::error::AppError;
pub use crate::cli::error::EXIT_FAILURE;
pub use crate::cli::error::EXIT_INPUT;

fn init_tracing(verbose: u8) {
    let default = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(colours(
            std::io::stderr().is_terminal(),
            std::env::var_os("NO_COLOR"),
        ))
        .try_init();
    iceoryx2::prelude::set_log_level(if verbose >= 3 {
        iceoryx2::prelude::LogLevel::Info
    } else {
        iceoryx2::prelude::LogLevel::Error
    });
}

/// Whether log lines carry ANSI colours: only on a terminal, and not when `NO_COLOR` is set to
/// anything but the empty string (<https://no-color.org>).
fn colours(terminal: bool, no_color: Option<std::ffi::OsString>) -> bool {
    terminal && no_color.is_none_or(|v| v.is_empty())
}

/// Parses `args` and runs the subcommand.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match parse(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            if let Some(hint) = model_flag_hint(&e) {
                eprintln!("\n{hint}");
            }
            return ExitCode::from(if e.use_stderr() { EXIT_INPUT } else { 0 });
        }
    };
    init_tracing(cli.verbose);
    let result = match cli.command {
        Command::Run(a) => cmd_run(a),
        Command::Inspect(a) => cmd_inspect(a),
        Command::Replay(a) => cmd_replay(a),
        Command::Ml(a) => cmd_ml(a),
        Command::Fit(a) => cmd_fit(a),
        Command::Analyze(a) => cmd_analyze(a),
        Command::Merge(a) => cmd_merge(a),
        Command::Resume(a) => cmd_resume(a),
        Command::Report(a) => cmd_report(a),
        Command::Watch(a) => cmd_watch(a),
        Command::Completions(a) => cmd_completions(&a).map(|()| ExitCode::SUCCESS),
        Command::Man => cmd_man().map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        // the reader went away (`| head`): what it wanted it has
        Err(AppError::Stdout(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// The command line parsed by [`command`]'s definitions.
fn parse<I, T>(args: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    use clap::FromArgMatches;
    let mut matches = command().try_get_matches_from(args)?;
    Cli::from_arg_matches_mut(&mut matches)
}

/// The clap definitions, every subcommand taking negative numbers as values: `--realizations
/// -1` is then refused by the flag's own check, which names the flag ("--realizations: -1 is
/// not ≥ 1"), not as "unexpected argument '-1'".
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    fn negatives(c: clap::Command) -> clap::Command {
        let names: Vec<String> = c
            .get_subcommands()
            .map(|s| s.get_name().to_string())
            .collect();
        let mut c = c.allow_negative_numbers(true);
        for n in names {
            c = c.mut_subcommand(n, negatives);
        }
        c
    }
    negatives(Cli::command())
}

/// For a flag of a model given where `granular run` does not take it (`granular run --config
/// FILE --disks 50`: model flags belong to the model's subcommand), which model has it and
/// where it goes.
fn model_flag_hint(e: &clap::Error) -> Option<String> {
    use clap::CommandFactory;
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() != ErrorKind::UnknownArgument {
        return None;
    }
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return None;
    };
    let long = arg.strip_prefix("--")?.split('=').next()?;
    let cli = Cli::command();
    let run = cli.find_subcommand("run")?;
    let models: Vec<&str> = run
        .get_subcommands()
        .filter(|m| m.get_arguments().any(|a| a.get_long() == Some(long)))
        .map(|m| m.get_name())
        .collect();
    let first = models.first()?;
    Some(format!(
        "hint: --{long} is a flag of `granular run {}`: a model's flags go after its name, also \
         with --config (e.g. `granular run {first} --config FILE.toml --{long} …`; the name must \
         agree with the file's `model`)",
        models.join("` / `granular run ")
    ))
}

/// `granular completions SHELL`: the shell's completion script, from the clap definitions.
fn cmd_completions(a: &args::CompletionsArgs) -> Result<(), AppError> {
    use clap::CommandFactory;
    let mut out = Vec::new();
    clap_complete::generate(a.shell, &mut Cli::command(), "granular", &mut out);
    emit(String::from_utf8_lossy(&out))
}

/// `granular man`: the manual page (roff), from the clap definitions.
fn cmd_man() -> Result<(), AppError> {
    use clap::CommandFactory;
    let mut out = Vec::new();
    clap_mangen::Man::new(Cli::command())
        .render(&mut out)
        .map_err(AppError::Stdout)?;
    emit(String::from_utf8_lossy(&out))
}

/// Writes `text` to standard output: every result the CLI prints goes through here, so a
/// closed or full stdout is an error ([`AppError::Stdout`]), never a panic.
fn emit(text: impl std::fmt::Display) -> Result<(), AppError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    write!(out, "{text}")
        .and_then(|()| out.flush())
        .map_err(AppError::Stdout)
}

fn worker_exe() -> Result<std::path::PathBuf, AppError> {
    if let Some(p) = std::env::var_os("GRANULAR_WORKER") {
        return Ok(p.into());
    }
    let me = std::env::current_exe().map_err(AppError::CurrentExe)?;
    let exe = me.with_file_name("granular-worker");
    if !exe.exists() {
        return Err(AppError::NoWorker(exe));
    }
    Ok(exe)
}

struct Bar(Option<indicatif::ProgressBar>);

/// Bar positions per realization: a realization in progress moves the bar (and its ETA).
const BAR_STEPS: u64 = 1000;

impl crate::runtime::run_loop::Progress for Bar {
    fn update(&mut self, done: f64, total: u64) {
        if let Some(b) = &self.0 {
            b.set_length(total.saturating_mul(BAR_STEPS));
            b.set_position((done * BAR_STEPS as f64) as u64);
            b.set_message(format!("{done:.1}/{total} realizations"));
        }
    }
    fn finish(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}

fn progress_bar(quiet: bool) -> Bar {
    if quiet || !std::io::stderr().is_terminal() {
        return Bar(None);
    }
    let b = indicatif::ProgressBar::new(0);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {msg}  ETA {eta}",
        )
        .expect("valid template"),
    );
    Bar(Some(b))
}

fn cmd_run(args: RunArgs) -> Result<ExitCode, AppError> {
    let (timing, json) = (args.common.timing, args.common.json);
    let settings: RunSettings = crate::cli::settings::resolve(args)?;
    let exe = worker_exe()?;
    let outcome = crate::ops::run::execute(&settings, exe, &mut progress_bar(settings.quiet))?;
    emit_run(&outcome, &settings.out, timing, json)
}

/// What `run` and `resume` print: the tables (and with `--timing` the timing report), then
/// the file's path as the last line; or with `--json` one [`crate::ops::execution::RunDone`].
fn emit_run(
    outcome: &crate::ops::execution::Executed,
    path: &std::path::Path,
    timing: bool,
    json: bool,
) -> Result<ExitCode, AppError> {
    if json {
        emit(format_args!(
            "{}\n",
            serde_json::to_string_pretty(&outcome.document)?
        ))?;
        return Ok(ExitCode::SUCCESS);
    }
    emit(&outcome.summary)?;
    if timing {
        emit(outcome.timing_text())?;
    }
    emit(format_args!("{}\n", path.display()))?;
    Ok(ExitCode::SUCCESS)
}

fn cmd_resume(args: crate::cli::args::ResumeArgs) -> Result<ExitCode, AppError> {
    let exe = worker_exe()?;
    let outcome = crate::ops::resume::resume(
        &args.run,
        exe,
        args.quiet,
        args.stall_timeout,
        &mut progress_bar(args.quiet),
    )?;
    emit_run(&outcome, &args.run, args.timing, args.json)
}

fn cmd_inspect(args: InspectArgs) -> Result<ExitCode, AppError> {
    use crate::cli::args::InspectFormat;
    let mut view = runfile::view::RunView::open(&args.run)?;
    crate::ops::inspect::select(&mut view, args.point, args.observable.as_deref())?;
    let format = match (args.json, args.format) {
        (true, Some(f)) if f != InspectFormat::Json => {
            return Err(InputError(
                "--json and --format table/csv ask for different outputs: give one".into(),
            )
            .into());
        }
        (true, _) => InspectFormat::Json,
        (false, f) => f.unwrap_or(InspectFormat::Table),
    };
    match format {
        InspectFormat::Json => emit(format_args!(
            "{}\n",
            serde_json::to_string_pretty(&crate::ops::inspect::document(&view))?
        ))?,
        InspectFormat::Csv => emit(crate::ops::inspect::csv(&view))?,
        InspectFormat::Table => emit(crate::ops::inspect::describe(&view, &args.run))?,
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_replay(args: ReplayArgs) -> Result<ExitCode, AppError> {
    let view = runfile::view::RunView::open(&args.run)?;
    let replay = crate::ops::replay::replay(
        &view,
        args.point,
        args.realization,
        args.steps,
        args.snapshot_every,
    )?;
    if args.json {
        emit(format_args!(
            "{}\n",
            serde_json::to_string_pretty(&replay.document())?
        ))?;
    } else {
        emit(replay.describe())?;
    }
    if replay.matches() {
        Ok(ExitCode::SUCCESS)
    } else {
        match replay.digest {
            Some(d) => eprintln!(
                "error: digest mismatch: file has {:016x}, replay gives {d:016x}",
                replay.logged
            ),
            None => eprintln!(
                "error: the first {} steps differ from the file: {}",
                replay.steps.unwrap_or(0),
                replay
                    .mismatches
                    .iter()
                    .take(5)
                    .cloned()
                    .chain(
                        (replay.mismatches.len() > 5)
                            .then(|| format!("and {} more", replay.mismatches.len() - 5))
                    )
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        }
        Ok(ExitCode::from(EXIT_FAILURE))
    }
}

fn cmd_ml(args: MlArgs) -> Result<ExitCode, AppError> {
    let xs: Vec<(f64, &str)> = args.x.iter().map(|x| (x.value, x.text.as_str())).collect();
    let doc = crate::ops::ml::evaluate((args.alpha.value, &args.alpha.text), &xs)?;
    if args.json {
        emit(format_args!("{}\n", serde_json::to_string(&doc)?))?;
    } else {
        emit(format_args!(
            "{:>24} {:>24}\n",
            "x",
            format!("E_{}(-x)", doc.alpha)
        ))?;
        for v in &doc.values {
            emit(format_args!("{:>24.16e} {:>24.16e}\n", v.x, v.value))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_fit(args: FitArgs) -> Result<ExitCode, AppError> {
    let from = args.from.map(|f| f.value).unwrap_or(0.0);
    let to = args.to.map(|t| t.value).unwrap_or(f64::INFINITY);
    let laws = args.law.laws();
    let options = crate::ops::fit::law_options(&laws, (from, to), &args.fix)?;
    let view = runfile::view::RunView::open(&args.run)?;
    crate::ops::fit::check_fittable(&view, &args.run, (from, to))?;
    let laws: Vec<_> = laws.into_iter().zip(options).collect();
    let results = crate::ops::fit::fit_run(&view, &laws);
    if args.json {
        let docs = crate::ops::fit::documents(&results, view.partial());
        emit(format_args!("{}\n", serde_json::to_string_pretty(&docs)?))?;
    } else {
        let state = view.state_line(&args.run);
        if !state.is_empty() {
            emit(format_args!("{state}\n"))?;
        }
        emit(crate::ops::fit::describe(&results, (from, to)))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_analyze(args: crate::cli::args::AnalyzeArgs) -> Result<ExitCode, AppError> {
    let report = crate::ops::analyze::analyze(&args.options())?;
    if args.json {
        emit(format_args!("{}\n", serde_json::to_string(&report)?))?;
    } else {
        for t in &report.taps {
            emit(crate::ops::analyze::describe(t))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_merge(args: MergeArgs) -> Result<ExitCode, AppError> {
    let started = std::time::Instant::now();
    let merged = crate::ops::merge::merge(&args.shards, &args.out, args.force, args.allow_partial)?;
    if args.json {
        let doc = merged.document(&args.out, started.elapsed().as_secs_f64());
        emit(format_args!("{}\n", serde_json::to_string_pretty(&doc)?))?;
        return Ok(ExitCode::SUCCESS);
    }
    emit(&merged.summary)?;
    if !merged.missing.is_empty() {
        eprintln!(
            "warning: PARTIAL merge: shard{} {} missing; the file is marked partial",
            if merged.missing.len() == 1 { "" } else { "s" },
            merged
                .missing
                .iter()
                .map(|s| format!("{}/{}", s.index, s.count))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    emit(format_args!(
        "merged {} shard{} into {}\n",
        merged.shards.len(),
        if merged.shards.len() == 1 { "" } else { "s" },
        args.out.display()
    ))?;
    Ok(ExitCode::SUCCESS)
}

fn cmd_report(args: crate::cli::args::ReportArgs) -> Result<ExitCode, AppError> {
    let written = crate::ops::report::report(&args.options())?;
    if args.json {
        emit(format_args!(
            "{}\n",
            serde_json::to_string_pretty(&written)?
        ))?;
        return Ok(ExitCode::SUCCESS);
    }
    emit(format_args!(
        "{} figures (SVG and PNG) and index.html in {}\n",
        written.figures,
        args.out.display()
    ))?;
    emit(format_args!("{}\n", written.index.display()))?;
    Ok(ExitCode::SUCCESS)
}

fn cmd_watch(args: crate::cli::args::WatchArgs) -> Result<ExitCode, AppError> {
    use crate::ops::watch::RunState;
    let mut watcher = crate::ops::watch::Watcher::new(args.options())?;
    let terminal = std::io::stdout().is_terminal() && !args.json;
    loop {
        let look = watcher.look()?;
        let d = &look.document;
        if args.json {
            emit(format_args!("{}\n", serde_json::to_string(d)?))?;
        } else {
            if terminal {
                // clear the screen: one look at a time
                emit("\x1b[2J\x1b[H")?;
            }
            emit(crate::ops::watch::describe(d))?;
            if !terminal {
                emit("\n")?;
            }
        }
        if d.state != RunState::Running || args.once {
            return Ok(ExitCode::SUCCESS);
        }
        std::thread::sleep(std::time::Duration::from_secs_f64(args.every.value));
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn colours_only_on_a_terminal_without_no_color() {
        use super::colours;
        assert!(colours(true, None));
        assert!(colours(true, Some("".into())));
        assert!(!colours(true, Some("1".into())));
        assert!(!colours(false, None));
    }
}
