#!/bin/bash
# A Monte Carlo study as a Slurm job array: task I of K runs shard I/K and
# writes its part; merge.sbatch, submitted after the array, merges them into
# the files of the unsharded run (the same bytes).
#
#   job=$(sbatch --parsable deploy/slurm/montecarlo.sbatch)
#   sbatch --dependency=afterok:$job deploy/slurm/merge.sbatch
#
# Set SCENARIO, SAMPLES, SEED and OUT in the environment (sbatch passes it on)
# or edit the defaults below; OUT must be on a file system every node sees.
#SBATCH --job-name=esosmc-montecarlo
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=esosmc-montecarlo-%A_%a.log
set -euo pipefail
# >>> esosmc shard
SCENARIO="${SCENARIO:-scenarios/study/case2_uncertain.toml}"
SAMPLES="${SAMPLES:-100000}"
SEED="${SEED:-1}"
OUT="${OUT:-results/montecarlo}"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-0}"
"${ESOSMC:-esosmc}" montecarlo "$SCENARIO" --samples "$SAMPLES" --seed "$SEED" \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
    --out "$OUT/part-${SLURM_ARRAY_TASK_ID}"
# <<< esosmc shard
