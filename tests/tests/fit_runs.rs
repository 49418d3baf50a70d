//! `granular fit` on exact fractional-model runs recovers τ_r = ω^(−1/α) and α.

mod util;

use util::*;

/// Bound on |pull| = |fitted − truth|/(batch standard error). The batch standard error comes
/// from 16 sub-ensembles, so a pull of correct code is Student-t with 15 degrees of freedom
/// (P(|t| > 2) = 0.064: a 2σ bound fails one seed in three over the test's 6 pulls). The
/// bound is the t₁₅ quantile at 1 − 10⁻³/12, so that all 6 pulls (Bonferroni) pass with
/// probability ≥ 1 − 10⁻³: computed with mpmath, `findroot(lambda x: 0.5*betainc(7.5, 0.5, 0,
/// 15/(15+x*x), regularized=True) - 1e-3/12, 4)` = 4.9737.
const PULL_BOUND: f64 = 4.9737;

/// The run's seed: `GRANULAR_FIT_SEED` (for `scripts/science/fit_runs_seeds.sh`), else 1.
fn seed() -> String {
    std::env::var("GRANULAR_FIT_SEED").unwrap_or_else(|_| "1".into())
}

/// The batch standard errors (16 independent sub-ensembles) are the honest ones: the fit's own
/// covariance treats the correlated bins as independent and is ~10× too small here.
#[test]
fn fits_of_exact_runs_recover_tau_and_alpha_within_batch_t_bounds() {
    let dir = test_dir("fit-runs");
    let seed = seed();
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
            &seed,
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
        // every batch fit is accounted for, and no parameter sits on a bound here (α < 1)
        assert_eq!(f["batches_fitted"], 16, "{}: {f}", c["label"]);
        assert_eq!(f["batches_failed"], 0, "{}: {f}", c["label"]);
        assert_eq!(
            f["bound_params"],
            serde_json::json!([]),
            "{}: {f}",
            c["label"]
        );
        assert!(
            f["chi2_note"]
                .as_str()
                .unwrap()
                .contains("not a goodness of fit")
        );
        for p in r["params"].as_array().unwrap() {
            assert!(p["at_bound"].is_null(), "{}: {p}", c["label"]);
        }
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
                "seed {seed} {}: {name} = {value:.5} ± {batch:.3e} (naive ± {naive:.3e}), truth {truth:.5}, pull {pull:.2}",
                c["label"]
            );
            assert!(
                pull.abs() < PULL_BOUND,
                "{}: {name} = {value} ± {batch}, truth {truth}, pull {pull} beyond {PULL_BOUND}",
                c["label"]
            );
            assert!(
                batch > naive,
                "{}: batch error {batch} not above the naive {naive}",
                c["label"]
            );
        }
    }
    // α held at its exact value: τ alone is fitted and still recovered; α is marked fixed,
    // leaves the degrees of freedom and the batch errors; the batch covariance's diagonal is
    // the batch standard errors squared
    let fixed: Vec<serde_json::Value> = [2.0 / 3.0, 1.0, 1.5]
        .iter()
        .map(|g| {
            let arg = format!("alpha={}", g / (1.0 + g));
            let text = ok(&dir, &["fit", "fit.mcap", "--json", "--fix", &arg]);
            serde_json::from_str(&text).unwrap()
        })
        .collect();
    for (k, gamma) in [2.0 / 3.0, 1.0, 1.5].into_iter().enumerate() {
        let c = &fixed[k][k];
        let f = &c["fits"][0];
        let r = &f["result"];
        let alpha = gamma / (1.0 + gamma);
        let tau_r = 0.01f64.powf(-1.0 / alpha);
        let params = r["params"].as_array().unwrap();
        assert_eq!(params[3]["name"], "alpha");
        assert_eq!(params[3]["fixed"], true, "{}: {r}", c["label"]);
        assert_eq!(params[3]["value"].as_f64().unwrap(), alpha);
        assert_eq!(params[2]["fixed"], false);
        assert_eq!(
            r["dof"].as_u64().unwrap() + 3,
            c["bins_used"].as_u64().unwrap()
        );
        assert!(f["batch_stderr"].get("alpha").is_none(), "{f}");
        let cov = f["batch_covariance"].as_array().unwrap();
        for (j, name) in ["rho_inf", "delta_rho", "tau"].iter().enumerate() {
            let se = f["batch_stderr"][name].as_f64().unwrap();
            let var = cov[j][j].as_f64().unwrap();
            assert!(
                (var.sqrt() - se).abs() <= 1e-12 * se,
                "{name}: {var} vs {se}²"
            );
        }
        assert_eq!(cov[3][3].as_f64().unwrap(), 0.0);
        let tau = params[2]["value"].as_f64().unwrap();
        let se = f["batch_stderr"]["tau"].as_f64().unwrap();
        let pull = (tau - tau_r) / se;
        assert!(
            pull.abs() < PULL_BOUND,
            "{}: τ = {tau} ± {se} with α fixed, truth {tau_r}, pull {pull}",
            c["label"]
        );
    }
    assert_refused(
        &dir,
        &["fit", "fit.mcap"],
        &[
            (&["--fix", "beta=1"], "no such parameter"),
            (
                &["--fix", "alpha=1.5"],
                "a fixed alpha = 1.5 lies outside this law's range of alpha",
            ),
            (&["--fix", "tau=-3"], "is not positive"),
            (&["--fix", "alpha"], "NAME=VALUE"),
            (&["--law", "log", "--fix", "alpha=0.5"], "no such parameter"),
            (&["--from", "10", "--to", "5"], "the fit window is empty"),
        ],
        "fit-fixed.out",
    );
    // a window's end: fewer bins, and the table names the window
    let cut: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["fit", "fit.mcap", "--json", "--to", "1000"])).unwrap();
    let all_bins = v[0]["bins_used"].as_u64().unwrap();
    let cut_bins = cut[0]["bins_used"].as_u64().unwrap();
    assert!(
        0 < cut_bins && cut_bins < all_bins,
        "{cut_bins} of {all_bins}"
    );
    let text = ok(&dir, &["fit", "fit.mcap", "--from", "10", "--to", "1000"]);
    assert!(text.contains("10 ≤ t ≤ 1000"), "{text}");
    let text = ok(&dir, &["fit", "fit.mcap", "--law", "all", "--from", "10"]);
    for needle in ["kww", "log", "alpha", "batch ±", "not a goodness of fit"] {
        assert!(text.contains(needle), "fit table lacks {needle}:\n{text}");
    }
}

