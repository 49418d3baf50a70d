#!/bin/sh
# Structure-analysis time per snapshot for N = 1000 and N = 100000 disks, the contact count
# alone, and analyze_many's parallel throughput (worker/examples/bench_structure.rs).
# Timings are noisy when other jobs share the cores; the ratios are taken in one run.
set -eu
cd "$(git rev-parse --show-toplevel)"
cargo run --release -q -p granular-worker --example bench_structure
