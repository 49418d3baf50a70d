#!/usr/bin/env bash
# Tapping model (docs/tapping.md): the science runs behind figures/tapping/README.md.
#   scripts/science/tapping_science.sh estimators   # type A ξ = 3 %: every density estimator per tap
#   scripts/science/tapping_science.sh sweep        # speed against accuracy: stop_speed2 and the rate factor
#   scripts/science/tapping_science.sh collapse     # how disks end, types A and B, ξ = 1, 3, 5 % (from `thesis`)
#   scripts/science/tapping_science.sh peer TAPS    # the thesis's program, type A ξ = 3 %, same estimators
#   scripts/science/tapping_science.sh thesis TA TB # the README table's runs through `granular run tapping`
#                                           (TA taps for type A, default 150; TB for B, 100;
#                                           REPLICAS replicas per ξ, default 4)
#   scripts/science/tapping_science.sh window       # fit windows and the joint test of the thesis's
#                                           (τ_r, α), from the `thesis` runs: fit_window.md
#   scripts/science/tapping_science.sh charts       # the charts from the CSVs
# Output goes to figures/tapping/ (OUT to change; GRANULAR_BIN=DIR runs the binaries in DIR unbuilt). Runs are niced and use 2 threads (THREADS).
# The machine may be shared: the CPU times are per thread, less disturbed than wall clocks.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
# the shared directory beside the checkout: only for building the peer program (peers/tapsphb)
shared=${GRANULAR_SHARED:-$root/../shared}
out=${OUT:-$root/figures/tapping}
threads=${THREADS:-2}
replicas=${REPLICAS:-4}
mkdir -p "$out"
cd "$root"
study() { cargo build --release -q -p granular-worker --example tapping_study
  RAYON_NUM_THREADS=$threads nice target/release/examples/tapping_study "$@"; }
case "${1:-}" in
estimators)
  study run a 3 4 60 seed=1 > "$out/estimators_a_xi3.csv" ;;
sweep)
  # the threshold swept is the speed² bound stop_speed2 (the speed bound is its root)
  for s2 in 1e-4 1e-5 1e-6 1e-7; do
    study run a 3 3 20 seed=2 stop_speed2=$s2 > "$out/sweep_speed2_$s2.csv"
  done
  for rf in 100 10000 1e9; do
    study run a 3 3 20 seed=2 stop_rate_factor=$rf > "$out/sweep_rate_$rf.csv"
  done ;;
collapse)
  # from the thesis runs' per-tap ensemble means (run `thesis` first): disks stopped by each
  # criterion, one CSV per (type, xi) in the layout of tapping_study
  for t in A B; do
    target/release/granular inspect "$out/thesis_$t.mcap" --json | python3 -c '
import json, sys
d = json.load(sys.stdin); t = sys.argv[1]; out = sys.argv[2]
s = {(p["point"], p["observable"]): p for p in d["points"]}
for k, pt in enumerate(d["config"]["plan"]["points"]):
    xi = round(100 * pt["model"]["tapping"]["xi"])
    if xi not in (1, 3, 5):
        continue
    cols = ["stopped_by_speed", "stopped_by_rate", "stopped_by_lift", "stopped_by_cap", "lifted"]
    with open(f"{out}/collapse_{t.lower()}_xi{xi}.csv", "w") as f:
        f.write("replica,tap,by_speed,by_rate,by_lift,by_cap,lifted\n")
        for i, tap in enumerate(s[(k, cols[0])]["axis"]):
            f.write("0,%d,%s\n" % (tap, ",".join(str(s[(k, c)]["mean"][i]) for c in cols)))
' "$t" "$out"
  done ;;
peer)
  taps=${2:-20}
  dir=$(mktemp -d); bash "$shared/peers/tapsphb/build.sh" "$dir/build" >/dev/null
  (cd "$dir" && printf 'n\n1000\n0.5\n0.5\n0.6\n0.4\n100000000\n%d\n1\n3\n0.02\n' $((taps + 1)) \
     | nice "$dir/build/tapsphb" >/dev/null)
  study peer "$dir/finals.txt" > "$out/peer_a_xi3.csv" ;;
thesis)
  [ -n "${GRANULAR_BIN:-}" ] || cargo build --release -q -p granular -p granular-worker --bins
  bin=${GRANULAR_BIN:-target/release}
  for t in A B; do
    xi=$([ $t = A ] && echo 1,2,3,5 || echo 1,3,5)
    taps=$([ $t = A ] && echo "${2:-150}" || echo "${3:-100}")
    nice "$bin/granular" run tapping --type $t --xi $xi --replicas "$replicas" --taps "$taps" \
      --workers "$threads" --seed 11 --quiet --out "$out/thesis_$t.mcap"
    "$bin/granular" fit "$out/thesis_$t.mcap" --from 1 --json > "$out/thesis_fit_$t.json"
  done
  git rev-parse --short HEAD > "$out/thesis_commit.txt" ;;
window)
  [ -n "${GRANULAR_BIN:-}" ] || cargo build --release -q -p granular
  python3 scripts/science/tapping_fit_window.py "$out/thesis_A.mcap" \
    "$out/thesis_B.mcap" --from 1,5,10 --to 100,200,0 > "$out/fit_window.md" ;;
charts)
  cargo run --release -q -p granular --example tapping_chart -- "$out" ;;
*) sed -n 2,12p "$0"; exit 2 ;;
esac
