//! `granular ml`: the Mittag-Leffler function E_α(−x) at given points, from the science
//! library's evaluator (`worker::numerics::mittag_leffler`, docs/analyses.md#the-mittag-leffler-function).

use runfile::domain::input::InputError;
use serde::Serialize;
use worker::numerics::mittag_leffler::{ALPHA_MIN, ml_neg};

/// `granular ml --json`: E_α(−x) at each requested x. Fields in alphabetical order (the
/// document's order since it was first printed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MlDocument {
    /// α ∈ [[`ALPHA_MIN`], 1].
    pub alpha: f64,
    /// One entry per x, in the order given.
    pub values: Vec<MlValue>,
}

/// One value of an [`MlDocument`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MlValue {
    /// E_α(−x), to 1e-14 relative.
    pub value: f64,
    /// x ≥ 0.
    pub x: f64,
}

/// E_α(−x) at each of `xs` (α and each x given as value and the text the user typed, for
/// messages). Refused (bad input) outside the domain where the evaluator holds its accuracy:
/// α ∈ [[`ALPHA_MIN`], 1], x ≥ 0.
pub fn evaluate(alpha: (f64, &str), xs: &[(f64, &str)]) -> Result<MlDocument, InputError> {
    let (a, a_text) = alpha;
    if !(ALPHA_MIN..=1.0).contains(&a) {
        return Err(InputError(format!(
            "--alpha {a_text} is outside the domain [{ALPHA_MIN}, 1] where E_α(−x) is computed \
             to 1e-14 relative"
        )));
    }
    if let Some((_, text)) = xs.iter().find(|(x, _)| !(*x >= 0.0)) {
        return Err(InputError(format!(
            "--x {text} is negative (allowed: x ≥ 0; prints E_α(−x))"
        )));
    }
    Ok(MlDocument {
        alpha: a,
        values: xs
            .iter()
            .map(|&(x, _)| MlValue {
                value: ml_neg(a, x),
                x,
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_one_is_the_exponential_and_bad_input_is_refused() {
        let d = evaluate((1.0, "1"), &[(0.0, "0"), (2.0, "2")]).unwrap();
        assert_eq!(d.values[0].value, 1.0);
        assert!((d.values[1].value - (-2.0f64).exp()).abs() < 1e-14);
        assert!(evaluate((1.5, "1.5"), &[(1.0, "1")]).is_err());
        let e = evaluate((0.5, "0.5"), &[(-1.0, "-1")]).unwrap_err();
        assert!(e.0.contains("--x -1"), "{}", e.0);
    }
}
