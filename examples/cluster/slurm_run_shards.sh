#!/bin/bash
# A curriculum whose evaluation is played in shards: one job trains up to the evaluation, an
# array plays its shards into the run folder, and one job resumes the run, which takes the
# shards as the stage's rows and runs on (diagnosis, targeted training, the next evaluation).
# Run this script itself on a login node: it submits the three jobs with their dependencies.
#
#   bash examples/cluster/slurm_run_shards.sh
#
set -euo pipefail

ENGINE=${ENGINE:-./target/release/engine}
CURRICULUM=${CURRICULUM:-curricula/spatial_adaptive.ron}
RUN=${RUN:-runs/spatial_adaptive}
STAGE=${STAGE:-eval_full}
SHARDS=${SHARDS:-8}

train=$(sbatch --parsable --cpus-per-task=2 --time=12:00:00 --job-name=soccer-train \
    --wrap "$ENGINE run $CURRICULUM --out $RUN --until $STAGE")
shards=$(sbatch --parsable --dependency=afterok:"$train" --array=0-$((SHARDS - 1)) \
    --cpus-per-task=2 --time=01:00:00 --job-name=soccer-shards \
    --wrap "$ENGINE run $CURRICULUM --resume $RUN --shard slurm")
sbatch --dependency=afterok:"$shards" --cpus-per-task=2 --time=12:00:00 \
    --job-name=soccer-rest --wrap "$ENGINE run $CURRICULUM --resume $RUN"
