#!/usr/bin/env bash
# Coordinator CPU against worker CPU in a one-replica tapping run (issue 17, item 5), for one
# binary or two alternated (A B A B …, so both see the same machine).
#
# Usage: scripts/bench/bench_coordinator_overhead.sh [GRANULAR_A [GRANULAR_B]]
#   (default A = target/release/granular; each binary needs its granular-worker beside it)
#   RUNS (default 5), TAPS (default 20), SEED (default 5).
# Per run: total CPU of the run (coordinator + the worker it reaps) from /usr/bin/time, the
# coordinator's own utime + stime from /proc/<pid>/stat sampled every 20 ms until it exits
# (the last sample); worker CPU = total − coordinator. Prints one row per run and the medians.
set -euo pipefail
cd "$(dirname "$0")/../.."
bins=("${@:-target/release/granular}")
runs=${RUNS:-5} taps=${TAPS:-20} seed=${SEED:-5}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
tick=$(getconf CLK_TCK)
echo "# $(date -u +%F), load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "# granular run tapping --replicas 1 --workers 1 --taps $taps --seed $seed"
echo "| binary | coordinator CPU s | total CPU s | coordinator / worker | wall s |"
echo "|---|---|---|---|---|"
for ((r = 0; r < runs; r++)); do
  for b in "${bins[@]}"; do
    /usr/bin/time -f '%U %S %e' -o "$tmp/time" "$b" run tapping --replicas 1 --workers 1 \
      --taps "$taps" --seed "$seed" --quiet --force --out "$tmp/run.mcap" > /dev/null &
    tpid=$!
    # the coordinator is /usr/bin/time's child
    cpid=""
    for _ in $(seq 200); do cpid=$(pgrep -P "$tpid" | head -1 || true); [ -n "$cpid" ] && break; sleep 0.01; done
    last=0
    while [ -n "$cpid" ] && [ -r "/proc/$cpid/stat" ]; do
      s=$(awk '{print $14 + $15}' "/proc/$cpid/stat" 2>/dev/null || echo "$last")
      last=${s:-$last}
      sleep 0.02
    done
    wait "$tpid"
    read -r u sy wall < "$tmp/time"
    python3 - "$(basename "$(dirname "$b")")/$(basename "$b")" "$last" "$tick" "$u" "$sy" "$wall" >> "$tmp/rows" <<'PY'
import sys
b, last, tick, u, s, wall = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
coord = last / tick
total = u + s
print(f"{b}\t{coord:.2f}\t{total:.2f}\t{100 * coord / max(total - coord, 1e-9):.1f}\t{wall:.1f}")
PY
    tail -1 "$tmp/rows" | awk -F'\t' '{printf "| %s | %s | %s | %s %% | %s |\n", $1, $2, $3, $4, $5}'
  done
done
python3 - "$tmp/rows" <<'PY'
import sys, statistics, collections
by = collections.defaultdict(list)
for line in open(sys.argv[1]):
    b, c, t, ratio, w = line.split("\t")
    by[b].append(float(ratio))
for b, v in by.items():
    print(f"median coordinator / worker, {b}: {statistics.median(v):.1f} % (range {min(v):.1f}–{max(v):.1f} %, {len(v)} runs)")
PY
