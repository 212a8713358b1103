#!/bin/bash
# Data-parallel training over MPI: one policy trained by K ranks, each stepping its own
# environments (the scenario's `envs`) on its own cores, gradients combined every minibatch in
# rank order, so the run is the same bits as `engine train ... --virtual-ranks K` on one machine.
# Rank 0 writes the run folder; resubmitting resumes it (with the same number of ranks).
#
#   sbatch examples/cluster/slurm_mpi_train.sh
#
# Submit from the repository root of a shared file system, with the engine built with MPI
# against the cluster's MPI (the one srun's PMI speaks):
#   MPICC=mpicc cargo build --release --features mpi
#SBATCH --job-name=soccer-ddppo
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=4
#SBATCH --time=12:00:00
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail

ENGINE=${ENGINE:-./target/release/engine}
SCENARIO=${SCENARIO:-scenarios/walk_prior/full_region.ron}
OUT=${OUT:-runs/ddppo_$SLURM_NTASKS}
STEPS=${STEPS:-200000000}

# One worker thread per core for the environments, and one for burn's matrix products per rank.
export RAYON_NUM_THREADS=1
args=(train "$SCENARIO" --steps "$STEPS" --threads "$SLURM_CPUS_PER_TASK")
if [ -e "$OUT/checkpoint.bin" ]; then
    args+=(--resume "$OUT")
else
    args+=(--out "$OUT")
fi

# srun starts one engine per task through PMI; `mpiexec -n "$SLURM_NTASKS" "$ENGINE" ...` works
# the same where the MPI library is not built with Slurm's PMI.
srun --mpi=pmi2 "$ENGINE" "${args[@]}"
