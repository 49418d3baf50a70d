#!/usr/bin/env bash
# Table 4.2 rerun at the sizes that can resolve it (issue 29, item 4): one run per (type, ξ),
# each case's small result committed as soon as it finishes, so that a stopped session loses
# at most the case in progress.
#
#   scripts/science/table_4_2_rerun.sh OUT_DIR [CASE ...]     # CASE: a-0.5, b-3, ...
#
# Per case: `granular run tapping --type T --xi X --disks 1000 --taps N --replicas R
# --rules program --diagnostics --workers 2` (master seed 1), then
#   figures/tapping/table-4.2/T-X.csv.gz   per-replica global_density, density (bulk),
#                                          coordination, collisions for every tap
#   figures/tapping/table-4.2/T-X.fit.json `granular fit RUN --from 10 --json`
#   figures/tapping/table-4.2/times.txt    wall and CPU seconds of the run
# and a `git commit --only` of those files (COMMIT=0: no commit). A case whose CSV exists is
# skipped (rerun by deleting it).
#
# Sizes, fixed before any of these runs from the committed 8-replica table
# (figures/tapping/table-4.2.md, our own τ_r, fit window taps 10–end):
#   taps N = 8 τ_r(ours) rounded up to 100, at least 200, at most 2000; for B 5 %, whose free
#   fit was undetermined, τ_r with α fixed at the thesis's (44.5) stands in;
#   replicas R = 64 for A and B at 0.5 % and 0.7 % (the four disagreements), 32 for B 3 % and
#   B 5 % (undetermined), 16 for the others.
# The fit window (taps 10–end) is the one the committed table used, fixed before these runs.
# If a case's new τ_r needs more than N/8 taps, the log says so (the run is not extended).
# Five cases came out shorter than 8 of their own new τ_r; their taps were raised once from
# that τ_r (the comments below give it), with a margin, and they were rerun; b-0.2 needed a
# second raise.
#
# GRANULAR_BIN: directory of granular and granular-worker (default target/release; copy them
# elsewhere so a rebuild does not change the binary mid-table). PYTHON: an interpreter with
# the `mcap` package (default .venv/bin/python3). NICE: niceness (default 19).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: table_4_2_rerun.sh OUT_DIR [CASE ...]}
shift
mkdir -p "$out"
bin=${GRANULAR_BIN:-$root/target/release}
py=${PYTHON:-$root/.venv/bin/python3}
dest=$root/figures/tapping/table-4.2
# QUICK=1: 2 replicas x 20 taps per case, results in OUT_DIR, no commit (a check of the script)
if [ -n "${QUICK:-}" ]; then dest=$out; COMMIT=0; fi
mkdir -p "$dest"

# case  replicas taps   (ours: τ_r of the committed 8-replica fit)
cases=(
  "a-0.5 64 500"   # 52.3
  "a-0.7 64 400"   # 44.9
  "b-0.5 64 300"   # 27.4
  "b-0.7 64 300"   # 28.9
  "b-3   32 500"   # 54.4 (α at its bound)
  "b-5   32 400"   # undetermined; 44.5 with α fixed
  "a-0.1 16 2000"  # 183.0; the 1500-tap run gave 189.8 (8 τ_r = 1519): rerun at the cap
  "a-0.2 16 1300"  # 108.5; the 900-tap run gave 141.3 (8 τ_r = 1130)
  "a-0.3 16 700"   # 80.2
  "a-1   16 300"   # 29.5
  "a-2   16 200"   # 14.7
  "a-3   16 200"   # 12.5
  "a-5   16 200"   # 15.4
  "b-0.1 16 1000"  # 87.3; the 700-tap run gave 104.0 (8 τ_r = 832)
  "b-0.2 16 700"   # 47.3; the 400-tap run gave 52.8 (8 τ_r = 422), the 500-tap one 74.0 (592)
  "b-0.3 16 450"   # 35.3; the 300-tap run gave 47.7 (8 τ_r = 382)
  "b-1   16 200"   # 18.0
  "b-2   16 200"   # 15.7
)
want=("$@")

for c in "${cases[@]}"; do
  read -r name reps taps <<<"$c"
  if [ -n "${QUICK:-}" ]; then reps=2 taps=20; fi
  if ((${#want[@]})) && [[ ! " ${want[*]} " == *" $name "* ]]; then continue; fi
  csv=$dest/$name.csv.gz
  if [ -f "$csv" ]; then echo "$name: $csv exists, skipped"; continue; fi
  type=${name%%-*}
  xi=${name#*-}
  run=$out/table-4.2-$name.mcap
  echo "$name: $reps replicas x $taps taps ($(date -u +%FT%TZ))"
  s=$(date +%s.%N)
  /usr/bin/time -f "%e %U %S" -o "$out/$name.time" nice -n "${NICE:-19}" \
    "$bin/granular" run tapping --type "$type" --xi "$xi" --disks 1000 --taps "$taps" \
    --replicas "$reps" --rules program --diagnostics --workers 2 --out "$run" --force \
    >"$out/$name.log" 2>&1
  read -r wall user sys <"$out/$name.time"
  "$bin/granular" fit "$run" --from 10 --json >"$dest/$name.fit.json"
  "$py" "$root/scripts/science/steps_csv.py" "$run" "$csv" >/dev/null
  tau=$("$py" -c "import json,sys; f=[c for c in json.load(open(sys.argv[1])) if c['observable']=='global_density'][0]['fits'][0]; print(next(p['value'] for p in f['result']['params'] if p['name']=='tau'))" "$dest/$name.fit.json")
  note=""
  if "$py" -c "import sys; sys.exit(0 if 8*float(sys.argv[1]) > int(sys.argv[2]) else 1)" "$tau" "$taps"; then
    note=" (8 tau_r = $("$py" -c "print(round(8*float('$tau')))") > $taps taps: a longer run is needed)"
  fi
  # a rerun of a case replaces its line
  if [ -f "$dest/times.txt" ]; then sed -i "/^$name: /d" "$dest/times.txt"; fi
  echo "$name: $reps x $taps, ${wall} s wall, $(echo "$user + $sys" | bc) s CPU, tau_r $tau$note" \
    | tee -a "$dest/times.txt"
  if [ "${COMMIT:-1}" = 1 ]; then
    for i in 1 2 3 4 5 6 7 8 9 10; do
      if git -C "$root" add "$dest/$name.csv.gz" "$dest/$name.fit.json" "$dest/times.txt" &&
         git -C "$root" commit -q --only -m "table 4.2 rerun: $name, $reps replicas x $taps taps (tau_r $tau)" \
           -- "$dest/$name.csv.gz" "$dest/$name.fit.json" "$dest/times.txt"; then
        break
      fi
      sleep 5
    done
  fi
done
