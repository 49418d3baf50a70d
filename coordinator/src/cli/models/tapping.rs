//! `granular run tapping`: flags, the `[tapping]` table, and the sweep of intensity points.
//! Defaults reproduce the thesis's type A runs at ξ = 3 %: N = 1000 disks, 8 replicas, 500
//! taps. Intensities are given in percent of the height, as in the thesis.

use super::contract::{FileNumber, ModelSettings};
use clap::{Args, ValueEnum};
use runfile::domain::input::InputError;
use runfile::domain::input::err;
use runfile::domain::number::Number;
use runfile::domain::number::finite_number;
use runfile::domain::number::positive_number;
use runfile::domain::number::positive_u64;
use serde::Deserialize;
use worker::models::tapping::model::{TapStream, TappingParams, XiSwitch};
use worker::models::tapping::rules::{self, Preset};
use worker::models::tapping::{Powers, TapParameters};
use worker::models::{ModelSpec, PointSpec};

/// Thesis defaults that are not model parameters: the ensemble.
const REPLICAS: u64 = 8;

/// Disk types of the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Deserialize)]
pub enum DiskType {
    /// ε_0 = 0.6, μ = 0.4.
    A,
    /// ε_0 = 0.9, μ = 0.2.
    B,
}

/// `--powers`: how the restitution law's power is computed ([`Powers`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PowersArg {
    /// The same bits on every processor.
    Portable,
    /// The platform's powf (every run before `portable`).
    Libm,
}

/// `--switch X1:X2@T`: ξ = X1 % for taps 1..=T, X2 % after.
#[derive(Debug, Clone, PartialEq)]
pub struct XiSwitchArg {
    /// ξ before, percent.
    pub from: Number,
    /// ξ after, percent.
    pub to: Number,
    /// Tap t_w.
    pub at_tap: u64,
}

fn non_negative_percent(s: &str) -> Result<Number, String> {
    let n = finite_number(s)?;
    if n.value >= 0.0 && n.value <= 100.0 {
        Ok(n)
    } else {
        Err(format!(
            "{s} is outside the allowed range [0, 100] (percent)"
        ))
    }
}

/// Parses `X1:X2@T` (percent, percent, tap ≥ 1).
pub fn xi_switch(s: &str) -> Result<XiSwitchArg, String> {
    let bad = || format!("'{s}' is not of the form X1:X2@T (percent, percent, tap; e.g. 3:0.5@30)");
    let (xis, t) = s.split_once('@').ok_or_else(bad)?;
    let (from, to) = xis.split_once(':').ok_or_else(bad)?;
    let from = non_negative_percent(from).map_err(|e| format!("{}: X1 {e}", bad()))?;
    let to = non_negative_percent(to).map_err(|e| format!("{}: X2 {e}", bad()))?;
    let at_tap = positive_u64(t).map_err(|e| format!("{}: T {e}", bad()))?;
    Ok(XiSwitchArg { from, to, at_tap })
}

