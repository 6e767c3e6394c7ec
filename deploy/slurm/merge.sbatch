#!/bin/bash
# Merges the parts of deploy/slurm/montecarlo.sbatch (submit it with
# --dependency=afterok:<the array's job id>) into OUT/merged: samples.csv,
# summary.csv, summary.json, report.md and the figures, as the unsharded run
# writes them.
#SBATCH --job-name=esosmc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=esosmc-merge-%j.log
set -euo pipefail
# >>> esosmc merge
OUT="${OUT:-results/montecarlo}"
"${ESOSMC:-esosmc}" merge "$OUT"/part-* --out "$OUT/merged"
# <<< esosmc merge
