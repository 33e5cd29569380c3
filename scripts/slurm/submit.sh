#!/bin/bash
# submit.sh RELEASE.toml N DIST [--array=LIST] [sbatch options...]
#
# Submits a release as N shards on Slurm and returns: an array job (one task per shard, each
# `irispath release build RELEASE.toml --shard K/N -o DIST.parts/shard-K`) and a merge job
# (`irispath release merge DIST.parts/shard-* -o DIST`) that waits for the array with
# --dependency=afterok. Logs go to DIST.parts/logs/. Prints the two job ids.
#
# --array=LIST resubmits only those shards (after a failed or killed task), plus a new merge that
# waits for them and reuses the parts already built; a merge left waiting on the old array is
# cancelled first. Other options (e.g. --partition=big --time=4:00:00) are passed to both sbatch.
#
# The binary is $IRISPATH, else the `irispath` on PATH. Inputs, DIST and DIST.parts must be on
# storage that every node sees under the same path (a shared file system).
set -euo pipefail

usage() { echo "usage: $0 RELEASE.toml N DIST [--array=LIST] [sbatch options...]" >&2; exit 2; }
[ $# -ge 3 ] || usage
release=$1 shards=$2 dist=$3
shift 3
array="" extra=()
for a in "$@"; do
  case $a in
    --array=*) array=${a#--array=} ;;
    *) extra+=("$a") ;;
  esac
done
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "$0: N must be a positive number of shards, found '$shards'" >&2; exit 2; }
[ -f "$release" ] || { echo "$0: $release: no such release manifest" >&2; exit 2; }

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
abs() { local d; d=$(cd "$(dirname "$1")" && pwd) && echo "$d/$(basename "$1")"; }
release=$(abs "$release")
mkdir -p "$(dirname "$dist")"
dist=$(abs "$dist")
parts="$dist.parts"
irispath=${IRISPATH:-$(command -v irispath || true)}
[ -n "$irispath" ] || { echo "$0: set IRISPATH or put irispath on PATH" >&2; exit 2; }
irispath=$(abs "$irispath")
[ -x "$irispath" ] || { echo "$0: $irispath is not executable" >&2; exit 2; }

# Refuse a release that cannot be built before anything waits in the queue.
"$irispath" release plan "$release" --shards "$shards" >/dev/null || {
  echo "$0: $release: the plan is refused (see above)" >&2; exit 4; }

mkdir -p "$parts/logs"
# Two builds of one shard at once would share its building folder: refuse while an earlier
# array of this DIST still has tasks queued or running.
if [ -f "$parts/arrays" ]; then
  while read -r old_array; do
    if [ -n "$(squeue -h -r -j "$old_array" -o %i 2>/dev/null || true)" ]; then
      echo "$0: array job $old_array of $dist still has shards queued or running;" \
        "wait for it or scancel $old_array first" >&2
      exit 3
    fi
  done < "$parts/arrays"
fi
if [ -z "$array" ]; then
  array="0-$((shards - 1))"
elif [ -f "$parts/merge.jobid" ]; then
  old=$(cat "$parts/merge.jobid")
  state=$(squeue -h -j "$old" -o %T 2>/dev/null || true)
  if [ "$state" = PENDING ]; then
    scancel "$old"
    echo "cancelled merge job $old (it waited on the earlier array)"
  fi
fi

export IRISPATH="$irispath" RELEASE="$release" SHARDS="$shards" PARTS="$parts" DIST="$dist"
array_job=$(sbatch --parsable --array="$array" --chdir="$parts" \
  --output="$parts/logs/shard-%a-%A.out" --export=ALL "${extra[@]}" "$here/shard.sbatch")
array_job=${array_job%%;*}
merge_job=$(sbatch --parsable --dependency="afterok:$array_job" --chdir="$parts" \
  --output="$parts/logs/merge-%j.out" --export=ALL "${extra[@]}" "$here/merge.sbatch")
merge_job=${merge_job%%;*}
echo "$merge_job" > "$parts/merge.jobid.tmp" && mv "$parts/merge.jobid.tmp" "$parts/merge.jobid"
echo "$array_job" >> "$parts/arrays"
echo "shards: job $array_job (array $array of 0-$((shards - 1))), merge: job $merge_job -> $dist"
