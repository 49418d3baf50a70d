#!/bin/bash
# Checkpoint and resume benchmarks.
#
# 1. RSA (L = 10^5), whose lattices run whole (a lattice is its own checkpoint): an
#    uninterrupted run; the same run with its coordinator killed (SIGKILL) once half its units
#    are committed, then `granular resume`; the kept units, the resume's wall time against the
#    uninterrupted run's, the results compared bit for bit, and the share of the file the
#    per-unit exact sums (`/unit_sums`, what resume keeps) take.
# 2. Tapping (N = 1000, type A, xi = 3 %), whose replicas checkpoint every K taps (default 20):
#    the cost of checkpoints, measured at every tap (K = 1, 20x the default's rate) against none
#    (K = 0), runs alternated, CPU time of the whole process tree; the checkpoint size and the
#    file's share; a coordinator killed after its replicas' first checkpoints, resumed: the
#    taps kept and the resume's wall time, the results compared bit for bit.
#
#   scripts/bench/bench_checkpoint.sh [LATTICES [T_MAX]]     (defaults 8 and 10^4)
#   TAPS=40 REPEATS=2 scripts/bench/bench_checkpoint.sh      (tapping: taps per replica, repeats)
#   SKIP_RSA=1 scripts/bench/bench_checkpoint.sh             (the tapping part only)
#
# Times on a shared machine are noisy: the two runs are taken one after the other.
set -euo pipefail
lattices="${1:-8}"
tmax="${2:-10000}"
root="$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
bin="${GRANULAR_BIN:-$root/target/release}"
py="${GRANULAR_PYTHON:-$root/.venv/bin/python3}"
dir="$(mktemp -d /tmp/granular-bench-resume.XXXXXX)"
trap 'rm -rf "$dir"' EXIT
now() { date +%s.%N; }
if [ -z "${SKIP_RSA:-}" ]; then
args=(run rsa --lattice 100000 --lattices "$lattices" --t-max "$tmax" --seed 5 --workers 2 --quiet)
t0=$(now)
"$bin/granular" "${args[@]}" --out "$dir/whole.mcap" >/dev/null
t1=$(now)
echo "uninterrupted: $(echo "$t1 - $t0" | bc) s"
"$bin/granular" "${args[@]}" --out "$dir/killed.mcap" >/dev/null 2>&1 &
pid=$!
half=$((lattices / 2))
while :; do
    u=$("$bin/granular" inspect "$dir/killed.mcap" --json 2>/dev/null \
        | python3 -c 'import json,sys; print(json.load(sys.stdin)["units"])' 2>/dev/null || echo 0)
    [ "$u" -ge "$half" ] && break
    sleep 0.05
