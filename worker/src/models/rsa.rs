//! Reversible random sequential adsorption of dimers on a periodic 1D lattice (SPEC §2).
//! PLACEHOLDER until the RSA issue lands.

use super::{ModelError, Observable, SampleSink};
use proto::{LogBins, RsaParams};
use rand_chacha::ChaCha20Rng;

/// The observables of an RSA point.
pub fn observables(_p: &RsaParams, _bins: &LogBins) -> Vec<Observable> {
    Vec::new()
}

/// Runs one lattice.
pub fn run(
    _p: &RsaParams,
    _bins: &LogBins,
    _rng: &mut ChaCha20Rng,
    _sink: &mut dyn SampleSink,
) -> Result<(), ModelError> {
    Err(ModelError::InvalidParameters(
        "the RSA model is not built yet".into(),
    ))
}

/// Checks RSA parameters; the message names the parameter and its allowed range.
pub fn validate(p: &RsaParams) -> Result<(), String> {
    if p.lattice < 3 {
        return Err(format!(
            "--lattice {} is too small (allowed: L ≥ 3)",
            p.lattice
        ));
    }
    Ok(())
}
