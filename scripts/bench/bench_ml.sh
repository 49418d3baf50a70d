#!/usr/bin/env bash
# Side-by-side benchmark of ml_neg (ours) and the `mittagleffler` crate, accuracy per alpha
# against worker/tests/data/ml_reference.csv, each method alone, and waiting-time cost.
# Usage: scripts/bench/bench_ml.sh [OUT_DIR] [N_RANDOM_POINTS]
#   writes OUT_DIR/ml_methods.csv, ml_error_vs_x.csv, ml_error_per_alpha.csv (default
#   OUT_DIR = target/ml_bench) and prints the report (also saved as OUT_DIR/report.txt).
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-target/ml_bench}"
n="${2:-20000}"
mkdir -p "$out"
cargo run --release -q -p granular-worker --example ml_bench -- --out-dir "$out" --n "$n" | tee "$out/report.txt"
