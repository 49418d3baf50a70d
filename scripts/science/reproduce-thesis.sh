#!/usr/bin/env bash
# Regenerate the thesis's results: the runs behind its figures and, for each, `granular report`
# (figures as SVG and PNG, index.html with the fitted parameters beside the thesis's values).
#
#   scripts/science/reproduce-thesis.sh [OUT_DIR] [STAGE...]      (OUT_DIR default: thesis-results)
#
# Stages (default: all, in this order) and their wall time on a 2-core machine (measured on the
# development machine, itself shared with other jobs, so read them as upper estimates):
#   fractional  fig. 8.2.2: 10^4 realizations x γ = 3/7, 2/3, 1, 3/2, point estimator   ~20 s
#   estimator   the same ensemble with the thesis's event-weighted estimator (its bias) ~20 s
#   memory      figs. 8.3.1, 8.3.2: γ 3/2→3/7 at 1e4, 2/3→3/2 at 2e5, 3/2↔11/9 at
#               1.654e4, 10^4 realizations each, t ≤ 1e9                               ~4 min
#   rsa         ch. 9 at the thesis's size: every sweep of the chapter (27 constant P_des of
#               table 9.2.1 and more, step/linear/density protocols; 100 lattices, L = 1e5,
#               thesis convention, the text convention beside), pooled into one report
#               (scripts/science/rsa_figures.sh; measured: 5.5 CPU-h, 3.8 h on a shared 2-core
#               machine, figures/rsa/runs.txt)
#   rsa-sweep   the same at reduced size (L = 2e4, 16 lattices)                      ~15 min
#   tapping     ch. 4-5: type A and B, ξ = 0.1 … 5 % (table 4.2), N = 1000, 500 taps,
#               8 replicas, a snapshot every 50 taps                                    ~10 h
#   tapping-memory  ch. 6: ξ 3 % → 0.5 % and 0.5 % → 3 % after tap 30, with both
#               constant intensities, type A, 100 taps, 8 replicas                      ~1 h
#   table-4.2   table 4.2 run, not projected: types A and B at the 9 ξ, one run per (type, ξ),
#               8 replicas, taps max(200, 6 τ_r of table 4.2) rounded up to 100 (A: 1000,
#               500, 500, 300, then 200; B: 600, 300, then 200), rules preset RULES (REUSE=1
#               keeps the cases already complete in OUT_DIR); then the ML fit of taps 10 … the
#               run's last tap (FIT_FROM=10, FIT_TO=0: the window's end is the end of each run,
#               fixed here before any result was seen) and the joint test of the thesis's
#               (τ_r, α) (scripts/science/tapping_fit_window.py), into OUT_DIR/table-4.2.md     ~8 h
#   chapter-6   ch. 6 with the rules preset RULES: ξ 3 % → 0.5 % and 0.5 % → 3 % after
#               tap 30 beside both constant intensities, type A, 100 taps, 8 replicas  ~1 h
# RULES (default program): the tapping rules preset of the last two stages (engine, program or
# text; see worker/src/models/tapping/rules.rs and figures/tapping/rules.md).
# The tapping stages dominate (about 1 s per tap and replica for N = 1000 at ξ = 3 %); set
# TAP_DISKS, TAPS, REPLICAS to shrink them (e.g. TAP_DISKS=250 TAPS=100 REPLICAS=4: ~10 min).
# QUICK=1 runs every stage at a size that finishes in about a minute (a check of the script,
# not of the physics). Each stage prints its own wall time; all go to OUT_DIR/times.txt.
#
# Output: OUT_DIR/<stage>.mcap (the run) and OUT_DIR/<stage>/ (its report: open index.html);
# the rsa stages keep their runs in OUT_DIR/<stage>-runs/ and their tables in
# OUT_DIR/<stage>/summary.txt.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-thesis-results}
shift || true
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(fractional estimator memory rsa rsa-sweep tapping tapping-memory)
workers=${WORKERS:-$(nproc)}
disks=${TAP_DISKS:-1000}
taps=${TAPS:-500}
replicas=${REPLICAS:-8}
rules=${RULES:-program}
# the ML fit window of table-4.2: from tap 10 to the end of each run (fixed before any result)
fit_from=10
fit_to=0
real=()
rsa_size=()
rsa_reduced=(--lattice 20000 --lattices 16 --text-lattices 16 --long-lattices 4)
if [ -n "${QUICK:-}" ]; then
  real=(--realizations 200)
  rsa_size=(--lattice 2000 --lattices 2 --text-lattices 2 --long-lattice 2000 --long-lattices 2 --scale 0.01)
  rsa_reduced=("${rsa_size[@]}")
  disks=200 taps=20 replicas=2  # N = 100 sometimes fails its initial placement
fi
cargo build --release --workspace --bins -q --manifest-path "$root/Cargo.toml"
g="$root/target/release/granular"
mkdir -p "$out"
echo "# $(date -u +%FT%TZ) stages: ${stages[*]}" >> "$out/times.txt"

stage() { # stage NAME ARGS...: run `granular run ARGS` into NAME.mcap, then report it
  local name=$1 s e
  shift
  s=$(date +%s)
  "$g" run "$@" --workers "$workers" --quiet --force --out "$out/$name.mcap" > "$out/$name.txt"
  mkdir -p "$out/$name"
  "$g" report "$out/$name.mcap" --out "$out/$name" --force > /dev/null
  e=$(date +%s)
  echo "$name: $((e - s)) s wall ($workers workers)" | tee -a "$out/times.txt"
}

