#!/usr/bin/env bash
# Speed–accuracy chart of the Mittag-Leffler numerics, reproducible in one step.
#
# 1. `ml_bench` (granular-worker example) times and checks every method against the reference
#    values of worker/tests/data/ml_reference.csv and writes ml_methods.csv, ml_error_vs_x.csv
#    and ml_error_per_alpha.csv into OUT_DIR.
# 2. `ml_chart` (granular example) draws them with coordinator::plot into OUT_DIR:
#    ml_speed_accuracy.{svg,png}, ml_error_vs_x.{svg,png}, ml_error_vs_x_a<alpha>.{svg,png}.
#
# Usage: scripts/bench/ml_chart.sh [OUT_DIR [ml_bench options...]]   (default OUT_DIR: figures/ml)
# e.g.   scripts/bench/ml_chart.sh out/ml --n 2000
# Timings depend on the machine and its load; the errors do not.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-figures/ml}
shift || true
cargo build --release -p granular-worker --example ml_bench
cargo build --release -p granular --example ml_chart
mkdir -p "$out"
target/release/examples/ml_bench --out-dir "$out" "$@"
target/release/examples/ml_chart "$out"
echo "figures:"
ls -1 "$out"/ml_*.svg "$out"/ml_*.png
