#!/usr/bin/env bash
# --target-sem against a run of fixed size, side by side in one run (issue 20): for each S
# (default 1e-3 and 3e-4), the default fractional points (4 γ) run with --target-sem S and a
# cap of CAP realizations per point, then a fixed-size run with as many realizations per point
# as the slowest point needed (the smallest fixed size that reaches S at every point, to the
# target run's unit). Prints realizations and wall time of both, and checks that the fixed run
# does reach S.  Usage: scripts/bench/bench_target_sem.sh [S…]   (env: CAP, WORKERS, OUT)
set -euo pipefail
cd "$(dirname "$0")/../.."
G=target/release/granular
[ -x "$G" ] || cargo build --release --workspace --bins -q
out=${OUT:-$(mktemp -d)}
workers=${WORKERS:-2}
[ $# -gt 0 ] || set -- 1e-3 3e-4
wall() { local s e; s=$(date +%s.%N); "$@" >/dev/null; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
for s in "$@"; do
  cap=${CAP:-$(python3 -c "print(int(min(500000, max(20000, 30 / float('$s') ** 2 * 1e-3))))")}
  t=$(wall $G run fractional --target-sem "$s" --realizations "$cap" --workers "$workers" --quiet --force --out "$out/target-$s.mcap")
  n=$($G inspect "$out/target-$s.mcap" --json | python3 -c "import json,sys; d=json.load(sys.stdin); print(max(t['realizations'] for t in d['target']))")
  f=$(wall $G run fractional --realizations "$n" --workers "$workers" --quiet --force --out "$out/fixed-$s.mcap")
  python3 - "$s" "$cap" "$t" "$f" "$out/target-$s.mcap" "$out/fixed-$s.mcap" "$G" <<'PY'
import json, subprocess, sys
s, cap, t, f, target, fixed, g = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), *sys.argv[5:]
d = json.loads(subprocess.check_output([g, "inspect", target, "--json"]))
e = json.loads(subprocess.check_output([g, "inspect", fixed, "--json"]))
print(f"== S = {s:g} (cap {cap} per point)")
for r in d["target"]:
    print(f"  {r['label']:<12} target run: {r['realizations']:>7} realizations, sem {r['sem']:.4e} ({'reached' if r['reached'] else 'NOT reached'})")
tn = sum(r["realizations"] for r in d["target"])
n = max(r["realizations"] for r in d["target"])
worst = max(max(x for x in p["sem"] if x is not None) for p in e["points"])
print(f"  target run: {tn} realizations in all, {t:.1f} s wall")
print(f"  fixed run:  {4 * n} realizations ({n} per point), {f:.1f} s wall, largest sem {worst:.4e} ({'≤' if worst <= s else '>'} S)")
print(f"  ratio fixed/target: realizations {4 * n / tn:.2f}, wall {f / t:.2f}")
PY
done
