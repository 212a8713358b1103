#!/bin/bash
# Seeds as a Slurm job array: one array task per seed, each running the whole curriculum into its
# own run folder runs/spatial_adaptive_seeds/seed_<S>, pooled into one report there as they
# finish (a failed seed resumes when its task runs again).
#
#   sbatch examples/cluster/slurm_seeds.sh
#
# Submit from the repository root, with the engine built (cargo build --release).
#SBATCH --job-name=soccer-seeds
#SBATCH --array=1-5
#SBATCH --cpus-per-task=2
#SBATCH --time=12:00:00
#SBATCH --output=slurm-%x-%a.out
set -euo pipefail

ENGINE=${ENGINE:-./target/release/engine}
CURRICULUM=${CURRICULUM:-curricula/spatial_adaptive.ron}
PARENT=${PARENT:-runs/spatial_adaptive_seeds}
SEED=$SLURM_ARRAY_TASK_ID

if [ -e "$PARENT/seed_$SEED/curriculum.sha256" ]; then
    "$ENGINE" run "$CURRICULUM" --resume "$PARENT" --seed "$SEED"
else
    "$ENGINE" run "$CURRICULUM" --out "$PARENT" --seed "$SEED"
fi

# Each task's `engine run` ends by pooling the seeds finished so far into $PARENT/report.md; to
# pool once after all of them instead (the same report):
#   sbatch --dependency=afterok:$ARRAY_JOB_ID --wrap "$ENGINE report $PARENT"
