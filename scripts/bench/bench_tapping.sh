#!/usr/bin/env bash
# Benchmark of the tapping engine against the thesis's own program (Tapsphb.cpp, built from
# ../shared/peers/tapsphb by its build.sh into a temporary directory, tangent bug fixed), per
# STEADY tap, side by side in one run on the same machine: N = 1000, xi = 3 %, types A and B.
#
#   scripts/bench/bench_tapping.sh [OUTDIR]        (default: figures/tapping)
#
# What is compared. The program's pouring (settle 0) and tap 1 carry a one-off overlap elimination
# (all N^2 pairs, repeatedly), so they are reported apart and not used in the ratio. Its steady
# taps 2..STEADY+1 are timed from /proc/<pid>/stat (utime + stime) at the moment each tap's block
# appears in its finals.txt. The engine's steady taps are timed through `granular run tapping`
# (one replica, one worker; coordinator and worker CPU both counted, as the children's rusage of
# /usr/bin/time): (CPU of 1 + STEADY taps - CPU of 1 tap) / STEADY, i.e. the mean of the same taps
# 2..STEADY+1. The engine is run while the program is in its steady taps (both nice 10, one core
# each), so both see the same machine. RUNS runs per type with seeds 1..RUNS, the types
# alternated; the program's cost varies a lot from packing to packing.
#
# The program is run as a copy instrumented by scripts/bench/tapsphb_count.py (seed from TAPSPHB_SEED,
# collisions counted by kind per settle: a few increments per collision). PEER_PLAIN=1 times the
# program exactly as build.sh makes it instead (seeded from the clock; no collision kinds). The
# engine's collisions by kind come from an untimed run of the same seed with --diagnostics (the
# same trajectory), for each of ENGINE_RULES.
#
# Environment:
#   GRANULAR_SHARED  the shared project directory (default: <repo>/../shared)
#   DISKS            N (default 1000)
#   TYPES            the types (default "a b")
#   RUNS             runs per type (default 3), seeds 1..RUNS
#   SEEDS            the seeds instead (e.g. "2 3"; invocations with different SEEDS or TYPES
#                    can run at once into different OUTDIRs and bench_tapping_table.py joins
#                    their bench_runs.txt)
#   STEADY           steady taps per run (default 4: taps 2-5)
#   ENGINE_REPEATS   engine measurements per run (default 3; the median is used)
#   ENGINE_RULES     the engine's rule presets to time and count (default "engine program":
#                    its default rules and the program's, `--rules`)
#   GRANULAR_BIN     the granular binary to time (default: a fresh release build)
#   SCALING=1        also: taps/hour for xi = 0.1, 1, 3 % (type A, N = 1000) and the projected
#                    wall time of the whole of the thesis's table 4.2 on 2 cores (scaling.txt),
#                    and the cost per tap for N = 250 ... MAX_N (default 16000) for each of
#                    ENGINE_RULES (scripts/bench/bench_tapping_scaling.sh: scaling_n*.txt)
#   OVERHEAD=1       also: the coordinator's CPU against the worker's in one-replica runs
#                    (scripts/bench/bench_coordinator_overhead.sh: overhead_runs.txt)
#   PROFILE=1        also: a perf sampling profile of 10 taps (type A, xi = 3 %), the top
#                    symbols in OUTDIR/profile.txt (needs perf)
#
# Writes OUTDIR/bench.md (tables; with the cost against N and the coordinator overhead from
# OUTDIR/scaling_n*.txt and OUTDIR/overhead_runs.txt when present) and OUTDIR/bench_runs.txt (one
# line per settle and per engine measurement: the raw data the tables are made from).
set -euo pipefail
root=$(git rev-parse --show-toplevel)
shared=${GRANULAR_SHARED:-$root/../shared}
out=${1:-$root/figures/tapping}
runs=${RUNS:-3}
types=${TYPES:-a b}
disks=${DISKS:-1000}
steady=${STEADY:-4}
engine_repeats=${ENGINE_REPEATS:-3}
engine_rules=${ENGINE_RULES:-engine program}
mkdir -p "$out"
work=$(mktemp -d)
peer_pid=
cleanup() {
    if [ -n "$peer_pid" ]; then kill "$peer_pid" 2>/dev/null || true; fi
    rm -rf "$work"
}
trap cleanup EXIT

