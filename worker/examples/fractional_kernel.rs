//! Benchmark of the fractional model's kernel alone: Monte-Carlo steps per second on one core.
//!
//! `cargo run --release -p granular-worker --example fractional_kernel [-- REALIZATIONS T_END]`
use std::time::Instant;
use worker::models::ModelSpec;
use worker::models::fractional::FractionalParams;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let realizations: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let t_end: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1e6);
    println!(
        "kernel          gamma  alpha  draws/realization  Mdraws/s  ns/draw  s per 1e4 realizations (one core)"
    );
    for (kernel, rejection_free) in [("every step", false), ("flips only", true)] {
        for gamma in [3.0 / 7.0, 2.0 / 3.0, 1.0, 1.5] {
            let p = FractionalParams::thesis(gamma);
            let key = proto::model::model_key(&ModelSpec::Fractional(p.clone()));
            let start = Instant::now();
            let mut steps = 0;
            for r in 0..realizations {
                let mut rng = proto::seed::realization_rng(1, key, r);
                steps +=
                    worker::models::fractional::steps_until(&p, t_end, rejection_free, &mut rng);
            }
            let secs = start.elapsed().as_secs_f64();
            println!(
                "{kernel:<14}  {gamma:>5.3}  {:>5.2}  {:>17.0}  {:>8.2}  {:>7.1}  {:>8.2}",
                gamma / (1.0 + gamma),
                steps as f64 / realizations as f64,
                steps as f64 / secs / 1e6,
                secs * 1e9 / steps as f64,
                secs * 1e4 / realizations as f64
            );
        }
    }
}
