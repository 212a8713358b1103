#!/bin/bash
# A large evaluation in shards, as a Slurm job array: each array task plays one contiguous block
# of the trials (--shard slurm reads SLURM_ARRAY_TASK_ID, _MIN, _STEP and _COUNT), then
# `engine merge` joins the shard files into exactly the rows one process would have written.
#
#   jid=$(sbatch --parsable examples/cluster/slurm_eval_shards.sh)
#   sbatch --dependency=afterok:$jid --wrap \
#       "./target/release/engine merge shards/eval_200/*.csv --out eval_200.csv"
#
#SBATCH --job-name=soccer-eval
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%x-%a.out
set -euo pipefail

ENGINE=${ENGINE:-./target/release/engine}
SCENARIO=${SCENARIO:-scenarios/eval_200.ron}
POLICY=${POLICY:-policies/walk_prior.bin}
OUT=${OUT:-shards/eval_200}

mkdir -p "$OUT"
"$ENGINE" eval "$SCENARIO" --policy "$POLICY" --time-limit 30 \
    --shard slurm --out "$OUT/$SLURM_ARRAY_TASK_ID.csv"