plain=$(bash "$shared/peers/tapsphb/build.sh" "$work/peer" | tail -1)
if [ "${PEER_PLAIN:-0}" = 1 ]; then
    peer=$plain
else
    python3 "$root/scripts/bench/tapsphb_count.py" "$work/peer/tapsphb.cpp" "$work/peer/count.cpp"
    g++ -O2 -o "$work/peer/tapsphb_count" "$work/peer/count.cpp" 2> "$work/peer/count.log"
    peer=$work/peer/tapsphb_count
fi
# GRANULAR_BIN: a frozen granular binary (granular-worker beside it) instead of a fresh build
if [ -z "${GRANULAR_BIN:-}" ]; then
    (cd "$root" && cargo build --release -q -p granular -p granular-worker)
fi
granular=${GRANULAR_BIN:-$root/target/release/granular}
tck=$(getconf CLK_TCK)
raw="$out/bench_runs.txt"
{
    echo "# scripts/bench/bench_tapping.sh: N = $disks, xi = 3 %, seeds $(echo ${SEEDS:-$(seq 1 "$runs")}), steady taps 2-$((steady + 1)), engine rules: $engine_rules"
    echo "# machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d)"
    echo "# program $( [ "${PEER_PLAIN:-0}" = 1 ] && echo plain || echo counting) copy"
    echo "# granular of commit $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- . ':!figures' || echo ' with uncommitted changes')${GRANULAR_BIN:+ (or the given GRANULAR_BIN)}"
} > "$raw"

# peer_cpu PID -> CPU seconds (user + system) of the process so far
peer_cpu() { awk -v t="$tck" '{ printf "%.3f", ($14 + $15) / t }' "/proc/$1/stat"; }

# watch_blocks RUNDIR PID LAST: one line "block=K cpu_s=X" per block of finals.txt as it appears, until
# block LAST; then the program is stopped (its further settles are not needed).
watch_blocks() {
    local dir=$1 pid=$2 last=$3 seen=0 now
    while kill -0 "$pid" 2>/dev/null; do
        now=$(grep -c '^[0-9]*:$' "$dir/finals.txt" 2>/dev/null || true)
        now=${now:-0}
        if [ "$now" -gt "$seen" ]; then
            local c; c=$(peer_cpu "$pid" 2>/dev/null) || break
            while [ "$seen" -lt "$now" ]; do echo "block=$seen cpu_s=$c"; seen=$((seen + 1)); done
            if [ "$seen" -gt "$last" ]; then kill "$pid"; break; fi
        fi
        sleep 0.2
    done > "$dir/cpu.log"
}

# engine_cpu TYPE SEED TAPS RULES -> "cpu_s" of one `granular run tapping` (coordinator + worker)
engine_cpu() {
    local f="$work/engine_$1_$2_$3_$4"
    /usr/bin/time -f '%U %S' -o "$f.time" nice -n 10 "$granular" run tapping --type "$1" \
        --disks "$disks" --xi 3 --taps "$3" --replicas 1 --workers 1 --seed "$2" --rules "$4" \
        --out "$f.mcap" --force > /dev/null 2>&1
    awk '{ printf "%.3f", $1 + $2 }' "$f.time"
}

# engine_kinds TYPE SEED TAPS RULES: one line per tap of the engine's collisions by kind, from an
# untimed run with --diagnostics (the same trajectory as the timed runs)
engine_kinds() {
    local f="$work/kinds_$1_$2_$3_$4"
    "$granular" run tapping --type "$1" --disks "$disks" --xi 3 --taps "$3" --replicas 1 \
        --workers 1 --seed "$2" --rules "$4" --diagnostics --out "$f.mcap" --force > /dev/null 2>&1
    "$granular" inspect --json "$f.mcap" | python3 -c '
import json, sys
series = {p["observable"]: p for p in json.load(sys.stdin)["points"]}
names = [n for n in series if n == "collisions" or n.startswith("collisions_")]
for k, tap in enumerate(series["collisions"]["axis"]):
    print("tap=%d " % tap + " ".join("%s=%d" % (n, series[n]["mean"][k]) for n in names))' \
        | sed "s/^/engine_kinds type=$1 seed=$2 rules=$4 /"
}

