#!/usr/bin/env bash
# `slf info` on the corpus files with and without a depth proxy, text and --json.
#   cli_info_proxy_test.sh <slf binary> <make_validator_corpus binary>
set -u
slf=$1
make_corpus=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$make_corpus" "$dir" >/dev/null || { echo "corpus generation failed"; exit 1; }
fail=0
check() {  # check FILE PATTERN ARGS...: `slf info FILE ARGS` exits 0 and prints PATTERN
  local file=$1 pattern=$2; shift 2
  if ! "$slf" info "$dir/$file" "$@" >"$dir/out" 2>&1; then echo "slf info $file $*: failed"; cat "$dir/out"; fail=1; return; fi
  grep -q -- "$pattern" "$dir/out" || { echo "slf info $file $*: no '$pattern'"; cat "$dir/out"; fail=1; }
}
check valid_proxy.slf "^proxy: visual hull, 5 vertices, 6 triangles, raw$"
check valid_proxy.slf "model-frame bounds (-0.25, -0.433, -0.8) .. (0.5, 0.433, 0.8)"
check valid_proxy.slf "^  prxy ancillary none"
check valid_proxy.slf '"origin": "visual hull"' --json
check valid_proxy.slf '"encoding": "raw"' --json
check valid_proxy.slf '"triangles": 6' --json
check valid.slf "^proxy: none$"
check valid.slf '"proxy": null' --json
# A damaged proxy is reported in the description; the rest is still shown.
check 9010_proxy_vertex_nan.slf "^proxy: unreadable: .*'prxy' byte 24: vertex 0"
check 9010_proxy_vertex_nan.slf '"error": ' --json
exit $fail
