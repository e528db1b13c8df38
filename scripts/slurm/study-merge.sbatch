#!/bin/bash
# Merge the parts of a sharded railmodal impact study (study-array.sbatch) into one study.
#
# `railmodal study-merge` checks that the parts are all N shards of one study -- the same
# software version, base scenario, grid and run window, the same N, each shard once, each
# finished -- and otherwise fails naming the folder and what is wrong, writing nothing. It
# then writes OUT/results.csv, OUT/summary.json and OUT/plots.
#
# By hand (after the array job has finished):
#     sbatch --export=ALL,OUT=study scripts/slurm/study-merge.sbatch

#SBATCH --job-name=rm-study-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:15:00
#SBATCH --output=logs/study-merge-%j.out

set -euo pipefail

RM=${RM:-railmodal}
PARTS=${PARTS:-parts}
# The merged study's folder.
OUT=${OUT:-study}

# Every part in the directory (parts of an older study left there make the merge fail: use a
# fresh PARTS per study).
"$RM" study-merge "$PARTS"/part-* --out "$OUT"
