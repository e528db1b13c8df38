#!/bin/bash
# Submit a sharded contact-table sweep: a job array of N shards, then the merge once every
# shard has succeeded.
#
#     scripts/slurm/submit.sh CONFIG.toml TABLE.rmct N [extra sbatch options for the array]
#
# e.g. `scripts/slurm/submit.sh sweep.toml paper.rmct 16 --partition=compute`. Run it from the
# directory that is to hold parts/ and logs/. N may be at most the number of angles of the
# sweep. If a shard fails (or is cancelled), the merge job never starts (afterok); fix the
# cause, resubmit the failed tasks (they --resume from their checkpoints), then the merge:
#     sbatch --array=3,7 --export=ALL,CONFIG=sweep.toml,SHARDS=16 scripts/slurm/sweep-array.sbatch
#     sbatch --dependency=afterok:<that job id> --export=ALL,TABLE=paper.rmct scripts/slurm/merge.sbatch
set -euo pipefail

if [ $# -lt 3 ]; then
    echo "usage: $0 CONFIG.toml TABLE.rmct N [sbatch options for the array job]" >&2
    exit 1
fi
CONFIG=$1
TABLE=$2
N=$3
shift 3
HERE=$(cd "$(dirname "$0")" && pwd)

mkdir -p parts logs
# --parsable prints just the job id.
ARRAY=$(sbatch --parsable --array="1-$N" --export="ALL,CONFIG=$CONFIG,SHARDS=$N" "$@" \
    "$HERE/sweep-array.sbatch")
ARRAY=${ARRAY%%;*} # strip ";cluster" on multi-cluster installations
MERGE=$(sbatch --parsable --dependency="afterok:$ARRAY" --export="ALL,TABLE=$TABLE" \
    "$HERE/merge.sbatch")
echo "submitted sweep array job $ARRAY ($N shards) and merge job $MERGE -> $TABLE"
