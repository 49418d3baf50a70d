#!/usr/bin/env bash
# The fractional default run (`granular run fractional`: 4 gamma x 10^4 realizations, on the
# available cores) timed as a whole, for one binary or two alternated (A B A B ..., so both see
# the same machine), with a check that both write the same ensembles (issue 17, item 6).
#
# Usage: scripts/bench/bench_fractional_default.sh [GRANULAR_A [GRANULAR_B]]
#   (default A = target/release/granular; each binary needs its granular-worker beside it)
#   RUNS (default 5); ARGS_A, ARGS_B: more flags for `granular run fractional` of A and of B
#   (e.g. ARGS_B="--stream 1": the version-1 stream, whose ensembles must be identical to those
#   of a binary from before stream versions).
# Per run: user + system CPU of the run (coordinator and the workers it reaps) and wall time,
# from /usr/bin/time. Prints one row per run, the medians, and with two binaries the median of
# the per-pair ratios B/A. A binary is named by its directory and file.
set -euo pipefail
cd "$(dirname "$0")/../.."
bins=("${@:-target/release/granular}")
runs=${RUNS:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
name() { echo "$(basename "$(dirname "$1")")/$(basename "$1")"; }
echo "# $(date -u +%F), load average $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo "# granular run fractional (defaults), $runs runs per binary, alternated"
echo "| run | binary | CPU s | wall s |"
echo "|---|---|---|---|"
for ((r = 1; r <= runs; r++)); do
  for k in "${!bins[@]}"; do
    b=${bins[$k]}
    if [ "$k" = 0 ]; then extra=${ARGS_A:-}; else extra=${ARGS_B:-}; fi
    # shellcheck disable=SC2086 # the extra flags are words
    /usr/bin/time -f '%U %S %e' -o "$tmp/time" "$b" run fractional --quiet --force \
      --out "$tmp/run$k.mcap" $extra > /dev/null
    read -r u s w < "$tmp/time"
    cpu=$(echo "$u + $s" | bc -l)
    printf '%s\t%s\t%s\t%s\n' "$r" "$k" "$cpu" "$w" >> "$tmp/rows"
    printf '| %s | %s | %.2f | %.2f |\n' "$r" "$(name "$b")" "$cpu" "$w"
  done
done
for k in "${!bins[@]}"; do
  "${bins[$k]}" inspect --json "$tmp/run$k.mcap" | python3 -c \
    'import json, sys; print(json.dumps(json.load(sys.stdin)["points"], sort_keys=True))' > "$tmp/points$k.json"
done
python3 - "$tmp/rows" "${#bins[@]}" "$(name "${bins[0]}")" "$(name "${bins[-1]}")" <<'PY'
import statistics as st, sys
rows = [l.split("\t") for l in open(sys.argv[1])]
n, a_name, b_name = int(sys.argv[2]), sys.argv[3], sys.argv[4]
by = {k: [(float(c), float(w)) for r, kk, c, w in rows if int(kk) == k] for k in range(n)}
for k, v in by.items():
    name = a_name if k == 0 else b_name
    print(f"median {name}: CPU {st.median(c for c, _ in v):.2f} s, wall {st.median(w for _, w in v):.2f} s ({len(v)} runs)")
if n == 2:
    cpu = [b[0] / a[0] for a, b in zip(by[0], by[1])]
    wall = [b[1] / a[1] for a, b in zip(by[0], by[1])]
    print(f"ratio {b_name} / {a_name}, per pair: CPU median {st.median(cpu):.3f} ({min(cpu):.3f}–{max(cpu):.3f}), "
          f"wall median {st.median(wall):.3f} ({min(wall):.3f}–{max(wall):.3f})")
PY
if [ "${#bins[@]}" = 2 ]; then
  if cmp -s "$tmp/points0.json" "$tmp/points1.json"; then
    echo "ensembles: identical"
  else
    # two different streams: their ensembles must agree within their errors, bin by bin
    python3 - "$tmp/points0.json" "$tmp/points1.json" <<'PY'
import json, math, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
z = [(ma - mb) / math.hypot(sa, sb)
     for pa, pb in zip(a, b)
     for ma, mb, sa, sb in zip(pa["mean"], pb["mean"], pa["sem"], pb["sem"]) if sa > 0 or sb > 0]
print(f"ensembles: different; their difference over {len(z)} bins: largest |z| {max(map(abs, z)):.2f}, "
      f"mean z {sum(z) / len(z):+.3f}, |z| > 3 in {sum(abs(x) > 3 for x in z)}")
PY
  fi
fi