for st in "${stages[@]}"; do
  case $st in
    fractional) stage fractional fractional "${real[@]}" ;;
    estimator) stage estimator fractional --estimator thesis "${real[@]}" ;;
    memory)
      stage memory fractional --t-max 1e9 "${real[@]}" \
        --switch 3/2:3/7@1e4 --switch 2/3:3/2@2e5 \
        --switch 3/2:11/9@1.654e4 --switch 11/9:3/2@1.654e4 ;;
    rsa|rsa-sweep)
      s=$(date +%s)
      if [ "$st" = rsa ]; then size=("${rsa_size[@]}"); else size=("${rsa_reduced[@]}"); fi
      WORK="$out/$st-runs" "$root/scripts/science/rsa_figures.sh" "$out/$st" --workers "$workers" \
        "${size[@]}" > /dev/null
      echo "$st: $(($(date +%s) - s)) s wall ($workers workers)" | tee -a "$out/times.txt" ;;
    tapping)
      stage tapping-A tapping --type a --xi 0.1,0.2,0.3,0.5,0.7,1,2,3,5 --disks "$disks" \
        --taps "$taps" --replicas "$replicas" --snapshot-every "$(( taps / 10 > 0 ? taps / 10 : 1 ))"
      stage tapping-B tapping --type b --xi 0.1,0.2,0.3,0.5,0.7,1,2,3,5 --disks "$disks" \
        --taps "$taps" --replicas "$replicas" --snapshot-every "$(( taps / 10 > 0 ? taps / 10 : 1 ))" ;;
    tapping-memory)
      mt=$(( taps < 100 ? taps : 100 ))
      sw=$(( mt * 3 / 10 > 0 ? mt * 3 / 10 : 1 ))
      stage tapping-memory tapping --type a --xi 3,0.5 --switch "3:0.5@$sw" --switch "0.5:3@$sw" \
        --disks "$disks" --taps "$mt" --replicas "$replicas" --snapshot-every "$(( mt / 5 > 0 ? mt / 5 : 1 ))" ;;
    table-4.2)
      s=$(date +%s)
      files=()
      for type in a b; do
        for xi in 0.1 0.2 0.3 0.5 0.7 1 2 3 5; do
          # taps: max(200, 6 τ_r of table 4.2) rounded up to a hundred (a run length, chosen
          # before any result; A: τ_r = 163, 78, 67, 42, …; B: 95, 45, 32, 22, …)
          case $type-$xi in
            a-0.1) n=1000 ;;
            a-0.2|a-0.3) n=500 ;;
            a-0.5) n=300 ;;
            b-0.1) n=600 ;;
            b-0.2) n=300 ;;
            *) n=200 ;;
          esac
          [ -n "${QUICK:-}" ] && n=$taps
          # REUSE=1: a case whose run file is already complete is reported, not run again
          if [ -n "${REUSE:-}" ] && "$g" inspect "$out/table-4.2-$type-$xi.mcap" 2>/dev/null |
              sed -n 2p | grep -qx complete; then
            echo "table-4.2-$type-$xi: complete, reused" | tee -a "$out/times.txt"
          else
            stage "table-4.2-$type-$xi" tapping --type "$type" --xi "$xi" --disks "$disks" \
              --taps "$n" --replicas "$replicas" --rules "$rules" --diagnostics
          fi
          files+=("$out/table-4.2-$type-$xi.mcap")
        done
      done
      GRANULAR_BIN="$(dirname "$g")" python3 "$root/scripts/science/tapping_fit_window.py" "${files[@]}" \
        --from "$fit_from" --to "$fit_to" > "$out/table-4.2.md"
      # the steady state of each run beside the thesis's steady densities
      { echo; echo "## Steady state (second half of each run)"; echo
        GRANULAR_BIN="$(dirname "$g")" python3 "$root/scripts/science/tapping_plateaus.py" "${files[@]}"
      } >> "$out/table-4.2.md"
      echo "table-4.2: $(($(date +%s) - s)) s wall ($workers workers)" | tee -a "$out/times.txt" ;;
    chapter-6)
      mt=$(( taps < 100 ? taps : 100 ))
      sw=$(( mt * 3 / 10 > 0 ? mt * 3 / 10 : 1 ))
      stage chapter-6 tapping --type a --xi 3,0.5 --switch "3:0.5@$sw" --switch "0.5:3@$sw" \
        --disks "$disks" --taps "$mt" --replicas "$replicas" --rules "$rules" \
        --snapshot-every "$(( mt / 5 > 0 ? mt / 5 : 1 ))"
      # the densities at the thesis's taps beside its value
      GRANULAR_BIN="$(dirname "$g")" python3 "$root/scripts/science/tapping_memory.py" \
        "$out/chapter-6.mcap" > "$out/chapter-6.md" ;;
    *) echo "unknown stage $st (fractional estimator memory rsa rsa-sweep tapping tapping-memory table-4.2 chapter-6)" >&2; exit 2 ;;
  esac
done
echo "reports: $out/<stage>/index.html; wall times: $out/times.txt"
