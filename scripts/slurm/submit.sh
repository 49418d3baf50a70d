#!/bin/bash
# Submits a sharded granular run to Slurm: an array of N shard jobs and a merge job that
# depends on all of them (afterok).
#
#   scripts/slurm/submit.sh N RUN_DIR [--cpus C] -- fractional --realizations 1000000 …
#
# RUN_DIR must be visible to every node (a shared file system); the binaries are taken from
# GRANULAR_BIN (default: target/release of this checkout). Prints the two job ids.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ $# -lt 3 ]; then
    echo "usage: $0 N RUN_DIR [--cpus C] -- granular-run-args…" >&2
    exit 2
fi
n="$1"; dir="$2"; shift 2
cpus=1
if [ "${1:-}" = "--cpus" ]; then cpus="$2"; shift 2; fi
[ "${1:-}" = "--" ] && shift
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
bin="${GRANULAR_BIN:-$(cd "$here/../.." && pwd)/target/release}"
export GRANULAR_RUN_DIR="$dir" GRANULAR_BIN="$bin" GRANULAR_ARGS="$*"
array=$(sbatch --parsable --array="0-$((n - 1))" --cpus-per-task="$cpus" \
    --chdir="$dir" --export=ALL "$here/shards.sbatch")
merge=$(sbatch --parsable --dependency="afterok:$array" --chdir="$dir" --export=ALL \
    "$here/merge.sbatch")
echo "shards: job $array (array 0-$((n - 1))), merge: job $merge"
