#!/usr/bin/env bash
# Benchmark of the reversible-RSA algorithms (docs/rsa.md), printed side by side in one run.
#
# 1. Attempts per second of `literal` and `fast` from the same dense state (L = 1e5), in the
#    default `thesis` convention and in `text`: P_des = 0.001 at t = 2e4, above jamming
#    (thesis: θ ≈ 0.970; text: θ ≈ 0.971), and P_des = 0.01 at t = 2e4 (thesis θ ≈ 0.970;
#    text θ ≈ 0.93 = θ_eq(0.01) there). Both run the same span of attempts from the same
#    state; rates use the thread's on-CPU time, so other jobs on the machine skew the ratio
#    less (not at all only on idle cores: they share the caches). Output of a run:
#    figures/rsa/bench.txt.
# 2. The thesis's ensemble (100 lattices, L = 1e5, t = 1e5) for const:0.01 and the
#    density-controlled protocol, thesis convention: LATTICES lattices with `fast` on THREADS
#    threads, extrapolated to 100 lattices on 2 cores; `literal` extrapolated from LITERAL_T
#    (default 1e3).
#
# Usage: scripts/bench/bench_rsa.sh [LATTICES [THREADS [LITERAL_T]]]   (defaults 2 2 1000)
set -euo pipefail
cd "$(dirname "$0")/../.."
lattices=${1:-2}
threads=${2:-2}
literal_t=${3:-1000}
cargo build --release -p granular-worker --example bench_rsa
bench=target/release/examples/bench_rsa

echo "## literal vs fast, same state, same span of attempts"
for convention in thesis text; do
    "$bench" ratio "$convention" 0.001 100000 20000 100000000 100
    "$bench" ratio "$convention" 0.01 100000 20000 100000000 20
done

echo "## thesis ensemble: fast"
for protocol in const:0.01 density; do
    "$bench" ensemble "$protocol" 100000 100000 "$lattices" "$threads" 0.88 fast thesis
done
echo "## literal, t = $literal_t (cost is linear in t: multiply the estimate by 1e5/$literal_t)"
for protocol in const:0.01 density; do
    "$bench" ensemble "$protocol" 100000 "$literal_t" "$threads" "$threads" 0.88 literal thesis
done
