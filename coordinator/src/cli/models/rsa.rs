//! `granular run rsa`: flags, the `[rsa]` table, and the sweep of protocol points. Defaults
//! reproduce the thesis's chapter-9 ensembles.

use super::contract::{FileNumber, ModelSettings, positive, stream_version};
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
use worker::models::rsa::{Algorithm, Convention, RsaParams, StreamVersion};
use worker::models::{ModelSpec, PointSpec};

/// Thesis defaults that are not model parameters: the ensemble and its bins.
const LATTICES: u64 = 100;
const BINS: u32 = 200;
const T_MIN: &str = "0.01";
const T_MAX: &str = "100000";

/// Algorithms of the RSA model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlgorithmArg {
    /// Attempt by attempt (the reference).
    Literal,
    /// Rejection-free, exact in distribution.
    Fast,
}

/// Conventions of the RSA model's elementary step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConventionArg {
    /// The rules the thesis's numbers follow: adsorption at an empty site tries the other
    /// direction when the first neighbour is occupied; each dimer leaves at rate P_des.
    Thesis,
    /// The thesis's algorithm paragraph to the letter: one direction per attempt; either
    /// covered site may be picked, so each dimer leaves at rate 2·P_des.
    Text,
}

/// `granular run rsa`: defaults reproduce the thesis's chapter 9 ensembles.
#[derive(Debug, Args, Clone, Default)]
pub struct RsaArgs {
    /// Lattice sites L (≥ 3) [default: 100000].
    #[arg(long, value_parser = positive_u64)]
    pub lattice: Option<u64>,
    /// Lattices per protocol (≥ 1) [default: 100].
    #[arg(long, value_parser = positive_u64)]
    pub lattices: Option<u64>,
    /// Desorption protocol (repeatable: a sweep): const:P, step:P0..P1/DP@DT,
    /// linear:P0..P1@T1+DT, density [default: const:0.01].
    #[arg(long, allow_hyphen_values = true)]
    pub protocol: Vec<String>,
    /// Coverage whose first passage starts a stepwise protocol's steps and switches the
    /// density-controlled protocol to P_min(θ) [default: 0.88].
    #[arg(long, value_parser = unit_interval_number, allow_hyphen_values = true)]
    pub theta_start: Option<Number>,
    /// Log-spaced time bins (≥ 1) [default: 200].
    #[arg(long, value_parser = positive_u32)]
    pub bins: Option<u32>,
    /// Left edge of the first bin (> 0) [default: 0.01].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub t_min: Option<Number>,
    /// End of the run, in attempts per site (> t-min) [default: 100000].
    #[arg(long, value_parser = positive_number, allow_hyphen_values = true)]
    pub t_max: Option<Number>,
    /// Algorithm [default: fast].
    #[arg(long, value_enum)]
    pub algorithm: Option<AlgorithmArg>,
    /// Rules of the elementary step [default: thesis].
    #[arg(long, value_enum)]
    pub convention: Option<ConventionArg>,
    /// Version of the fast algorithm's random stream: 2 (ChaCha8, no logarithm per event:
    /// the default) or 1 (ChaCha20: every run before version 2, to repeat one); `literal` has
    /// one stream [default: 2].
    #[arg(long, value_parser = stream_version::<StreamVersion>)]
    pub stream: Option<StreamVersion>,
}

/// The `[rsa]` table of a config file (the flags' names with `_` for `-`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRsa {
    lattice: Option<u64>,
    lattices: Option<u64>,
    protocol: Option<Vec<String>>,
    theta_start: Option<FileNumber>,
    bins: Option<u32>,
    t_min: Option<FileNumber>,
    t_max: Option<FileNumber>,
    algorithm: Option<AlgorithmArg>,
    convention: Option<ConventionArg>,
    stream: Option<StreamVersion>,
}

impl ModelSettings for RsaArgs {
    type File = FileRsa;

    fn from_file(f: FileRsa) -> Result<Self, InputError> {
        let num = |v: Option<FileNumber>, name: &str| v.map(|v| v.parse(name)).transpose();
        Ok(RsaArgs {
            lattice: f.lattice,
            lattices: super::contract::count("rsa.lattices", f.lattices)?,
            protocol: f.protocol.unwrap_or_default(),
            theta_start: num(f.theta_start, "rsa.theta_start")?,
            bins: f.bins,
            t_min: num(f.t_min, "rsa.t_min")?,
            t_max: num(f.t_max, "rsa.t_max")?,
            algorithm: f.algorithm,
            convention: f.convention,
            stream: f.stream,
        })
    }

    fn overlay(self, file: Self) -> Self {
        let cli = self;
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
            convention: cli.convention.or(file.convention),
            stream: cli.stream.or(file.stream),
        }
    }

    fn points(self) -> Result<Vec<PointSpec>, InputError> {
        let a = self;
        let d = RsaParams::default();
        let lattice = a.lattice.unwrap_or(d.lattice);
        let lattices = a.lattices.unwrap_or(LATTICES);
        let t_min = positive(
            "--t-min",
            a.t_min
                .unwrap_or_else(|| positive_number(T_MIN).expect("a valid default")),
        )?;
        let t_max = positive(
            "--t-max",
            a.t_max
                .unwrap_or_else(|| positive_number(T_MAX).expect("a valid default")),
        )?;
        if !(t_min.value < t_max.value) {
            return err(format!(
                "--t-min {} must be smaller than --t-max {}",
                t_min.text, t_max.text
            ));
        }
        let bins = a.bins.unwrap_or(BINS);
        let theta_start = a.theta_start.map(|n| n.value).unwrap_or(d.theta_start);
        let algorithm = match a.algorithm {
            None => d.algorithm,
            Some(AlgorithmArg::Literal) => Algorithm::Literal,
            Some(AlgorithmArg::Fast) => Algorithm::Fast,
        };
        let convention = match a.convention {
            None => d.convention,
            Some(ConventionArg::Thesis) => Convention::Thesis,
            Some(ConventionArg::Text) => Convention::Text,
        };
        let protocols = if a.protocol.is_empty() {
            vec![d.protocol.text().to_string()]
        } else {
            a.protocol
        };
        let mut points = Vec::new();
        for protocol in protocols {
            let params = RsaParams {
                lattice,
                protocol: protocol.parse().map_err(InputError)?,
                algorithm,
                theta_start,
                convention,
                stream: a.stream.unwrap_or(d.stream),
            };
            let bins = LogBins {
                t_min: t_min.value,
                t_max: t_max.value,
                count: bins,
            };
            worker::models::rsa::validate_with_bins(&params, &bins).map_err(InputError)?;
            let label = format!("protocol={protocol}");
            if points.iter().any(|p: &PointSpec| p.label == label) {
                return err(format!("--protocol {protocol} is given twice"));
            }
            points.push(PointSpec {
                label,
                model: ModelSpec::Rsa(params),
                bins: Some(bins),
                realizations: lattices,
                // a lattice runs whole (seconds); its boundary is its checkpoint
                checkpoint_every: 0,
            });
        }
        Ok(points)
    }
}
