#!/usr/bin/env bash
# Cost of a tap against N (type A, xi = 3 %): CPU seconds per tap and collisions per tap of the
# engine for N = 250, 500, ... doubling up to MAX_N, and the exponents of power-law fits
# (least squares in log-log).
#
#   scripts/bench/bench_tapping_scaling.sh [OUTDIR]        (default: figures/tapping)
#
# Environment:
#   MAX_N   largest N (default 64000; each doubling costs about 2.7 times the one before:
#           about 10 CPU s per tap at N = 16000)
#   TAPS    taps per N after the initial packing (default 5; 2 from N = 8000 on)
#   CAP     collisions per settle after which the disks still moving are stopped (default 1e9,
#           far above the need: the engine's default cap of 1e8 stops the settles of N = 64000;
#           rows that reach CAP are marked and left out of the fits)
#   RULES   the rules preset (`--rules`: engine, program or text; default engine); another
#           preset than engine writes OUTDIR/scaling_n_RULES.txt
#
# Writes OUTDIR/scaling_n.txt: the example's summary line per N, then the fits. The example
# (worker/examples/bench_tapping.rs) times the taps in-process (CPU of the process, from
# /proc/self/stat) and leaves out the initial packing.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
out=${1:-$root/figures/tapping}
max_n=${MAX_N:-64000}
mkdir -p "$out"
(cd "$root" && cargo build --release -q -p granular-worker --example bench_tapping)
ours="${CARGO_TARGET_DIR:-$root/target}/release/examples/bench_tapping"
rules=${RULES:-engine}
f="$out/scaling_n.txt"
if [ "$rules" != engine ]; then f="$out/scaling_n_$rules.txt"; fi
{
    echo "# scripts/bench/bench_tapping_scaling.sh: cost per tap against N, type A, xi = 3 %, rules $rules"
    echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d), load average at start $(cut -d' ' -f1 /proc/loadavg)"
} > "$f"
n=250
while [ "$n" -le "$max_n" ]; do
    taps=${TAPS:-5}
    if [ -z "${TAPS:-}" ] && [ "$n" -ge 8000 ]; then taps=2; fi
    "$ours" a "$n" 3 "$taps" 3 "$rules" "${CAP:-1e9}" | grep '^summary' >> "$f"
    n=$((n * 2))
done
python3 - "$f" "${CAP:-1e9}" >> "$f" <<'EOF'
import math, sys
rows = []
for line in open(sys.argv[1]):
    if line.startswith("summary"):
        d = dict(w.split("=", 1) for w in line.split()[1:])
        row = (int(d["N"]), float(d["cpu_seconds_per_tap"]), float(d["collisions_per_tap"]))
        if row[2] >= float(sys.argv[2]):
            print(f"capped N={row[0]}: {row[2]:.0f} collisions per tap reach the cap; not fitted")
        else:
            rows.append(row)

def fit(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    n = len(lx); mx, my = sum(lx) / n, sum(ly) / n
    sxx = sum((a - mx) ** 2 for a in lx)
    b = sum((a - mx) * (c - my) for a, c in zip(lx, ly)) / sxx
    res = [c - my - b * (a - mx) for a, c in zip(lx, ly)]
    se = math.sqrt(sum(r * r for r in res) / (n - 2) / sxx) if n > 2 else float("nan")
    return b, se

ns = [r[0] for r in rows]
if len(rows) >= 2:
    for name, k in (("cpu_seconds_per_tap", 1), ("collisions_per_tap", 2)):
        b, se = fit(ns, [r[k] for r in rows])
        print(f"fit {name} ~ N^b: b={b:.3f} se={se:.3f} over N={ns[0]}..{ns[-1]} ({len(rows)} points)")
    b, se = fit(ns, [r[1] / r[2] for r in rows])
    print(f"fit cpu_seconds_per_collision ~ N^b: b={b:.3f} se={se:.3f}")
EOF
cat "$f"
