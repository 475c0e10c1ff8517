#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang-14, ASan + UBSan) and runs them two
# at a time. Fails on any crash, leak, timeout, OOM, sanitizer report or broken invariant.
#
#   scripts/fuzz.sh --ci         the form CI runs: seed 1, a fixed number of runs per target,
#                                a fresh work corpus. Same inputs tried on every machine, so a
#                                CI result can be reproduced exactly with this command.
#   scripts/fuzz.sh [SECONDS]    a campaign: random seed, SECONDS per target (default 60); the
#                                work corpus in build/fuzz/corpus/<target>/ grows across runs.
#   scripts/fuzz.sh ... -- T...  only the targets T (e.g. fuzz_reader)
#
# Seeds: tests/fuzz/corpus/<name>/ and tests/fuzz/regressions/<name>/ (read only; the ctest
# suites replay both). A failing input is kept as build/fuzz/artifacts/<target>/crash-*:
# reproduce with `build/fuzz/fuzz/<target> FILE`, then copy it into regressions/<name>/ with
# the fix.
set -euo pipefail
cd "$(dirname "$0")/.."

mode=time seconds=60
all_targets=(fuzz_geometry fuzz_codec fuzz_validator fuzz_reader fuzz_lid fuzz_lif fuzz_scene fuzz_shard)
wanted=()
while [ $# -gt 0 ]; do
  case "$1" in
    --ci) mode=ci ;;
    --) shift; wanted=("$@"); break ;;
    ''|*[!0-9]*) echo "fuzz.sh: unknown argument '$1' (see the comment at the top)" >&2; exit 2 ;;
    *) seconds=$1 ;;
  esac
  shift
done
[ ${#wanted[@]} -gt 0 ] || wanted=("${all_targets[@]}")

# Runs per target in --ci mode: about a minute each on one core of the CI machine.
declare -A ci_runs=([fuzz_geometry]=60000 [fuzz_codec]=1500 [fuzz_validator]=150000
                    [fuzz_reader]=100000 [fuzz_lid]=600000 [fuzz_lif]=200000 [fuzz_scene]=500000
                    [fuzz_shard]=200000)

cmake --preset fuzz >/dev/null
# Only the fuzz targets (and the libraries they need), not the whole tool.
available=$(cmake --build build/fuzz --target help | sed -n 's/^\.\.\. \(fuzz_[a-z]*\).*/\1/p')
targets=()
for t in "${wanted[@]}"; do
  if grep -qx "$t" <<<"$available"; then targets+=("$t"); else echo "fuzz: $t not defined (its library is missing), skipped"; fi
done
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no targets"; exit 1; }
cmake --build build/fuzz -j"$(nproc)" --target "${targets[@]}"
bin=build/fuzz/fuzz

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp"

run_one() {
  local t=$1 name=${1#fuzz_}
  local art="build/fuzz/artifacts/$t/" log="build/fuzz/$t.log" work
  local seeds=("tests/fuzz/corpus/$name")
  [ -d "tests/fuzz/regressions/$name" ] && seeds+=("tests/fuzz/regressions/$name")
  local budget
  if [ $mode = ci ]; then
    work="build/fuzz/ci-corpus/$t"
    rm -rf "$work"
    budget=(-seed=1 -runs="${ci_runs[$t]:-100000}" -max_total_time=150)  # the cap: a slow machine
  else
    work="build/fuzz/corpus/$t"
    budget=(-max_total_time="$seconds")
  fi
  mkdir -p "$work" "$art"
  # -rss_limit_mb: a hostile input must stay within the limits the target sets (a few hundred MiB).
  if "$bin/$t" "$work" "${seeds[@]}" "${budget[@]}" -rss_limit_mb=2048 -timeout=20 \
       -max_len=65536 -print_final_stats=1 -artifact_prefix="$art" >"$log" 2>&1; then
    echo "fuzz: $t: ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') runs)"
  else
    echo "fuzz: $t: FAILED (log $log)"; grep -m3 'fuzz invariant failed\|ERROR:\|runtime error' "$log" || true
    tail -40 "$log"; return 1
  fi
}

failed=0
pids=()
for t in "${targets[@]}"; do
  run_one "$t" & pids+=($!)
  if [ ${#pids[@]} -ge 2 ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done
[ $failed -eq 0 ] && echo "fuzz: all targets passed" || { echo "fuzz: failures"; exit 1; }