/// `granular run tapping`: defaults reproduce the thesis's type A runs at ξ = 3 %.
#[derive(Debug, Args, Clone, Default)]
pub struct TappingArgs {
    /// Number of disks N, ≥ 21: the diameter follows from N·πd²/4 = 0.25, and fewer, larger
    /// disks do not fit the box. Above, the machine's memory bounds it: a replica needs about
    /// 1 KiB per disk in each worker, and a run needing more than the memory is refused
    /// [default: 1000].
    #[arg(long, value_parser = positive_u64)]
    pub disks: Option<u64>,
    /// Disk type of the thesis: A (ε_0 = 0.6, μ = 0.4) or B (ε_0 = 0.9, μ = 0.2) [default: A].
    #[arg(long = "type", value_enum, ignore_case = true)]
    pub disk_type: Option<DiskType>,
    /// Normal restitution ε_0 at v_0, in (0, 1] (overrides --type).
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub eps0: Option<Number>,
    /// Friction coefficient μ ≥ 0 (overrides --type).
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub mu: Option<Number>,
    /// Sticking tangential restitution β_0, in [−1, 1] [default: 0.5].
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub beta0: Option<Number>,
    /// Critical normal speed v_0 > 0 of ε(v) [default: 0.02].
    #[arg(long, value_parser = finite_number, allow_hyphen_values = true)]
    pub v0: Option<Number>,
    /// Tap intensities ξ in percent of the height (≥ 0), comma-separated: a sweep
    /// [default: 3].
    #[arg(long, value_delimiter = ',', value_parser = finite_number, allow_hyphen_values = true)]
    pub xi: Option<Vec<Number>>,
    /// Taps after the initial packing (≥ 1) [default: 500].
    #[arg(long, value_parser = positive_u64)]
    pub taps: Option<u64>,
    /// Replicas per point (≥ 1); a replica is one work unit [default: 8].
    #[arg(long, value_parser = positive_u64)]
    pub replicas: Option<u64>,
    /// Intensity switch X1:X2@T in percent: ξ = X1 for taps 1..=T, X2 after (repeatable; each
    /// adds a point; with switches, --xi points run only if --xi is given).
    #[arg(long = "switch", value_parser = xi_switch, allow_hyphen_values = true)]
    pub switches: Vec<XiSwitchArg>,
    /// Store the disk centres every K taps in the run file (0: never) [default: 0].
    #[arg(long, value_parser = clap::value_parser!(u64))]
    pub snapshot_every: Option<u64>,
    /// Contact cutoff d_c in diameters, in [1, 2], for the coordination number
    /// [default: 1.04].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub cutoff: Option<Number>,
    /// Stopping criterion: upper bound of a disk's speed² (> 0) [default: 1e-4].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub stop_speed2: Option<Number>,
    /// Stopping criterion: collision-rate factor over the system's mean (> 0)
    /// [default: 1000].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub stop_rate_factor: Option<Number>,
    /// Collisions per settle after which the disks still moving are stopped (≥ 1; the
    /// `stopped_by_cap` observable counts them) [default: 10⁸, enough for N ≤ 32000 of type A
    /// at ξ = 3 %; `scripts/bench/bench_tapping_scaling.sh` measures the need].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub max_collisions: Option<u64>,
    /// How the restitution law's power (v/v₀)^(1/5) is computed: portable (the same bits on
    /// every processor, so a realization replays identically anywhere) or libm (the
    /// platform's powf, whose result depends on the processor having FMA: every run before
    /// portable existed) [default: portable]. Not part of the seed.
    #[arg(long, value_enum)]
    pub powers: Option<PowersArg>,
    /// The rules where the engine, the thesis's program and its text differ, all at once:
    /// engine, program or text [default: program, the thesis's program and the preset of the
    /// table-4.2 runs].
    #[arg(long, value_parser = preset)]
    pub rules: Option<Preset>,
    /// One rule NAME=VALUE, over --rules (repeatable); the rules and their values (the first
    /// the default) are listed by `--help`.
    #[arg(long = "rule", value_parser = rule_setting, long_help = rule_help())]
    pub rule: Vec<(String, String)>,
    /// Also record the diagnostic observables per tap (disks stopped while moving, unsupported
    /// disks, collisions by kind); the trajectories and seeds are the same without.
    #[arg(long)]
    pub diagnostics: bool,
    /// Version of the replicas' seed key [default: v2]: `v2` leaves what observes a run out
    /// of it (`--snapshot-every`, `--cutoff`), so the same seed gives the same replicas with
    /// or without snapshots; `v1`, the key of every run before, held them (replays of old
    /// files use their own version).
    #[arg(long, value_parser = tap_stream)]
    pub stream: Option<TapStream>,
}

/// A tapping stream version from its name.
fn tap_stream(s: &str) -> Result<TapStream, String> {
    match s.trim() {
        "v1" | "1" => Ok(TapStream::V1),
        "v2" | "2" => Ok(TapStream::V2),
        _ => Err(format!(
            "`{s}` is not a tapping stream version (allowed: v1, v2)"
        )),
    }
}

/// The long help of `--rule`, from the rules' table.
fn rule_help() -> String {
    let mut help = String::from(
        "One rule NAME=VALUE, over --rules (repeatable). The rules and their values, the first \
         the default:",
    );
    for r in rules::RULES {
        help.push_str(&format!(
            "\n  {}={}: {}",
            r.name.replace('_', "-"),
            r.values.join("|"),
            r.help
        ));
    }
    help
}

fn preset(s: &str) -> Result<Preset, String> {
    Preset::parse(s).ok_or_else(|| format!("'{s}' is not one of {}", Preset::NAMES.join(", ")))
}

/// Parses `NAME=VALUE` of a known rule with one of its values.
fn rule_setting(s: &str) -> Result<(String, String), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not of the form NAME=VALUE (e.g. lift-off=stopped)"))?;
    rules::set_rule(&mut TapParameters::type_a(), name, value)?;
    Ok((name.to_string(), value.to_string()))
}

