#!/usr/bin/env bash
# The README's first command: dependencies, a release build, then the main job on the
# embedded default (see README "What the first command does").
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)"
echo
echo "== slf demo (embedded default) =="
build/release/bin/slf demo
