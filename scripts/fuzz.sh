#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang-14, ASan + UBSan) and runs each for
# a bounded time, two at a time. Fails on any crash, leak, timeout, OOM or sanitizer report.
#   scripts/fuzz.sh [SECONDS]    seconds per target (default 60)
# Seeds: tests/fuzz/corpus/<target>/ (read only); new inputs go to build/fuzz/corpus/<target>/;
# a failing input is kept as build/fuzz/artifacts/<target>/crash-* (reproduce: the binary + file).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-60}"
jobs=$(nproc)

cmake --preset fuzz >/dev/null
# Only the fuzz targets (and the libraries they need), not the whole tool.
available=$(cmake --build build/fuzz --target help | sed -n 's/^\.\.\. \(fuzz_[a-z]*\).*/\1/p')
targets=()
for t in fuzz_validator fuzz_reader fuzz_lid fuzz_lif fuzz_scene; do
  if grep -qx "$t" <<<"$available"; then targets+=("$t"); else echo "fuzz: $t not defined (its library is missing), skipped"; fi
done
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no targets"; exit 1; }
cmake --build build/fuzz -j"$jobs" --target "${targets[@]}"
bin=build/fuzz/fuzz

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp"

run_one() {
  local t=$1 seeds="tests/fuzz/corpus/${1#fuzz_}"
  local work="build/fuzz/corpus/$t" art="build/fuzz/artifacts/$t/" log="build/fuzz/$t.log"
  mkdir -p "$work" "$art"
  # -rss_limit_mb: a hostile input must stay within the limits the target sets (a few hundred MiB).
  if "$bin/$t" "$work" "$seeds" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=20 \
       -max_len=65536 -print_final_stats=1 -artifact_prefix="$art" >"$log" 2>&1; then
    echo "fuzz: $t: ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs)"
  else
    echo "fuzz: $t: FAILED (log $log)"; tail -40 "$log"; return 1
  fi
}

failed=0
pids=()
names=()
for t in "${targets[@]}"; do
  run_one "$t" & pids+=($!); names+=("$t")
  if [ ${#pids[@]} -ge 2 ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}"); names=("${names[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
[ $failed -eq 0 ] && echo "fuzz: all targets passed" || { echo "fuzz: failures"; exit 1; }