/// The `[tapping]` table of a config file (the flags' names with `_` for `-`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileTapping {
    disks: Option<u64>,
    #[serde(rename = "type")]
    disk_type: Option<DiskType>,
    eps0: Option<FileNumber>,
    mu: Option<FileNumber>,
    beta0: Option<FileNumber>,
    v0: Option<FileNumber>,
    xi: Option<Vec<FileNumber>>,
    taps: Option<u64>,
    replicas: Option<u64>,
    switch: Option<Vec<String>>,
    snapshot_every: Option<u64>,
    cutoff: Option<FileNumber>,
    stop_speed2: Option<FileNumber>,
    stop_rate_factor: Option<FileNumber>,
    max_collisions: Option<u64>,
    powers: Option<PowersArg>,
    rules: Option<String>,
    rule: Option<Vec<String>>,
    diagnostics: Option<bool>,
    stream: Option<String>,
}

impl ModelSettings for TappingArgs {
    type File = FileTapping;

    fn from_file(f: FileTapping) -> Result<Self, InputError> {
        let num = |v: Option<FileNumber>, name: &str| v.map(|v| v.parse(name)).transpose();
        Ok(TappingArgs {
            disks: f.disks,
            disk_type: f.disk_type,
            eps0: num(f.eps0, "tapping.eps0")?,
            mu: num(f.mu, "tapping.mu")?,
            beta0: num(f.beta0, "tapping.beta0")?,
            v0: num(f.v0, "tapping.v0")?,
            xi: f
                .xi
                .map(|x| x.iter().map(|v| v.parse("tapping.xi")).collect())
                .transpose()?,
            taps: super::contract::count("tapping.taps", f.taps)?,
            replicas: super::contract::count("tapping.replicas", f.replicas)?,
            switches: f
                .switch
                .unwrap_or_default()
                .iter()
                .map(|s| xi_switch(s).map_err(|e| InputError(format!("tapping.switch: {e}"))))
                .collect::<Result<_, _>>()?,
            snapshot_every: f.snapshot_every,
            cutoff: num(f.cutoff, "tapping.cutoff")?,
            stop_speed2: num(f.stop_speed2, "tapping.stop_speed2")?,
            stop_rate_factor: num(f.stop_rate_factor, "tapping.stop_rate_factor")?,
            max_collisions: f.max_collisions,
            powers: f.powers,
            rules: f
                .rules
                .map(|s| preset(&s).map_err(|e| InputError(format!("tapping.rules: {e}"))))
                .transpose()?,
            rule: f
                .rule
                .unwrap_or_default()
                .iter()
                .map(|s| rule_setting(s).map_err(|e| InputError(format!("tapping.rule: {e}"))))
                .collect::<Result<_, _>>()?,
            diagnostics: f.diagnostics.unwrap_or(false),
            stream: f
                .stream
                .map(|s| tap_stream(&s).map_err(|e| InputError(format!("tapping.stream: {e}"))))
                .transpose()?,
        })
    }

    fn overlay(self, file: Self) -> Self {
        let cli = self;
        TappingArgs {
            disks: cli.disks.or(file.disks),
            disk_type: cli.disk_type.or(file.disk_type),
            eps0: cli.eps0.or(file.eps0),
            mu: cli.mu.or(file.mu),
            beta0: cli.beta0.or(file.beta0),
            v0: cli.v0.or(file.v0),
            xi: cli.xi.or(file.xi),
            taps: cli.taps.or(file.taps),
            replicas: cli.replicas.or(file.replicas),
            switches: if cli.switches.is_empty() {
                file.switches
            } else {
                cli.switches
            },
            snapshot_every: cli.snapshot_every.or(file.snapshot_every),
            cutoff: cli.cutoff.or(file.cutoff),
            stop_speed2: cli.stop_speed2.or(file.stop_speed2),
            stop_rate_factor: cli.stop_rate_factor.or(file.stop_rate_factor),
            max_collisions: cli.max_collisions.or(file.max_collisions),
            powers: cli.powers.or(file.powers),
            rules: cli.rules.or(file.rules),
            rule: [file.rule, cli.rule].concat(),
            diagnostics: cli.diagnostics || file.diagnostics,
            stream: cli.stream.or(file.stream),
        }
    }

