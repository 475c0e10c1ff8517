#!/usr/bin/env bash
# Builds slf, runs the benchmark report and writes bench/results/ (spec/bench.md):
#   report.md/.json + psnr_vs_time.png + psnr_vs_size.png   (the default sweep, ~minutes on 2 cores)
#   small/report.md/.json + plots                          (what tests/bench checks)
#   fidelity.md/.json, small/fidelity.md/.json             (conversion fidelity: scenes -> cubes -> fields
#                                                           scored against the ray caster; tens of minutes)
#   table1-full.md/.json                                   (only with --full: the paper's levels)
# Usage: scripts/bench-report.sh [--full] [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
if [ "${1:-}" = "--full" ]; then full=1; shift; fi
build=${1:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j"$(nproc)" --target slf_tool
slf="$build/bin/slf"
"$slf" bench --table1 -o bench/results
"$slf" bench --small --table1 -o bench/results/small
"$slf" bench --fidelity --levels -o bench/results
"$slf" bench --fidelity --small -o bench/results/small
if [ "$full" = 1 ]; then
  "$slf" bench --table1 --full --no-sweep -o bench/results
fi
for dir in bench/results bench/results/small; do
  /usr/bin/python3 scripts/plot_bench.py "$dir/report.json" "$dir"
done
echo "bench-report: wrote bench/results/"
