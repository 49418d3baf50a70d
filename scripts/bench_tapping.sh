#!/usr/bin/env bash
# Benchmark of the tapping engine (worker/src/models/tapping) against the thesis's own program
# (Tapsphb.cpp, built from ../shared/peers/tapsphb, tangent bug fixed), side by side in one run
# on the same machine: N = 1000, types A and B, xi = 3 %.
#
#   scripts/bench_tapping.sh [OUTDIR]        (default: figures/tapping)
#
# Environment:
#   GRANULAR_SHARED  the shared project directory (default: <repo>/../shared)
#   OUR_TAPS         taps of the engine per type (default 20, after the initial packing)
#   PEER_SETTLES     settles of the peer per type (default 3: its initial pouring + 2 taps;
#                    each takes 10-60 s depending on the machine's load)
#   SCALING=1        also: taps/hour for xi = 0.1, 1, 3 % (type A, N = 1000), the projected
#                    wall time of the whole of the thesis's table 4.2 on 2 cores, and the cost
#                    per tap for N = 250 ... 16000 (engine only)
#   PROFILE=1        also: a perf sampling profile of 10 taps (type A, xi = 3 %), the top
#                    symbols in OUTDIR/profile.txt (needs perf)
#
# Writes OUTDIR/bench.md (tables), OUTDIR/ours_<type>.txt, OUTDIR/peer_<type>.txt and, with
# SCALING=1, OUTDIR/scaling.txt. Both are single-threaded. The comparison uses CPU time
# (user + system) of each process, which other load on a shared machine disturbs far less than
# the wall clock; wall-clock figures are in the raw files.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
shared=${GRANULAR_SHARED:-$root/../shared}
out=${1:-$root/figures/tapping}
our_taps=${OUR_TAPS:-20}
peer_settles=${PEER_SETTLES:-3}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

peer=$(bash "$shared/peers/tapsphb/build.sh" "$work/peer" | tail -1)
(cd "$root" && cargo build --release -q -p granular-worker --example bench_tapping)
ours="$root/target/release/examples/bench_tapping"

field() { # field KEY FILE -> value of key=value on the summary line
    grep '^summary' "$2" | tr ' ' '\n' | sed -n "s/^$1=//p"
}

{
    echo "# Tapping engine vs the thesis's program (N = 1000, xi = 3 %)"
    echo
    echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d)."
    echo "Both single-threaded, run back to back. Engine: $our_taps taps after its initial packing;"
    echo "peer: $peer_settles settles (its initial pouring counts as one)."
    echo
    echo "| type | program | collisions/settle | CPU s/settle | collisions/CPU s | speed-up per settle |"
    echo "|---|---|---|---|---|---|"
} > "$out/bench.md"

for type in a b; do
    if [ "$type" = a ]; then eps=0.6; mu=0.4; else eps=0.9; mu=0.2; fi
    "$ours" "$type" 1000 3 "$our_taps" 1 > "$out/ours_$type.txt"
    run="$work/run_$type"
    mkdir -p "$run"
    (cd "$run" && printf 'n\n1000\n0.5\n0.5\n%s\n%s\n100000000\n%s\n1\n3\n0.02\n' \
        "$eps" "$mu" "$peer_settles" | /usr/bin/time -f 'cpu %U %S wall %e' -o "$run/time" \
        "$peer" > /dev/null 2>&1)
    cp "$run/stats.txt" "$out/peer_$type.txt"
    cat "$run/time" >> "$out/peer_$type.txt"
    peer_secs=$(awk '/^cpu/ {print ($2 + $3) / '"$peer_settles"'}' "$run/time")
    peer_coll=$(sed -n 's/^Collisions per tap: //p' "$run/stats.txt")
    our_secs=$(field cpu_seconds_per_tap "$out/ours_$type.txt")
    our_coll=$(field collisions_per_tap "$out/ours_$type.txt")
    our_rate=$(field cpu_collisions_per_second "$out/ours_$type.txt")
    printf '| %s | engine | %.0f | %.3f | %.3g | %.0f× |\n' "$type" "$our_coll" "$our_secs" \
        "$our_rate" "$(echo "$peer_secs / $our_secs" | bc -l)" >> "$out/bench.md"
    printf '| %s | thesis program | %.0f | %.2f | %.3g | 1 |\n' "$type" "$peer_coll" "$peer_secs" \
        "$(echo "$peer_coll / $peer_secs" | bc -l)" >> "$out/bench.md"
    echo "peer $type stopping:" >> "$out/bench.md.tail"
    sed -n '2,$p' "$run/stats.txt" | sed 's/^/    /' >> "$out/bench.md.tail"
done
{
    echo
    echo "Peer's stopping statistics (all its settles):"
    echo
    cat "$out/bench.md.tail"
} >> "$out/bench.md"
rm -f "$out/bench.md.tail"

if [ "${SCALING:-0}" = 1 ]; then
    {
        echo "# taps per hour, type A, N = 1000"
        for xi in 0.1 1 3; do
            "$ours" a 1000 "$xi" 10 2 | grep '^summary'
        done | tee "$out/scaling.txt.part"
        # Table 4.2: 9 xi x 2 types x 8 replicas, each run long enough to relax: 6 tau_r of the
        # thesis (at least 200 taps); the cost of a tap taken from the nearest measured xi
        # (type B from type A: its settles cost about the same, see bench.md).
        awk '/^summary/ { for (i = 1; i <= NF; i++) { split($i, kv, "="); f[kv[1]] = kv[2] }
                          x = f["xi"]; sub("%", "", x); cpu[x] = f["cpu_seconds_per_tap"] }
             END {
               split("0.1 0.2 0.3 0.5 0.7 1 2 3 5", xs, " ")
               split("163 78 67 42 31 26 19 17 13", ta, " "); split("95 45 32 22 17 14 10 7 5", tb, " ")
               total = 0
               for (k = 1; k <= 9; k++) {
                 x = xs[k] + 0; c = (x < 0.5) ? cpu["0.1"] : (x < 2 ? cpu["1"] : cpu["3"])
                 na = 6 * ta[k]; if (na < 200) na = 200; nb = 6 * tb[k]; if (nb < 200) nb = 200
                 total += 8 * (na + nb) * c
               }
               printf "table_4_2 taps_rule=max(200,6*tau_r) cpu_hours=%.2f wall_hours_on_2_cores=%.2f\n", total / 3600, total / 7200
             }' "$out/scaling.txt.part" 
        echo "# cost per tap against N, type A, xi = 3 %"
        for n in 250 500 1000 2000 4000 8000 16000; do
            taps=5; [ "$n" -ge 8000 ] && taps=2
            "$ours" a "$n" 3 "$taps" 3 | grep '^summary'
        done
    } > "$out/scaling.txt"
    rm -f "$out/scaling.txt.part"
fi

if [ "${PROFILE:-0}" = 1 ]; then
    perf record -q -F 999 -g -o "$work/perf.data" "$ours" a 1000 3 10 4 > /dev/null 2>&1
    perf report -q -i "$work/perf.data" --no-children --sort symbol --percent-limit 1.5 \
        --stdio -g none 2>/dev/null | sed 's/ *$//' | grep -v '^$' > "$out/profile.txt"
fi
cat "$out/bench.md"
