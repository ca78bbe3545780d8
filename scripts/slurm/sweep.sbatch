#!/usr/bin/env bash
# The Tables sweep as a Slurm job array: one task per shard.
#
#   sbatch --array=0-15 \
#     --export=ALL,LARSON=$PWD/target/release/larson,OUT_DIR=$PWD/shards,SWEEP_ARGS="--seeds 16" \
#     scripts/slurm/sweep.sbatch
#   larson sweep merge shards/ --seeds 16 --shards 16 --out shards/merged.csv
#
# Each task runs `larson sweep --shard $SLURM_ARRAY_TASK_ID/N` into its own CSV
# under OUT_DIR. N is the array's task count (or SHARDS). A task that dies
# keeps the rows it finished; resubmitting only the missing task ids
# (sbatch --array=2,5 …) resumes those files and completes the table.
#SBATCH --job-name=larson-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=slurm-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=0-(N-1)}"
LARSON="${LARSON:-larson}"
SHARDS="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set SHARDS when the array is not 0-(N-1)}}"
OUT_DIR="${OUT_DIR:-sweep-shards}"
mkdir -p "$OUT_DIR"
# shellcheck disable=SC2086  # SWEEP_ARGS holds several flags
exec "$LARSON" sweep \
  --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$OUT_DIR/shard-${SLURM_ARRAY_TASK_ID}-of-${SHARDS}.csv" \
  --no-charts --quiet ${SWEEP_ARGS:-}
