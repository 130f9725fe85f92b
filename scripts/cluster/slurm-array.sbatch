#!/usr/bin/env bash
# slurm-array.sbatch: the batch script behind scripts/cluster/submit (read docs/CLUSTER.md).
#
#   sbatch --array=1-N slurm-array.sbatch shard HOPSTAB JOB.ini N RESULTS_DIR NAME
#       array task I runs  HOPSTAB run JOB.ini --shard I/N --output RESULTS_DIR/NAME.shardI-of-N.h5
#       (rerunning a task resumes its shard file; exit 0 once the shard is complete)
#   sbatch --dependency=afterok:ARRAY_JOB slurm-array.sbatch merge HOPSTAB JOB.ini N RESULTS_DIR NAME
#       runs  HOPSTAB merge RESULTS_DIR/NAME.h5 RESULTS_DIR/NAME.shard{1..N}-of-N.h5
#
# Every path is passed in absolute and must be visible from every compute node (shared storage):
# sbatch copies this script to the node, but not the binary, the job file or the results. No
# #SBATCH defaults live here: partition, time, CPUs and accounts come from submit's command line.
# Threads per shard follow the allocation (SLURM_CPUS_PER_TASK, else 1), so a task never uses more
# cores than Slurm gave it.
set -euo pipefail

mode=${1:?mode (shard|merge)}
hopstab=${2:?hopstab binary}
job=${3:?job file}
n=${4:?number of shards}
dir=${5:?results dir}
name=${6:?result name}

shard_file() { echo "$dir/$name.shard$1-of-$n.h5"; }

echo "[$(date -u +%FT%TZ)] $mode on $(hostname) slurm job ${SLURM_JOB_ID:-?}" \
  "array ${SLURM_ARRAY_JOB_ID:-}_${SLURM_ARRAY_TASK_ID:-}"

case $mode in
  shard)
    i=${SLURM_ARRAY_TASK_ID:?shard mode must run as an array task (sbatch --array)}
    threads=${SLURM_CPUS_PER_TASK:-1}
    set -x
    # exec: Slurm's SIGTERM (scancel, time limit) reaches hopstab itself, which flushes its shard
    # file and exits 143; the next submit resumes it.
    exec "$hopstab" run "$job" --shard "$i/$n" --output "$(shard_file "$i")" --threads "$threads"
    ;;
  merge)
    shards=()
    for ((i = 1; i <= n; i++)); do shards+=("$(shard_file "$i")"); done
    out=$dir/$name.h5
    tmp=$dir/$name.merging.h5
    rm -f "$tmp"
    # merge locks $tmp (NAME.merging.h5.lock). The name is this step's own (submit never runs
    # two merges of one sweep), so its lock goes when the step ends, failed or not (hopstab
    # otherwise leaves lock files by design).
    trap 'rm -f "$tmp.lock"' EXIT
    set -x
    # Merge into a temporary name and rename: RESULTS_DIR/NAME.h5 exists only when complete.
    "$hopstab" merge "$tmp" "${shards[@]}"
    mv -f "$tmp" "$out"
    "$hopstab" status "$out" || true
    ;;
  *)
    echo "slurm-array.sbatch: unknown mode '$mode' (shard|merge)" >&2
    exit 2
    ;;
esac
