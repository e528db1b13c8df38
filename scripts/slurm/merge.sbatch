#!/bin/bash
# Merge the parts of a sharded contact-table sweep into one table.
#
# Runs after every task of sweep-array.sbatch has succeeded (submit.sh submits it with
# --dependency=afterok:<array job id>). `contact-precompute merge` checks that the parts are
# all N shards of one sweep -- the same software version and plan (geometry, grid, mesh,
# solver), the same N, each shard once, each complete -- and otherwise fails naming the file
# and what is wrong, writing nothing. The table is written atomically, and is byte-identical
# to the table the unsharded `contact-precompute sweep --config ... --out TABLE` writes.
#
# By hand (after the array job has finished):
#     sbatch --export=ALL,TABLE=paper.rmct scripts/slurm/merge.sbatch

#SBATCH --job-name=cp-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:15:00
#SBATCH --output=logs/merge-%j.out

set -euo pipefail

CP=${CP:-contact-precompute}
PARTS=${PARTS:-parts}
# The table to write.
TABLE=${TABLE:-table.rmct}

# Every part in the directory; merge needs all N of them, in any order. (Parts of an older
# sweep left in the same directory make the merge fail: use a fresh PARTS per sweep.)
"$CP" merge "$PARTS"/part-*.part --out "$TABLE"
# The fits against Hertz, for a first look in the log.
"$CP" report "$TABLE"
