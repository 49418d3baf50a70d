//! The P_min(θ) fit of chapter 9 with its profile intervals (`worker::analysis::rsa`), for
//! points given on stdin: `scripts/science/rsa_p_min_profile.sh` feeds it the refined P_min of
//! `figures/rsa/summary.txt` and the thesis's constants.
//!
//! ```text
//! printf '0.895 0.04163\n0.900 0.04160\n…' | cargo run --release -p granular-worker \
//!     --example p_min_profile -- [--at P1,P2,LAMBDA]
//! ```
//!
//! Reads lines `θ P_min` (levels by increasing θ); fits P_min = P_1 + P_2·exp(−λθ) over the
//! falling branch, prints the fit, its naive standard errors, the profile's 68 % and 95 %
//! intervals and status, and with `--at` the Δχ² of that triple against the best fit.

use std::io::BufRead;
use worker::analysis::rsa::{falling_branch, fit_p_min, p_min_delta_chi2, p_min_profile};

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let at: Option<[f64; 3]> = match args.as_slice() {
        [] => None,
        [flag, v] if flag == "--at" => {
            let x: Vec<f64> = v.split(',').filter_map(|s| s.trim().parse().ok()).collect();
            match x.as_slice() {
                &[a, b, c] => Some([a, b, c]),
                _ => {
                    eprintln!("p_min_profile: --at P1,P2,LAMBDA (three numbers)");
                    return std::process::ExitCode::from(2);
                }
            }
        }
        _ => {
            eprintln!("p_min_profile: usage: p_min_profile [--at P1,P2,LAMBDA] < points");
            return std::process::ExitCode::from(2);
        }
    };
    let mut points = Vec::new();
    for line in std::io::stdin().lock().lines().map_while(Result::ok) {
        let v: Vec<f64> = line
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        if let [th, p] = v[..] {
            points.push((th, p));
        }
    }
    let branch = falling_branch(&points);
    let Some(fit) = fit_p_min(branch) else {
        eprintln!(
            "p_min_profile: no fit ({} points on the falling branch)",
            branch.len()
        );
        return std::process::ExitCode::from(2);
    };
    println!(
        "falling branch: {} levels θ = {:.3}–{:.3}; rms residual {:.3e}",
        branch.len(),
        branch[0].0,
        branch[branch.len() - 1].0,
        fit.rms
    );
    let names = ["P_1", "P_2", "lambda"];
    let profile = p_min_profile(branch, &fit);
    for k in 0..3 {
        print!(
            "{:<7} {:>10.4}  naive ± {:.4}",
            names[k], fit.params[k], fit.stderr[k]
        );
        if let Some(p) = &profile {
            let iv = [p.p1, p.p2, p.lambda][k];
            print!(
                "  profile 68 % [{:.4}, {:.4}]  95 % [{:.4}, {:.4}]",
                iv[0][0], iv[0][1], iv[1][0], iv[1][1]
            );
        }
        println!();
    }
    if let Some(p) = &profile {
        println!(
            "status: {}",
            if p.determined {
                "determined (λ's 95 % interval inside the scan 1e-2…1e4)"
            } else {
                "undetermined (λ's 95 % interval reaches an end of the scan 1e-2…1e4)"
            }
        );
    }
    if let Some(t) = at {
        let d = p_min_delta_chi2(branch, &fit, t);
        println!(
            "at P_1 = {}, P_2 = {}, lambda = {}: Δχ² = {d:.3} (χ² of 3 dof: 3.53 at 68 %, 8.02 at 95 %)",
            t[0], t[1], t[2]
        );
    }
    std::process::ExitCode::SUCCESS
}
