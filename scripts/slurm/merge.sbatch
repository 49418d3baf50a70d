#!/bin/bash
# The merge of a sharded granular run: `granular merge` of every shard-*.mcap in
# $GRANULAR_RUN_DIR into $GRANULAR_RUN_DIR/run.mcap. Queued by submit.sh with
# --dependency=afterok:<array job> so it starts once every shard succeeded; merge itself
# refuses (exit 2) a set with a shard missing, duplicated or from another run.
#SBATCH --job-name=granular-merge
#SBATCH --output=%x-%j.out
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${GRANULAR_RUN_DIR:?set GRANULAR_RUN_DIR}"
granular="${GRANULAR_BIN:+$GRANULAR_BIN/}granular"
shopt -s nullglob
shards=("$GRANULAR_RUN_DIR"/shard-*.mcap)
"$granular" merge "${shards[@]}" --out "$GRANULAR_RUN_DIR/run.mcap" --force
"$granular" inspect "$GRANULAR_RUN_DIR/run.mcap" | head -n 20
