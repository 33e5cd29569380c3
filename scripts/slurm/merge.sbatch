#!/bin/bash
# The merge of a sharded release: every part $PARTS/shard-0 .. shard-(N-1) into $DIST, the
# bytes `release build` writes on one machine. Submitted by submit.sh with
# --dependency=afterok:<the shard array>; it reads only the parts.
#SBATCH --job-name=irispath-merge
#SBATCH --ntasks=1
set -euo pipefail
: "${IRISPATH:?}" "${SHARDS:?}" "${PARTS:?}" "${DIST:?}"
parts=()
for ((k = 0; k < SHARDS; k++)); do parts+=("$PARTS/shard-$k"); done
echo "irispath merge of $SHARDS parts into $DIST on $(hostname) (job ${SLURM_JOB_ID:-?})"
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-1}}"
exec "$IRISPATH" release merge "${parts[@]}" -o "$DIST"
