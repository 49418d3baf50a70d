#!/usr/bin/env bash
# Speed against accuracy of the tapping choices that change trajectories (issue 17, item 3):
# the cheaper settles that item 2 points to (the program's lift move, which needs about half the
# engine's collisions of lifted disks; a looser rate criterion; a looser speed bound; pairs of
# them; and no lift at all, the disk stopped where it is), each against the default, on the
# packing they produce.
#
#   scripts/bench/tapping_speed_accuracy.sh [OUTDIR]        (default: figures/tapping)
#
# Per type (A, B) and case: one `granular run tapping` of REPLICAS replicas x TAPS taps of N
# disks at xi = 3 % (same seed for every case: the cases differ only by their option). Measured:
# CPU seconds per settle (user + system of the coordinator and its workers, /usr/bin/time, over
# all settles of all replicas, the initial packing included: total / (REPLICAS x (TAPS + 1)));
# collisions per tap (mean over taps 1..TAPS); the bulk density and the coordination number
# <N_c> at tap TAPS (ensemble mean +- standard error over the replicas) and averaged over the
# last 10 taps (error: the mean of the per-tap standard errors, an upper bound, the taps being
# correlated). The difference to the default is given in units of the combined error.
#
# Environment: GRANULAR_BIN (default: a fresh release build), REPLICAS (16), TAPS (100),
# DISKS (1000), SEED (3), TYPES ("a b"), WORKERS (2), ONLY (an extended regular expression:
# only the cases whose name matches it, e.g. 'default|lift-move=program'; the default case
# must be among them for the z column).
#
# Writes OUTDIR/speed_accuracy_rules.csv (one row per type and case), OUTDIR/speed_accuracy_rules.md
# (the table) and, through the tapping_chart example, the charts
# OUTDIR/speed_accuracy_rules_density.{svg,png} and OUTDIR/speed_accuracy_rules_nc.{svg,png}.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
out=${1:-$root/figures/tapping}
replicas=${REPLICAS:-16}
taps=${TAPS:-100}
disks=${DISKS:-1000}
seed=${SEED:-3}
types=${TYPES:-a b}
workers=${WORKERS:-2}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ -z "${GRANULAR_BIN:-}" ]; then
    (cd "$root" && cargo build --release -q -p granular -p granular-worker)
fi
granular=${GRANULAR_BIN:-$root/target/release/granular}

# name|options
cases=(
    "default|"
    "lift-move=program|--rule lift-move=program"
    "rate factor 100|--stop-rate-factor 100"
    "lift-move=program + rate factor 100|--rule lift-move=program --stop-rate-factor 100"
    "stop-speed2 4e-4|--stop-speed2 4e-4"
    "stop-speed2 4e-4 + rate factor 100|--stop-speed2 4e-4 --stop-rate-factor 100"
    "lift-move=stop|--rule lift-move=stop"
)
raw="$work/raw.txt"
: > "$raw"
for type in $types; do
    for c in "${cases[@]}"; do
        name=${c%%|*}
        opts=${c#*|}
        if [ -n "${ONLY:-}" ] && ! [[ $name =~ ^($ONLY)$ ]]; then
            continue
        fi
        f="$work/run.mcap"
        # shellcheck disable=SC2086
        /usr/bin/time -f '%U %S %e' -o "$work/time" "$granular" run tapping --type "$type" \
            --disks "$disks" --xi 3 --taps "$taps" --replicas "$replicas" --workers "$workers" \
            --seed "$seed" --quiet --out "$f" --force $opts > /dev/null
        read -r u s wall < "$work/time"
        "$granular" inspect --json "$f" > "$work/run.json"
        python3 - "$work/run.json" "$type" "$name" "$u" "$s" "$wall" "$replicas" "$taps" >> "$raw" <<'EOF'
import json, sys
path, typ, name, u, s, wall, replicas, taps = sys.argv[1:]
replicas, taps = int(replicas), int(taps)
series = {p["observable"]: p for p in json.load(open(path))["points"]}
def at(o, k):
    p = series[o]
    i = p["axis"].index(k)
    return p["mean"][i], p["sem"][i]
def last10(o):
    vals = [at(o, k) for k in range(taps - 9, taps + 1)]
    return sum(v for v, _ in vals) / 10, sum(e for _, e in vals) / 10
coll = sum(at("collisions", k)[0] for k in range(1, taps + 1)) / taps
cpu = (float(u) + float(s)) / (replicas * (taps + 1))
row = [typ.upper(), name, f"{cpu:.4f}", f"{coll:.0f}"]
for o in ("density", "coordination"):
    row += ["%.5f" % x for x in at(o, taps) + last10(o)]
row.append(wall)
print(",".join(row))
EOF
        echo "done type=$type case=$name: $(tail -1 "$raw")" >&2
    done
done
{
    echo "type,case,cpu_s_per_settle,collisions_per_tap,density_at_last,density_at_last_sem,density_last10,density_last10_err,nc_at_last,nc_at_last_sem,nc_last10,nc_last10_err,wall_s"
    cat "$raw"
} > "$out/speed_accuracy_rules.csv"
python3 - "$out/speed_accuracy_rules.csv" "$replicas" "$taps" "$disks" "$seed" > "$out/speed_accuracy_rules.md" <<'EOF'
import csv, math, sys
path, replicas, taps, disks, seed = sys.argv[1:]
rows = list(csv.DictReader(open(path)))
print("# Speed against accuracy: the settle options that change trajectories")
print()
print(f"`scripts/bench/tapping_speed_accuracy.sh`: N = {disks}, ξ = 3 %, {replicas} replicas × {taps} taps, "
      f"seed {seed}, one `granular run tapping` per row. CPU: user + system of coordinator and "
      f"workers over all settles (initial packing included) per settle. ρ, ⟨N_c⟩: ensemble mean ± "
      f"standard error over the replicas at tap {taps}, and averaged over the last 10 taps (error: "
      f"mean per-tap standard error, an upper bound). z: difference to the default over the "
      f"combined error.")
print()
print(f"| type | case | CPU s per settle | × default | collisions per tap | ρ at tap {taps} | z | "
      f"ρ, last 10 taps | z | ⟨N_c⟩ at tap {taps} | z | ⟨N_c⟩, last 10 taps | z |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
base = {}
for r in rows:
    if r["case"] == "default":
        base[r["type"]] = r
def z(r, b, k, e):
    d = float(r[k]) - float(b[k])
    err = math.hypot(float(r[e]), float(b[e]))
    return f"{d / err:+.1f}" if err > 0 and r is not b else "—"
for r in rows:
    b = base.get(r["type"], r)
    speed = float(b["cpu_s_per_settle"]) / float(r["cpu_s_per_settle"])
    cells = [r["type"], r["case"], f"{float(r['cpu_s_per_settle']):.3f}", f"{1 / speed:.2f}",
             f"{float(r['collisions_per_tap']):.0f}"]
    for k, e, fmt in (("density_at_last", "density_at_last_sem", "%.4f"),
                      ("density_last10", "density_last10_err", "%.4f"),
                      ("nc_at_last", "nc_at_last_sem", "%.3f"),
                      ("nc_last10", "nc_last10_err", "%.3f")):
        cells += [f"{fmt % float(r[k])} ± {fmt % float(r[e])}", z(r, b, k, e)]
    print("| " + " | ".join(cells) + " |")
print()
EOF
(cd "$root" && cargo run --release -q -p granular --example tapping_chart -- "$out" > /dev/null)
cat "$out/speed_accuracy_rules.md"