done
t2=$(now)
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
echo "killed after $(echo "$t2 - $t1" | bc) s with $u units committed"
"$bin/granular" resume "$dir/killed.mcap" --quiet >/dev/null
t3=$(now)
echo "resume: $(echo "$t3 - $t2" | bc) s (kept $("$bin/granular" inspect "$dir/killed.mcap" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["metadata"]["resume"]["kept_units"])') units)"
a=$("$bin/granular" inspect "$dir/whole.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))')
b=$("$bin/granular" inspect "$dir/killed.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))')
[ "$a" = "$b" ] && echo "resumed run == uninterrupted run (inspect --json points)" || { echo "MISMATCH"; exit 1; }
echo "file: $(stat -c %s "$dir/whole.mcap") bytes"
if [ -x "$py" ] && "$py" -c 'import mcap' 2>/dev/null; then
    "$py" - "$dir/whole.mcap" <<'PY'
import collections, sys
from mcap.reader import make_reader
c = collections.Counter()
with open(sys.argv[1], "rb") as f:
    for _, ch, m in make_reader(f).iter_messages():
        c[ch.topic.split("/")[1]] += len(m.data)
total = sum(c.values())
for k, v in c.most_common():
    print(f"  /{k}: {v} bytes uncompressed ({100 * v / total:.1f} %)")
PY
fi
# unit checkpoints: one unit of all lattices, its progress logged after every lattice
t6=$(now)
"$bin/granular" "${args[@]}" --unit-size "$lattices" --checkpoint-every 0 --out "$dir/u0.mcap" >/dev/null
t7=$(now)
"$bin/granular" "${args[@]}" --unit-size "$lattices" --checkpoint-every 1 --out "$dir/u1.mcap" >/dev/null
t8=$(now)
echo "one unit of $lattices lattices: $(echo "$t7 - $t6" | bc) s without unit checkpoints," \
     "$(echo "$t8 - $t7" | bc) s with one after every lattice;" \
     "file $(stat -c %s "$dir/u0.mcap") against $(stat -c %s "$dir/u1.mcap") bytes"
fi

echo
echo "== tapping: N = 1000, type A, xi = 3 %, 2 replicas (one per worker) =="
taps="${TAPS:-40}"
repeats="${REPEATS:-2}"
targs=(run tapping --taps "$taps" --replicas 2 --seed 3 --workers 2 --quiet --force)
cpu_of() { # cpu_of OUT ARGS...: CPU seconds (user + sys) of granular and its workers
    local out=$1; shift
    /usr/bin/time -f "%U %S" -o "$dir/time.txt" "$bin/granular" "$@" --out "$out" >/dev/null
    awk '{print $1 + $2}' "$dir/time.txt"
}
declare -A cpu
for r in $(seq "$repeats"); do
    for k in 0 1 20; do
        c=$(cpu_of "$dir/tap_k$k.mcap" "${targs[@]}" --checkpoint-every "$k")
        cpu[$k]="${cpu[$k]:-} $c"
    done
done
for k in 0 1 20; do
    echo "checkpoint every $k taps: CPU s per run:${cpu[$k]}"
done
python3 - "$taps" "${cpu[0]}" "${cpu[1]}" "${cpu[20]}" <<'PY'
import statistics as st, sys
taps = int(sys.argv[1])
c0, c1, c20 = (st.median(map(float, a.split())) for a in sys.argv[2:5])
print(f"median CPU: K=0 {c0:.2f} s, K=1 {c1:.2f} s, K=20 {c20:.2f} s")
per = (c1 - c0) / (2 * taps)
print(f"cost of one checkpoint (from K=1 against K=0): {1e3 * per:.2f} ms CPU "
      f"({100 * (c1 - c0) / c0:+.2f} % at every tap)")
print(f"overhead at the default K=20: {100 * (c1 - c0) / c0 / 20:+.3f} % (derived); "
      f"measured directly {100 * (c20 - c0) / c0:+.2f} % (within the noise)")
PY
for k in 0 1 20; do
    "$bin/granular" inspect "$dir/tap_k$k.mcap" --json | python3 -c '
import json, sys
t = json.load(sys.stdin)["metadata"]["timing"]
n, b = int(t["checkpoints"]), int(t["checkpoint_bytes"])
print(f"K={sys.argv[1]}: {n} checkpoints, {b / max(n, 1):.0f} bytes each, file {sys.argv[2]} bytes")
' "$k" "$(stat -c %s "$dir/tap_k$k.mcap")"
done
# a coordinator killed once both replicas have checkpointed twice (K = 5), then resumed
kargs=(run tapping --taps 100 --replicas 2 --seed 3 --workers 2 --quiet --force)
"$bin/granular" "${kargs[@]}" --checkpoint-every 0 --out "$dir/tap_whole.mcap" >/dev/null
"$bin/granular" "${kargs[@]}" --checkpoint-every 5 --out "$dir/tap_killed.mcap" >/dev/null 2>&1 &
pid=$!
while :; do
    n=$("$bin/granular" inspect "$dir/tap_killed.mcap" --json 2>/dev/null \
        | python3 -c 'import json,sys; print(json.load(sys.stdin).get("checkpoints", 0))' 2>/dev/null || echo 0)
    [ "${n:-0}" -ge 4 ] && break
    kill -0 "$pid" 2>/dev/null || { echo "the run ended before its 4th checkpoint"; exit 1; }
    sleep 0.05
done
kill -9 "$pid"; wait "$pid" 2>/dev/null || true
t4=$(now)
"$bin/granular" resume "$dir/tap_killed.mcap" --quiet >/dev/null
t5=$(now)
"$bin/granular" inspect "$dir/tap_killed.mcap" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)["metadata"]
c, k = d["resume"]["checkpoints_continued"], d["timing"]["steps_kept"]
print(f"killed after {sys.argv[1]} checkpoints; resume: {float(sys.argv[2]):.1f} s wall, "
      f"{c} replicas continued, {k} taps kept of {2 * (int(sys.argv[3]) + 1)}")
' "$n" "$(echo "$t5 - $t4" | bc)" 100
a=$("$bin/granular" inspect "$dir/tap_whole.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))')
b=$("$bin/granular" inspect "$dir/tap_killed.mcap" --json | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)["points"]))')
[ "$a" = "$b" ] && echo "resumed tapping run == run without checkpoints (inspect --json points)" || { echo "MISMATCH"; exit 1; }
