#!/usr/bin/env bash
# The P_min(θ) fit of chapter 9 (issue 29, item 6) with intervals that cannot lie: the refined
# P_min(θ) of the thesis convention and the thesis's (P_1, P_2, λ), both as
# figures/rsa/summary.txt prints them, fed to worker/examples/p_min_profile.rs (the profile of
# the fit along λ, worker::analysis::rsa::p_min_profile, and the Δχ² of the thesis's triple).
#
# Usage: scripts/science/rsa_p_min_profile.sh [SUMMARY] > figures/rsa/p_min_profile.txt
set -euo pipefail
cd "$(dirname "$0")/../.."
summary=${1:-figures/rsa/summary.txt}
cargo build --release -q -p granular-worker --example p_min_profile
# the thesis convention's sections come first: stop at the text convention's P_min section
section=$(awk '/^## Fastest constant P_des, P_min/ {n++} n == 1' "$summary")
points=$(printf '%s\n' "$section" | sed -n 's/^P_min(θ = \([0-9.]*\)): \([0-9.e-]*\) .*/\1 \2/p')
thesis() { printf '%s\n' "$section" | sed -n "s/^$1 of P_min.*\[thesis: \([-0-9.e]*\).*/\1/p"; }
at="$(thesis P_1),$(thesis P_2),$(thesis λ)"
echo "# scripts/science/rsa_p_min_profile.sh $summary"
echo "# refined P_min(θ), thesis convention, from $summary; the thesis's (P_1, P_2, λ) = ($at)"
printf '%s\n' "$points" | target/release/examples/p_min_profile --at "$at"
