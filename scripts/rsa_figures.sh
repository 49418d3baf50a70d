#!/usr/bin/env bash
# Reversible dimer RSA (SPEC §2): thesis ch. 9 figure analogues as tables and charts, at reduced
# size (defaults: L = 2e4, 16 lattices per protocol, t ≤ 1e5 (1e4 for P_des ≥ 0.01); about
# 5 minutes on 2 cores).
#
# Usage: scripts/rsa_figures.sh [OUT_DIR [EXTRA OPTIONS...]]   (OUT_DIR default figures/rsa)
# Extra options go to the example (coordinator/examples/rsa_figures.rs), e.g.
#   scripts/rsa_figures.sh figures/rsa --lattice 20000 --lattices 24 --workers 4
#   scripts/rsa_figures.sh figures/rsa --reuse     # re-plot from the run files of a previous run
# Run files (MCAP) go to target/rsa_figures; figures (.svg, .png), index.html and summary.txt
# (the tables) to OUT_DIR.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-figures/rsa}
shift || true
cargo build --release --workspace --bins
cargo build --release -p granular --example rsa_figures
mkdir -p "$out"
start=$(date +%s)
target/release/examples/rsa_figures --granular target/release/granular --out "$out" \
    --work target/rsa_figures "$@" | tee "$out/summary.txt"
echo "rsa_figures: $(( $(date +%s) - start )) s wall" | tee -a "$out/summary.txt"
