#!/usr/bin/env bash
# Sharded conversion as a Slurm array job: array task k converts shard k of N, where N is the
# array's size; a dependent job merges the shards (spec/converters.md section 6). The merged
# file is byte-identical to a one-pass conversion.
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm-shard-convert.sbatch in.lid parts/ \
#         --positional-level 7 --directional-level 4)
#   sbatch --dependency=afterok:$jid --wrap "slf merge parts/part.* -o scan.slf"
#
# The array must be 0..N-1 with no gaps (a throttle such as --array=0-15%4 is fine). Each task
# writes PARTS/part.<k> atomically, so a task that is requeued or rerun replaces its part.
# SLF names the slf tool (default: slf on PATH).
#SBATCH --job-name=slf-convert
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --output=slf-convert-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) $0 INPUT PARTS_DIR [slf convert options...]" >&2
  exit 2
fi
input=$1 parts=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-(N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?not an array task: submit with sbatch --array=0-(N-1)}"
k=$SLURM_ARRAY_TASK_ID n=$SLURM_ARRAY_TASK_COUNT
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((n - 1))}" != $((n - 1)) ]; then
  echo "$0: the array must be 0..$((n - 1)) (got ${SLURM_ARRAY_TASK_MIN}..${SLURM_ARRAY_TASK_MAX})" >&2
  exit 2
fi
mkdir -p "$parts"
# The cores Slurm gave the task (slf convert would otherwise use every core of the node).
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then export SLF_THREADS=$SLURM_CPUS_PER_TASK; fi
exec "${SLF:-slf}" convert "$input" -o "$parts/part.$k" --shard "$k/$n" "$@"