for seed in ${SEEDS:-$(seq 1 "$runs")}; do
    for type in $types; do
        if [ "$type" = a ]; then eps=0.6; mu=0.4; else eps=0.9; mu=0.2; fi
        run="$work/run_${type}_$seed"
        mkdir -p "$run"
        printf 'n\n%s\n0.5\n0.5\n%s\n%s\n100000000\n%s\n1\n3\n0.02\n' "$disks" "$eps" "$mu" \
            "$((steady + 3))" > "$run/answers"
        ( cd "$run" && TAPSPHB_SEED=$seed exec nice -n 10 "$peer" < answers > /dev/null 2>&1 ) &
        peer_pid=$!
        watch_blocks "$run" "$peer_pid" "$((steady + 1))" &
        watcher=$!
        # The engine runs while the program is in its steady taps.
        until grep -q '^block=1 ' "$run/cpu.log" 2>/dev/null || ! kill -0 "$peer_pid" 2>/dev/null; do
            sleep 1
        done
        for rules in $engine_rules; do
            for rep in $(seq 1 "$engine_repeats"); do
                one=$(engine_cpu "$type" "$seed" 1 "$rules")
                many=$(engine_cpu "$type" "$seed" "$((steady + 1))" "$rules")
                echo "engine type=$type seed=$seed rules=$rules rep=$rep cpu_1_tap=$one cpu_$((steady + 1))_taps=$many steady_cpu_s=$(echo "($many - $one) / $steady" | bc -l | xargs printf '%.4f')" >> "$raw"
            done
        done
        wait "$watcher" || true
        wait "$peer_pid" 2>/dev/null || true
        peer_pid=
        sed "s/^/program type=$type seed=$seed /" "$run/cpu.log" >> "$raw"
        if [ -f "$run/colkinds.txt" ]; then
            sed "s/^/program_kinds type=$type seed=$seed /" "$run/colkinds.txt" >> "$raw"
        fi
        for rules in $engine_rules; do
            engine_kinds "$type" "$seed" "$((steady + 1))" "$rules" >> "$raw"
        done
    done
done

if [ "${SCALING:-0}" = 1 ] || [ "${PROFILE:-0}" = 1 ]; then
    (cd "$root" && cargo build --release -q -p granular-worker --example bench_tapping)
    ours="${CARGO_TARGET_DIR:-$root/target}/release/examples/bench_tapping"
fi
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
    } > "$out/scaling.txt"
    rm -f "$out/scaling.txt.part"
    # Cost against N (item 4): the scaling script, for each of the engine's rule presets.
    for rules in $engine_rules; do
        MAX_N=${MAX_N:-16000} RULES=$rules bash "$root/scripts/bench/bench_tapping_scaling.sh" "$out" > /dev/null
    done
fi
if [ "${OVERHEAD:-0}" = 1 ]; then
    # Coordinator CPU against worker CPU in a one-replica run (item 5).
    bash "$root/scripts/bench/bench_coordinator_overhead.sh" "$granular" > "$out/overhead_runs.txt"
fi

python3 "$root/scripts/bench/bench_tapping_table.py" "$raw" "$steady" "$out" > "$out/bench.md"

if [ "${PROFILE:-0}" = 1 ]; then
    perf record -q -F 999 -g -o "$work/perf.data" "$ours" a 1000 3 10 4 > /dev/null 2>&1
    perf report -q -i "$work/perf.data" --no-children --sort symbol --percent-limit 1.5 \
        --stdio -g none 2>/dev/null | sed 's/ *$//' | grep -v '^$' > "$out/profile.txt"
fi
cat "$out/bench.md"
