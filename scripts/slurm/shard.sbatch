#!/bin/bash
# One shard of a release: task K of an array job builds `release build --shard K/N` into
# $PARTS/shard-K (written as .shard-K.building and renamed when complete). Submitted by
# submit.sh, which sets IRISPATH, RELEASE, SHARDS and PARTS (absolute paths) and --output.
#SBATCH --job-name=irispath-shard
#SBATCH --ntasks=1
set -euo pipefail
: "${IRISPATH:?}" "${RELEASE:?}" "${SHARDS:?}" "${PARTS:?}" "${SLURM_ARRAY_TASK_ID:?an array task}"
k=$SLURM_ARRAY_TASK_ID
echo "irispath shard $k/$SHARDS of $RELEASE on $(hostname) (job ${SLURM_ARRAY_JOB_ID:-?}_$k)"
# A Slurm task has the CPUs it asked for: use that many threads.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-1}}"
exec "$IRISPATH" release build "$RELEASE" --shard "$k/$SHARDS" -o "$PARTS/shard-$k"
