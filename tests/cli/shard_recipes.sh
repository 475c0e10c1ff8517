#!/usr/bin/env bash
# The sharded-conversion recipes of spec/converters.md section 6, run on this machine with 4
# shards: scripts/shard-convert.sh (GNU parallel) and scripts/slurm-shard-convert.sbatch (each
# array task run as Slurm would, SLURM_ARRAY_* set, then the merge). Both merged files must be
# byte-identical to a one-pass conversion.
set -euo pipefail
slf=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$slf" render-scene --phantom --cube "$work/cube" --cube-uv 4 --cube-st 32 >/dev/null 2>&1 || fail "render-scene --cube"
common=(--positional-level 3 --directional-level 3 --group-size 1 --centre 0,0,0 --radius 1.2 -q)  # 9 groups
"$slf" convert "$work/cube/cube.lid" -o "$work/one.slf" "${common[@]}" >/dev/null || fail "one-pass convert"
# The default resampling (silhouette fit, depth) is what each shard of the GNU parallel recipe
# repeats; the Slurm and framed recipes, which differ only in how the shards run and are
# stored, resample quadrilinearly (0.1 s a conversion instead of 4.5 s, 12 s under ASan).
fast=("${common[@]}" --resample quadrilinear)
"$slf" convert "$work/cube/cube.lid" -o "$work/one_fast.slf" "${fast[@]}" >/dev/null || fail "one-pass convert (quadrilinear)"

command -v parallel >/dev/null || fail "GNU parallel is not installed (scripts/install-deps.sh installs it)"
SLF="$slf" PARALLEL="-j 2" "$root/scripts/shard-convert.sh" 4 "$work/cube/cube.lid" "$work/parallel.slf" "${common[@]}" \
  >/dev/null || fail "scripts/shard-convert.sh"
cmp -s "$work/one.slf" "$work/parallel.slf" || fail "GNU parallel shards merge to a different file"
[ ! -e "$work/parallel.slf.parts" ] || fail "shard-convert.sh left its parts behind"

for k in 3 1 0 2; do  # any order, as an array's tasks may run
  SLF="$slf" SLURM_ARRAY_TASK_ID=$k SLURM_ARRAY_TASK_COUNT=4 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=3 \
    SLURM_CPUS_PER_TASK=1 bash "$root/scripts/slurm-shard-convert.sbatch" "$work/cube/cube.lid" "$work/parts" "${fast[@]}" \
    >/dev/null || fail "slurm array task $k"
done
"$slf" merge "$work"/parts/part.* -o "$work/slurm.slf" >/dev/null || fail "merge of the slurm parts"
cmp -s "$work/one_fast.slf" "$work/slurm.slf" || fail "Slurm array shards merge to a different file"

# Framed unit data (format 1.1) merges byte for byte too: the shards carry the frame size.
"$slf" convert "$work/cube/cube.lid" -o "$work/framed.slf" "${fast[@]}" --unit-frames 2 >/dev/null || fail "framed convert"
SLF="$slf" "$root/scripts/shard-convert.sh" 3 "$work/cube/cube.lid" "$work/framed_merged.slf" "${fast[@]}" --unit-frames 2 \
  >/dev/null || fail "framed shard-convert.sh"
cmp -s "$work/framed.slf" "$work/framed_merged.slf" || fail "framed shards merge to a different file"
"$slf" validate "$work/framed.slf" >/dev/null || fail "validate rejects a framed file"

# A task outside an array, and an array that does not start at 0, are refused.
if bash "$root/scripts/slurm-shard-convert.sbatch" "$work/cube/cube.lid" "$work/p2" >/dev/null 2>&1; then
  fail "the sbatch script ran outside an array job"
fi
if SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=2 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=2 \
   bash "$root/scripts/slurm-shard-convert.sbatch" "$work/cube/cube.lid" "$work/p2" >/dev/null 2>&1; then
  fail "the sbatch script accepted an array 1..2"
fi
echo "shard recipes: GNU parallel and Slurm array merges equal the one-pass file"
