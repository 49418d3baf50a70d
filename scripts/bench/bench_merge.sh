#!/bin/bash
# Merge benchmark: SHARDS shard files of REALIZATIONS fractional realizations each (defaults
# 100 and 10^4; one γ, the default 500 bins, t_max = 10^3 so that making the shards is quick:
# the merge's cost depends on the files' units and bins, not on how long a realization ran),
# then `granular merge` of all of them, timed with its peak RSS (GNU time), and checked against
# nothing but itself: the merged n per bin must be SHARDS × REALIZATIONS.
#
#   scripts/bench/bench_merge.sh [SHARDS [REALIZATIONS [OUT_DIR]]]
set -euo pipefail
shards="${1:-100}"
per="${2:-10000}"
root="$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
bin="${GRANULAR_BIN:-$root/target/release}"
dir="${3:-$(mktemp -d /tmp/granular-bench-merge.XXXXXX)}"
mkdir -p "$dir"
total=$((shards * per))
args=(run fractional --gamma 3/2 --t-max 1e3 --realizations "$total" --seed 3 --workers 2 --quiet)
echo "making $shards shards of $per realizations in $dir"
start=$(date +%s.%N)
for ((i = 0; i < shards; i++)); do
    "$bin/granular" "${args[@]}" --shard "$i/$shards" --out "$dir/s$i.mcap" --force >/dev/null
done
end=$(date +%s.%N)
echo "shards made in $(echo "$end - $start" | bc) s; $(du -sh "$dir" | cut -f1) in all"
/usr/bin/time -f "merge: wall %e s, peak RSS %M kB" \
    "$bin/granular" merge "$dir"/s*.mcap --out "$dir/merged.mcap" --force >/dev/null
n=$("$bin/granular" inspect "$dir/merged.mcap" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["points"][0]["n"][0])')
echo "merged n in bin 0: $n (want $total)"
[ "$n" = "$total" ]
ls -l "$dir/merged.mcap"
