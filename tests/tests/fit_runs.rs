//! `granular fit` on exact fractional-model runs recovers τ_r = ω^(−1/α) and α.

mod util;

use util::*;

/// The batch standard errors (16 independent sub-ensembles) are the honest ones: the fit's own
/// covariance treats the correlated bins as independent and is ~10× too small here.
#[test]
fn fits_of_exact_runs_recover_tau_and_alpha_within_two_batch_sigmas() {
    let dir = test_dir("fit-runs");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "2/3,1,3/2",
            "--realizations",
            "4000",
            "--seed",
            "1",
            "--out",
            "fit.mcap",
            "--quiet",
        ],
    );
    let v: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["fit", "fit.mcap", "--json"])).unwrap();
    for (c, gamma) in v.as_array().unwrap().iter().zip([2.0 / 3.0, 1.0, 1.5]) {
        let f = &c["fits"][0];
        assert_eq!(f["law"], "ml");
        let r = &f["result"];
        assert_eq!(r["determined"], true, "{}: {r}", c["label"]);
        let param = |name: &str| {
            let p = r["params"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["name"] == name)
                .unwrap();
            (
                p["value"].as_f64().unwrap(),
                p["stderr"].as_f64().unwrap(),
                f["batch_stderr"][name].as_f64().unwrap(),
            )
        };
        let alpha = gamma / (1.0 + gamma);
        let tau_r = 0.01f64.powf(-1.0 / alpha);
        for (name, truth) in [("tau", tau_r), ("alpha", alpha)] {
            let (value, naive, batch) = param(name);
            let pull = (value - truth) / batch;
            println!(
                "{}: {name} = {value:.5} ± {batch:.3e} (naive ± {naive:.3e}), truth {truth:.5}, pull {pull:.2}",
                c["label"]
            );
            assert!(
                pull.abs() < 2.0,
                "{}: {name} = {value} ± {batch}, truth {truth}",
                c["label"]
            );
            assert!(
                batch > naive,
                "{}: batch error {batch} not above the naive {naive}",
                c["label"]
            );
        }
        assert_eq!(f["batches_fitted"], 16);
    }
    let text = ok(&dir, &["fit", "fit.mcap", "--law", "all", "--from", "10"]);
    for needle in ["kww", "log", "alpha", "batch ±"] {
        assert!(text.contains(needle), "fit table lacks {needle}:\n{text}");
    }
}
