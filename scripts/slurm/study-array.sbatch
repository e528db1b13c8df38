#!/bin/bash
# One shard of a railmodal impact study per task of a Slurm job array.
#
# Every task runs `railmodal study STUDY.toml --shard I/N`: the same study, of which task I
# runs the runs i (0-based, in the study's order) with i % N == I - 1 into its own folder
# parts/part-I. A run is the same computation on any node and thread count, so a task that
# is requeued or rerun gives the same results; with --resume it continues from its
# checkpoint (parts/part-I/checkpoint.rmlog) and reruns nothing already finished. When all
# tasks are done, study-merge.sbatch checks the parts and writes results.csv and the plots,
# byte-identical to the unsharded study's (apart from the measured wall_time_s column).
#
# Submit from the directory that is to hold parts/ and logs/ (N = the --array size):
#     mkdir -p parts logs
#     ARRAY=$(sbatch --parsable --array=1-16 --export=ALL,STUDY=study.toml scripts/slurm/study-array.sbatch)
#     sbatch --dependency=afterok:${ARRAY%%;*} --export=ALL,OUT=study scripts/slurm/study-merge.sbatch
# To rerun only some tasks of a 16-shard study, say 3 and 7, give N explicitly:
#     sbatch --array=3,7 --export=ALL,STUDY=study.toml,SHARDS=16 scripts/slurm/study-array.sbatch
#
# Contact tables (contact = "table"): point `[tables] dir` of the study file at a folder all
# tasks share. The first task that needs a table builds it (with this task's cores); the
# others wait for it and read it (a lock file TABLE.build says who is building). Tables are
# named by a hash of their geometry and grid and reused by later studies.
#
# Resources: a wheelset run past one flat passage takes about 0.5 s of one core and 100 MB;
# a car run about 10 times that. Give each task as many cores as runs it can keep busy.

#SBATCH --job-name=rm-study
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=500M
#SBATCH --time=01:00:00
#SBATCH --output=logs/study-%A_%a.out
# Requeue on node failure or preemption: --resume below continues from the checkpoint.
#SBATCH --requeue

set -euo pipefail

# The study file (`railmodal study --example > study.toml` writes a commented one). Every task
# and the merge must see the same file and base scenario.
STUDY=${STUDY:-study.toml}
# The railmodal binary: on PATH, or set RM=/path/to/railmodal.
RM=${RM:-railmodal}
# Where the parts go; the merge job reads them from here.
PARTS=${PARTS:-parts}
# N, the number of shards: the array's task count unless given (see above).
SHARDS=${SHARDS:-$SLURM_ARRAY_TASK_COUNT}

mkdir -p "$PARTS"
# --quiet: no progress bar in the log files. --threads: the cores Slurm gave this task.
"$RM" study "$STUDY" \
    --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" \
    --out "$PARTS/part-${SLURM_ARRAY_TASK_ID}" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --resume --quiet
