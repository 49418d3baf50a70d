//! `granular run fractional`: flags, the `[fractional]` table, and the sweep of γ (and
//! switch) points. Defaults reproduce the thesis's figure 8.2.2.

use super::contract::{FileNumber, ModelSettings, positive, stream_version, validated};
use clap::{Args, ValueEnum};
use proto::LogBins;
use runfile::domain::input::InputError;
use runfile::domain::input::err;
use runfile::domain::number::Number;
use runfile::domain::number::positive_number;
use runfile::domain::number::positive_u32;
use runfile::domain::number::positive_u64;
use runfile::domain::number::unit_interval_number;
use serde::Deserialize;
use worker::models::fractional::{
    Estimator, FractionalParams, StreamVersion, Switch, THESIS_GAMMAS, alpha_of_gamma,
    relaxation_time,
};
use worker::models::{ModelSpec, PointSpec};
use worker::numerics::mittag_leffler::ml_neg;

/// Thesis defaults that are not model parameters: the ensemble and its bins.
const REALIZATIONS: u64 = 10_000;
const BINS: u32 = 500;
const T_MIN: &str = "1";

/// Estimators of a realization's value in a time bin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorArg {
    /// ρ at the bin's geometric centre (its mean is exactly the Mittag-Leffler law).
    Point,
    /// Mean of ρ at the event times inside the bin, as the thesis's program (biased).
    Thesis,
}

/// `granular run fractional`: defaults reproduce the thesis's figure 8.2.2.
#[derive(Debug, Args, Clone, Default)]
pub struct FractionalArgs {
    /// Control parameters γ = p_ud/p_du (> 0), comma-separated; fractions allowed
    /// [default: 3/7,2/3,1,3/2, i.e. α = 0.3, 0.4, 0.5, 0.6].
    #[arg(long, value_delimiter = ',', value_parser = positive_number, allow_hyphen_values = true)]
    pub gamma: Option<Vec<Number>>,
    /// Number of objects N (≥ 1) [default: 100].
    #[arg(long, value_parser = positive_u32)]
    pub objects: Option<u32>,
    /// Length ratio a/b = ρ_u/ρ_d, in (0, 1); fractions allowed [default: 1/3].
    #[arg(long, value_parser = unit_interval_number, allow_hyphen_values = true)]
    pub ratio: Option<Number>,
    /// Total fractional rate ω (> 0) [default: 0.01].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub omega: Option<Number>,
    /// Realizations per parameter point (≥ 1) [default: 10000].
    #[arg(long, value_parser = positive_u64)]
    pub realizations: Option<u64>,
    /// Log-spaced time bins (≥ 1) [default: 500].
    #[arg(long, value_parser = positive_u32)]
    pub bins: Option<u32>,
    /// Left edge of the first bin (> 0) [default: 1].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub t_min: Option<Number>,
    /// Right edge of the last bin (> t-min) [default: for each point, the smallest t at which
    /// its exact mean has done 99 % of its relaxation, E_α(−(t/τ_r)^α) ≤ 0.01].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub t_max: Option<Number>,
    /// Estimator of a realization's value in a bin [default: point].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Intensity switch G1:G2@TW: γ = G1 until t_w, G2 after (repeatable; each adds a point;
    /// with switches, --gamma points are run only if --gamma is given).
    #[arg(long = "switch", value_parser = switch, allow_hyphen_values = true)]
    pub switches: Vec<SwitchArg>,
    /// Version of the realizations' random streams: 2 (ChaCha8, two words per step: the
    /// default run in 0.57× the time of version 1) or 1 (ChaCha20, three words per step: every
    /// run before version 2, to repeat one) [default: 2].
    #[arg(long, value_parser = stream_version::<StreamVersion>)]
    pub stream: Option<StreamVersion>,
}

/// The `[fractional]` table of a config file (the flags' names with `_` for `-`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileFractional {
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
    stream: Option<StreamVersion>,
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

impl ModelSettings for FractionalArgs {
    type File = FileFractional;

    fn from_file(f: FileFractional) -> Result<Self, InputError> {
        let num = |v: Option<FileNumber>, name: &str| v.map(|v| v.parse(name)).transpose();
        Ok(FractionalArgs {
            gamma: f
                .gamma
                .map(|g| g.iter().map(|v| v.parse("fractional.gamma")).collect())
                .transpose()?,
            objects: f.objects,
            ratio: num(f.ratio, "fractional.ratio")?,
            omega: num(f.omega, "fractional.omega")?,
            realizations: super::contract::count("fractional.realizations", f.realizations)?,
            bins: f.bins,
            t_min: num(f.t_min, "fractional.t_min")?,
            t_max: num(f.t_max, "fractional.t_max")?,
            estimator: f.estimator,
            switches: f
                .switch
                .unwrap_or_default()
                .iter()
                .map(|s| switch(s).map_err(|e| InputError(format!("fractional.switch: {e}"))))
                .collect::<Result<_, _>>()?,
            stream: f.stream,
        })
    }

    fn overlay(self, file: Self) -> Self {
        let cli = self;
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
            stream: cli.stream.or(file.stream),
        }
    }

    fn points(self) -> Result<Vec<PointSpec>, InputError> {
        let a = self;
        let d = FractionalParams::default();
        let objects = a.objects.unwrap_or(d.objects);
        let ratio = a.ratio.map(|r| r.value).unwrap_or(d.ratio);
        if !(ratio > 0.0 && ratio < 1.0) {
            return err(format!(
                "--ratio {ratio} is outside the allowed range (0, 1)"
            ));
        }
        let omega = positive(
            "--omega",
            a.omega.unwrap_or(Number {
                text: d.omega.to_string(),
                value: d.omega,
            }),
        )?;
        let realizations = a.realizations.unwrap_or(REALIZATIONS);
        let bins = a.bins.unwrap_or(BINS);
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
            a.t_min
                .unwrap_or_else(|| positive_number(T_MIN).expect("a valid default")),
        )?;
        let t_max = a.t_max.map(|t| positive("--t-max", t)).transpose()?;
        let estimator = match a.estimator {
            None => d.estimator,
            Some(EstimatorArg::Point) => Estimator::Point,
            Some(EstimatorArg::Thesis) => Estimator::Thesis,
        };
        let gammas_given = a.gamma.is_some();
        let gammas = a.gamma.unwrap_or_else(|| {
            THESIS_GAMMAS
                .iter()
                .map(|g| positive_number(g).expect("a valid default"))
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
                        relaxation_done_time(
                            omega.value,
                            alpha_of_gamma(g),
                            DEFAULT_RELAXATION_LEFT,
                        )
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
            specs.push(validated(PointSpec {
                label,
                model: ModelSpec::Fractional(FractionalParams {
                    objects,
                    ratio,
                    omega: omega.value,
                    gamma,
                    switch,
                    estimator,
                    stream: a.stream.unwrap_or(d.stream),
                }),
                bins: Some(LogBins {
                    t_min: t_min.value,
                    t_max: end,
                    count: bins,
                }),
                realizations,
                // realizations run whole (about a millisecond each)
                checkpoint_every: 0,
            })?);
        }
        Ok(specs)
    }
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