    fn points(self) -> Result<Vec<PointSpec>, InputError> {
        let a = self;
        let d = TappingParams::default();
        let (kind, mut disks) = match a.disk_type {
            Some(DiskType::B) => ("B", TapParameters::type_b()),
            _ => ("A", TapParameters::type_a()),
        };
        let mut custom = false;
        if let Some(n) = a.disks {
            disks.disks =
                usize::try_from(n).map_err(|_| InputError(format!("--disks {n} is too large")))?;
        }
        if let Some(x) = &a.eps0 {
            disks.eps0 = x.value;
            custom = true;
        }
        if let Some(x) = &a.mu {
            disks.mu = x.value;
            custom = true;
        }
        if let Some(x) = &a.beta0 {
            disks.beta0 = x.value;
            custom = true;
        }
        if let Some(x) = &a.v0 {
            disks.v0 = x.value;
            custom = true;
        }
        if let Some(x) = &a.stop_speed2 {
            disks.stop_speed2 = x.value;
        }
        if let Some(x) = &a.stop_rate_factor {
            disks.stop_rate_factor = x.value;
        }
        if let Some(k) = a.max_collisions {
            disks.max_collisions = k;
        }
        if let Some(p) = a.powers {
            disks.powers = match p {
                PowersArg::Portable => Powers::Portable,
                PowersArg::Libm => Powers::Libm,
            };
        }
        rules::apply_preset(&mut disks, a.rules.unwrap_or(rules::RUN_DEFAULT));
        for (name, value) in &a.rule {
            rules::set_rule(&mut disks, name, value)
                .map_err(|e| InputError(format!("--rule {e}")))?;
        }
        let flag_of = |name: &str| match name {
            "disks" => "--disks",
            "eps0" => "--eps0",
            "mu" => "--mu",
            "beta0" => "--beta0",
            "v0" => "--v0",
            "stop_speed2" => "--stop-speed2",
            "stop_rate_factor" => "--stop-rate-factor",
            "max_collisions" => "--max-collisions",
            _ => "a disk parameter",
        };
        if let Err(e) = disks.validate() {
            let name = match &e {
                worker::models::tapping::TapError::InvalidParameter { name, .. } => flag_of(name),
                _ => "--disks",
            };
            return err(format!("{name}: {e}"));
        }
        let taps = a.taps.unwrap_or(d.taps);
        let replicas = a.replicas.unwrap_or(REPLICAS);
        let snapshot_every = a.snapshot_every.unwrap_or(d.snapshot_every);
        let contact_cutoff = a.cutoff.as_ref().map_or(d.contact_cutoff, |c| c.value);
        let xis_given = a.xi.is_some();
        let xis = a.xi.unwrap_or_else(|| {
            vec![finite_number(&format!("{}", d.xi * 100.0)).expect("a valid default")]
        });
        for x in &xis {
            non_negative_percent(&x.text).map_err(|e| InputError(format!("--xi {e}")))?;
        }
        let mut material = if custom {
            format!(
                "eps0={},mu={},beta0={},v0={}",
                disks.eps0, disks.mu, disks.beta0, disks.v0
            )
        } else {
            format!("type={kind}")
        };
        let rules_label = rules::label(&disks);
        if !rules_label.is_empty() {
            material = format!("{material} {rules_label}");
        }
        let mut raw: Vec<(String, f64, Option<XiSwitch>)> = Vec::new();
        if xis_given || a.switches.is_empty() {
            for x in &xis {
                raw.push((format!("{material} xi={}%", x.text), x.value / 100.0, None));
            }
        }
        for s in &a.switches {
            if s.at_tap >= taps {
                return err(format!(
                    "--switch {}:{}@{}: the switch tap must be below --taps {taps}",
                    s.from.text, s.to.text, s.at_tap
                ));
            }
            raw.push((
                format!(
                    "{material} xi={}%->{}%@{}",
                    s.from.text, s.to.text, s.at_tap
                ),
                s.from.value / 100.0,
                Some(XiSwitch {
                    xi_to: s.to.value / 100.0,
                    at_tap: s.at_tap,
                }),
            ));
        }
        let mut points = Vec::new();
        for (label, xi, switch) in raw {
            if points.iter().any(|p: &PointSpec| p.label == label) {
                return err(format!("parameter point {label} is given twice"));
            }
            let model = ModelSpec::Tapping(TappingParams {
                disks: disks.clone(),
                xi,
                switch,
                taps,
                snapshot_every,
                contact_cutoff,
                diagnostics: a.diagnostics,
                stream: a.stream.unwrap_or_default(),
            });
            model
                .validate(None)
                .map_err(|e| InputError(format!("point {label}: {e}")))?;
            // the model's default; `--checkpoint-every` (a run option) overrides it
            let checkpoint_every = model.default_checkpoint_every();
            points.push(PointSpec {
                label,
                model,
                bins: None,
                realizations: replicas,
                checkpoint_every,
            });
        }
        Ok(points)
    }
}
