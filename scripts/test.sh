#!/usr/bin/env bash
# The README's second command: every test. Builds what is missing first.
#   scripts/test.sh           release suite, ASan+UBSan suite, TSan stress test, fuzzers (scripts/fuzz.sh --ci)
#   scripts/test.sh --quick   release suite only
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
[ "${1:-}" = "--quick" ] && quick=1
jobs=$(nproc)

scripts/install-deps.sh

echo "== release build and test suite =="
cmake --preset release >/dev/null
cmake --build --preset release -j"$jobs"
ctest --preset release -j"$jobs"

[ $quick -eq 1 ] && exit 0

echo "== ASan + UBSan build and test suite =="
cmake --preset asan >/dev/null
cmake --build --preset asan -j"$jobs"
ctest --preset asan -j"$jobs" -LE no-asan

echo "== ThreadSanitizer: many threads on one field (tsan preset: the reader and its stress test only) =="
cmake --preset tsan >/dev/null
cmake --build --preset tsan -j"$jobs"
ctest --preset tsan

if [ -x scripts/fuzz.sh ]; then
  echo "== fuzzers =="
  scripts/fuzz.sh --ci
fi
echo "all test stages passed"
