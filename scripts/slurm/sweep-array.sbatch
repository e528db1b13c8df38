#!/bin/bash
# One shard of a contact-table sweep per task of a Slurm job array.
#
# Every task runs `contact-precompute sweep --shard I/N`: the same sweep (same config), of
# which task I computes shard I of N -- the angles i with i % N == I - 1, each with all its
# loads -- into parts/part-I.part. The shards are fixed by (I, N) and the plan alone, so a
# task that is requeued or rerun computes exactly the same cases; with --resume it continues
# from its checkpoint parts/part-I.part.partial and recomputes nothing already finished. When
# all tasks are done, merge.sbatch (submitted by submit.sh with --dependency=afterok) checks
# the parts and writes the table, byte-identical to the unsharded sweep's.
#
# Submit through submit.sh, which keeps N and the config the same for both jobs:
#     scripts/slurm/submit.sh sweep.toml paper.rmct 16
# or by hand, from the directory that is to hold parts/ (N = the --array size):
#     mkdir -p parts logs
#     sbatch --array=1-16 --export=ALL,CONFIG=sweep.toml scripts/slurm/sweep-array.sbatch
#
# N may be at most the number of angles of the sweep (a shard owns whole angles); the paper
# preset has 41. N is SLURM_ARRAY_TASK_COUNT, so submit the whole array 1-N (%M to throttle
# is fine: --array=1-16%4). To rerun only some tasks of a 16-shard sweep, say 3 and 7, pass N
# explicitly, since the task count of that array is 2:
#     sbatch --array=3,7 --export=ALL,CONFIG=sweep.toml,SHARDS=16 scripts/slurm/sweep-array.sbatch
#
# Adjust the resources to your cluster: a case takes 0.1-3 s of one core with the default
# mesh, and the whole paper preset (369 cases) peaks at about 120 MB on 2 threads.

#SBATCH --job-name=cp-sweep
#SBATCH --array=1-16
#SBATCH --cpus-per-task=8
#SBATCH --mem-per-cpu=500M
#SBATCH --time=01:00:00
#SBATCH --output=logs/sweep-%A_%a.out
# Requeue on node failure or preemption: --resume below continues from the checkpoint.
#SBATCH --requeue

set -euo pipefail

# The sweep configuration (`contact-precompute config > sweep.toml` writes a commented one).
# Every task and the merge must see the same file.
CONFIG=${CONFIG:-sweep.toml}
# The contact-precompute binary: on PATH, or set CP=/path/to/contact-precompute.
CP=${CP:-contact-precompute}
# Where the parts go; the merge job reads them from here.
PARTS=${PARTS:-parts}
# N, the number of shards: the array's task count unless given (see above).
SHARDS=${SHARDS:-$SLURM_ARRAY_TASK_COUNT}

mkdir -p "$PARTS"
# --quiet: no progress bar in the log files. --threads: the cores Slurm gave this task (the
# results do not depend on the thread count).
"$CP" sweep --config "$CONFIG" \
    --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" \
    --out "$PARTS/part-${SLURM_ARRAY_TASK_ID}.part" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --resume --quiet
