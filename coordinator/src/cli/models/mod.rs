//! The coordinator's registry of models: for each model of the worker's registry
//! (`worker::models::ModelSpec`), its command-line flags and `[model]` table of a config file
//! (one module here), resolved into the run's parameter points, and its report (one module in
//! `ops/report/`), which `report` and `watch` learn from [`REPORTS`]. A model is one line in
//! [`commands!`] below; nothing else in the coordinator names it.

pub mod contract;
pub mod fractional;
pub mod rsa;
pub mod tapping;

use crate::ops::report::ModelReport;
use clap::Subcommand;
use contract::ModelSettings;
use runfile::domain::input::InputError;
use worker::models::PointSpec;

macro_rules! commands {
    ($($(#[$doc:meta])* $variant:ident => $name:literal : $args:ty, $report:path),+ $(,)?) => {
        /// The models (`granular run <model>`).
        #[derive(Debug, Subcommand, Clone)]
        pub enum ModelCommand {
            $($(#[$doc])* $variant($args),)+
        }

        /// Names of the models that have settings, in registry order.
        pub const COMMAND_NAMES: &[&str] = &[$($name),+];

        /// The models' reports, in registry order (given to `report` and `watch`).
        pub const REPORTS: &[ModelReport] = &[$($report),+];

        impl ModelCommand {
            /// The model's name.
            pub fn name(&self) -> &'static str {
                match self {
                    $(ModelCommand::$variant(_) => $name,)+
                }
            }

            /// The model named `name` with no flags given.
            pub fn named(name: &str) -> Option<Self> {
                match name {
                    $($name => Some(ModelCommand::$variant(<$args>::default())),)+
                    _ => None,
                }
            }

            /// Resolves the flags, overlaid on the model's table of the config file.
            pub fn points(self, table: Option<toml::Value>) -> Result<Vec<PointSpec>, InputError> {
                match self {
                    $(ModelCommand::$variant(cli) => resolve::<$args>(cli, $name, table),)+
                }
            }
        }
    };
}

commands! {
    /// Fractional two-state model with Mittag-Leffler waiting times (thesis ch. 8).
    Fractional => "fractional": fractional::FractionalArgs, crate::ops::report::fractional::REPORT,
    /// Reversible random sequential adsorption of dimers on a 1D lattice (thesis ch. 9).
    Rsa => "rsa": rsa::RsaArgs, crate::ops::report::rsa::REPORT,
    /// Event-driven MD of frictional inelastic disks under gravity, tapped (thesis ch. 2–6).
    Tapping => "tapping": tapping::TappingArgs, crate::ops::report::tapping::REPORT,
}

fn resolve<S: ModelSettings>(
    cli: S,
    name: &str,
    table: Option<toml::Value>,
) -> Result<Vec<PointSpec>, InputError> {
    let file = match table {
        Some(t) => t
            .try_into::<S::File>()
            .map_err(|e| InputError(format!("--config: [{name}]: {e}")))?,
        None => S::File::default(),
    };
    cli.overlay(S::from_file(file)?).points()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_model_has_settings() {
        assert_eq!(COMMAND_NAMES, worker::models::MODEL_NAMES);
    }

    #[test]
    fn every_model_line_names_that_models_report() {
        let names: Vec<&str> = REPORTS.iter().map(|r| r.model).collect();
        assert_eq!(names, COMMAND_NAMES);
    }
}
