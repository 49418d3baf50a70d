#!/usr/bin/env bash
# The anomalous memory response of the fractional model (thesis §8.3) through the real runtime:
# the depth of the dip after a rise of γ against t_w for several pairs, thesis case (b), and the
# two histories with the same density at the same t_w (coordinator/examples/memory_figures.rs).
# Usage: scripts/science/memory_figures.sh [OUT_DIR [OPTIONS...]]   (OUT_DIR default figures/fractional)
#   e.g. scripts/science/memory_figures.sh figures/fractional --realizations 40000 --seed 1
# Run files (MCAP) go to target/memory_figures; memory.txt, .svg and .png to OUT_DIR.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-figures/fractional}
shift || true
cargo build --release --workspace --bins
cargo build --release -p granular --example memory_figures
mkdir -p "$out"
start=$(date +%s)
target/release/examples/memory_figures --granular target/release/granular --out "$out" "$@"
echo "memory_figures: $(( $(date +%s) - start )) s wall" | tee -a "$out/memory.txt"
