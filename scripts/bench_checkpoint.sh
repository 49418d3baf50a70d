#!/bin/bash
# Resume benchmark on RSA (L = 10^5): an uninterrupted run; the same run with its coordinator
# killed (SIGKILL) once half its units are committed, then `granular resume`; the kept units,
# the resume's wall time against the uninterrupted run's, the results compared bit for bit, and
# the share of the file the per-unit exact sums (`/unit_sums`, what resume keeps) take.
#
#   scripts/bench_checkpoint.sh [LATTICES [T_MAX]]     (defaults 8 and 10^4)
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
args=(run rsa --lattice 100000 --lattices "$lattices" --t-max "$tmax" --seed 5 --workers 2 --quiet)
now() { date +%s.%N; }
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
