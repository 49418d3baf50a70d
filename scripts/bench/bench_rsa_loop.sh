#!/usr/bin/env bash
# The rejection-free RSA loop against an earlier commit's, side by side in one run (issue 32,
# item 1; docs/rsa.md#stream-versions).
#
# 1. Per event, same state: `bench_rsa versions` brings a lattice (L = 1e5, thesis convention)
#    to t = T0 and runs the same span of attempts from that state in stream version 1 and 2,
#    alternated rep by rep: events, on-CPU time and ns per event of each.
# 2. Whole runs, like work: one lattice from empty to t = T_MAX (const:P, L = 1e5), this
#    commit's `bench_rsa ensemble` (stream 2, and stream 1) against BASE's (the loop before
#    stream 2 existed), alternated ROUNDS times; user+sys CPU seconds from /usr/bin/time and
#    the ratio BASE/this per round.
#
# 3. With INSTRUCTIONS=1 (needs valgrind): instructions per event of stream 2 at P_des = 0.01
#    from the state of part 1 (callgrind's count of a run with 4 reps minus one with none, over
#    the events of the 4 reps), a figure that does not depend on the machine's load.
#
# Usage: [INSTRUCTIONS=1] scripts/bench/bench_rsa_loop.sh [BASE [ROUNDS [T_MAX]]]
#   BASE default 1d88727 (the last commit before stream 2), ROUNDS 5, T_MAX 30000.
# BASE is built in target/bench-base (a git worktree, removed at the end).
set -euo pipefail
cd "$(dirname "$0")/../.."
base=${1:-1d88727}
rounds=${2:-5}
t_max=${3:-30000}
cargo build --release -p granular-worker --example bench_rsa
new=target/release/examples/bench_rsa
tree=target/bench-base
git worktree remove --force "$tree" 2>/dev/null || true
git worktree add --detach "$tree" "$base" >/dev/null
trap 'git worktree remove --force "$tree" 2>/dev/null || true' EXIT
(cd "$tree" && CARGO_TARGET_DIR=../bench-base-target cargo build --release -p granular-worker --example bench_rsa)
old=target/bench-base-target/release/examples/bench_rsa

echo "## per event, same state (this commit, stream 1 against stream 2)"
for p in 0.01 0.001; do
    t0=$([ "$p" = 0.01 ] && echo 10000 || echo 100000)
    span=$([ "$p" = 0.01 ] && echo 40000000 || echo 400000000)
    "$new" versions thesis "$p" 100000 "$t0" "$span" 20
done

cpu() { # user+sys seconds of a command
    /usr/bin/time -f "%U %S" "$@" 2>&1 >/dev/null | tail -1 | awk '{print $1 + $2}'
}
echo "## whole runs: one lattice, L = 1e5, const:0.01, t = 0 .. $t_max, thesis convention"
echo "| round | $base (s) | stream 1 (s) | stream 2 (s) | $base / stream 2 |"
echo "|---|---|---|---|---|"
for r in $(seq 1 "$rounds"); do
    b=$(cpu "$old" ensemble const:0.01 100000 "$t_max" 1 1 0.88 fast thesis)
    s1=$(cpu "$new" ensemble const:0.01 100000 "$t_max" 1 1 0.88 fast thesis 1)
    s2=$(cpu "$new" ensemble const:0.01 100000 "$t_max" 1 1 0.88 fast thesis 2)
    echo "| $r | $b | $s1 | $s2 | $(awk -v a="$b" -v c="$s2" 'BEGIN { printf "%.2f", a / c }') |"
done

if [ "${INSTRUCTIONS:-0}" = 1 ]; then
    echo "## instructions per event (stream 2, thesis, L = 1e5, P_des = 0.01, from t = 10000; callgrind)"
    count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 | awk '/Collected/ {print $4}'; }
    zero=$(count "$new" versions thesis 0.01 100000 10000 40000000 0 2)
    four=$(count "$new" versions thesis 0.01 100000 10000 40000000 4 2)
    events=$("$new" versions thesis 0.01 100000 10000 40000000 4 2 | awk '/stream 2/ {print $3}')
    awk -v a="$zero" -v b="$four" -v e="$events" 'BEGIN { printf "%.1f instructions per event (%d events)\n", (b - a) / e, e }'
fi
