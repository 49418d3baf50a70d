#!/bin/bash
# One shard of a granular run, as a Slurm job-array task: task I of N runs
# `granular run … --shard I/N` into $GRANULAR_RUN_DIR/shard-I.mcap. Submit with submit.sh (which
# also queues the dependent merge), or by hand:
#
#   sbatch --array=0-$((N-1)) --export=ALL,GRANULAR_RUN_DIR=DIR,GRANULAR_ARGS="fractional …" \
#          scripts/slurm/shards.sbatch
#
# Environment: GRANULAR_RUN_DIR (output directory, shared by every node), GRANULAR_ARGS (the
# `granular run` arguments, the same for every shard), GRANULAR_BIN (directory of `granular`
# and `granular-worker`; default: on PATH). Each task uses the CPUs Slurm gives it
# (--cpus-per-task) as its worker count.
#SBATCH --job-name=granular-shard
#SBATCH --output=%x-%A_%a.out
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${GRANULAR_RUN_DIR:?set GRANULAR_RUN_DIR}" "${GRANULAR_ARGS:?set GRANULAR_ARGS}"
: "${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-N-1)}"
granular="${GRANULAR_BIN:+$GRANULAR_BIN/}granular"
count="${SLURM_ARRAY_TASK_COUNT:?}"
index="$SLURM_ARRAY_TASK_ID"
workers="${SLURM_CPUS_PER_TASK:-1}"
# shellcheck disable=SC2086 # GRANULAR_ARGS is a list of arguments
exec "$granular" run $GRANULAR_ARGS --quiet --workers "$workers" \
    --shard "$index/$count" --out "$GRANULAR_RUN_DIR/shard-$index.mcap" --force
