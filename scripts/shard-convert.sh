#!/usr/bin/env bash
# Sharded conversion with GNU parallel (Debian's `parallel`): N shards of one `slf convert`, run
# as parallel jobs, then `slf merge`. The merged file is byte-identical to a one-pass conversion
# (spec/converters.md section 6). The line it runs is the recipe:
#
#   parallel --halt now,fail=1 slf convert INPUT -o PARTS/part.{} --shard {}/N OPTIONS ::: 0 .. N-1
#   slf merge PARTS/part.* -o OUT.slf
#
# Usage: scripts/shard-convert.sh N INPUT OUT.slf [slf convert options...]
# Environment: SLF (the slf tool, default: slf on PATH); PARALLEL, GNU parallel's own option
# variable, e.g. PARALLEL="-j 2" or PARALLEL="-S host1,host2 --workdir ." to spread the shards
# over machines that share the file system. The shard files go to OUT.slf.parts/ and are
# removed after a successful merge.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 N INPUT OUT.slf [slf convert options...]" >&2
  exit 2
fi
n=$1 input=$2 out=$3
shift 3
case "$n" in '' | *[!0-9]*) echo "$0: N must be a positive integer, got '$n'" >&2; exit 2 ;; esac
[ "$n" -ge 1 ] || { echo "$0: N must be at least 1" >&2; exit 2; }
command -v parallel >/dev/null || { echo "$0: GNU parallel is not installed (apt-get install parallel)" >&2; exit 1; }
slf=${SLF:-slf}
parts="$out.parts"
rm -rf "$parts"
mkdir -p "$parts"
# --halt now,fail=1: one failed shard stops the rest; no merge is attempted.
seq 0 $((n - 1)) | parallel --will-cite --halt now,fail=1 \
  "$slf" convert "$input" -o "$parts/part.{}" --shard "{}/$n" "$@"
"$slf" merge "$parts"/part.* -o "$out"
rm -rf "$parts"
