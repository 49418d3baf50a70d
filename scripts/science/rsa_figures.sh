#!/usr/bin/env bash
# Reversible dimer RSA (docs/rsa.md): chapter 9 of the thesis reproduced, at the thesis's size by
# default (L = 1e5, 100 lattices per protocol, the `thesis` convention; the `text` convention
# beside it at 25 lattices): the sweeps of coordinator/examples/rsa_figures.rs, pooled into one
# report (what `granular report A.mcap B.mcap …` writes). About 5.5 CPU-hours: 3.8 h on 2
# cores shared with other work (figures/rsa/runs.txt: each sweep's wall and CPU time).
#
# Usage: scripts/science/rsa_figures.sh [OUT_DIR [EXTRA OPTIONS...]]   (OUT_DIR default figures/rsa)
# Extra options go to the example, e.g.
#   scripts/science/rsa_figures.sh figures/rsa --lattice 20000 --lattices 16 --text-lattices 16
#   scripts/science/rsa_figures.sh figures/rsa --shards 4      # each sweep in 4 instalments (merged)
#   scripts/science/rsa_figures.sh figures/rsa --reuse         # re-plot from the run files there
# Run files (MCAP) go to target/rsa_figures (WORK overrides); figures (.svg, .png), index.html
# and summary.txt (the tables) to OUT_DIR.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-figures/rsa}
shift || true
work=${WORK:-target/rsa_figures}
cargo build --release --workspace --bins
cargo build --release -p granular --example rsa_figures
mkdir -p "$out"
start=$(date +%s)
target/release/examples/rsa_figures --granular target/release/granular --out "$out" \
    --work "$work" "$@" | tee "$out/summary.txt"
echo "rsa_figures: $(( $(date +%s) - start )) s wall" | tee -a "$out/summary.txt"