/// Every fitted parameter of `granular fit --json` has a status and 68 %/95 % intervals inside
/// its range (never NaN, never wider than the range), the exact values of an exact run are
/// inside the 95 % intervals, and a curve that has barely started to relax says
/// "undetermined" in words instead of printing a number with a ± larger than itself.
#[test]
fn fit_intervals_have_statuses_cover_the_exact_values_and_say_undetermined() {
    let dir = test_dir("fit-intervals");
    ok(
        &dir,
        &[
            "run",
            "fractional",
            "--gamma",
            "1",
            "--realizations",
            "2000",
            "--seed",
            "5",
            "--out",
            "f.mcap",
            "--quiet",
        ],
    );
    let v: serde_json::Value =
        serde_json::from_str(&ok(&dir, &["fit", "f.mcap", "--json"])).unwrap();
    let iv = &v[0]["fits"][0]["intervals"];
    assert_eq!(iv["groups"], 16, "{iv}");
    for p in iv["params"].as_array().unwrap() {
        let status = p["status"].as_str().unwrap();
        assert!(
            ["determined", "at_bound", "undetermined"].contains(&status),
            "{p}"
        );
        for key in ["interval_68", "interval_95"] {
            let (lo, hi) = (p[key][0].as_f64().unwrap(), p[key][1].as_f64().unwrap());
            assert!(lo <= hi && lo.is_finite() && hi.is_finite(), "{key}: {p}");
            if let (Some(a), Some(b)) = (p["range"][0].as_f64(), p["range"][1].as_f64()) {
                assert!(lo >= a && hi <= b, "{key} beyond the range: {p}");
            }
        }
    }
    // γ = 1: α = 1/2, τ_r = ω^(−1/α) = 10⁴ with the default ω = 0.01
    let param = |name: &str| {
        iv["params"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap()
            .clone()
    };
    for (name, exact) in [("alpha", 0.5), ("tau", 1e4)] {
        let p = param(name);
        assert_eq!(p["status"], "determined", "{p}");
        let (lo, hi) = (
            p["interval_95"][0].as_f64().unwrap(),
            p["interval_95"][1].as_f64().unwrap(),
        );
        assert!(lo <= exact && exact <= hi, "{name} = {exact} outside {p}");
    }
    // the bins up to t = 50 only: the curve has barely moved, τ_r = 10⁴ is far beyond them
    let text = ok(&dir, &["fit", "f.mcap", "--to", "50"]);
    assert!(text.contains("tau undetermined"), "{text}");
    assert!(!text.contains("NaN") && !text.contains("± inf"), "{text}");
    // an undetermined parameter prints no ± at all (the fit's would exceed its value)
    let tau_line = text
        .lines()
        .find(|l| l.trim_start().starts_with("tau "))
        .unwrap();
    assert!(
        tau_line.contains("± –") && !tau_line.contains("batch ±"),
        "{tau_line}"
    );
}
