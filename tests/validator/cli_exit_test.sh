#!/usr/bin/env bash
# `slf validate` exit statuses and formats: 0 valid, 3 invalid, 2 unreadable, 1 usage.
#   cli_exit_test.sh <slf binary> <make_validator_corpus binary>
set -u
slf=$1
make_corpus=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$make_corpus" "$dir" >/dev/null || { echo "corpus generation failed"; exit 1; }
fail=0
expect() {  # expect STATUS ARGS...
  local want=$1; shift
  "$slf" validate "$@" >"$dir/out" 2>"$dir/err"
  local got=$?
  if [ "$got" != "$want" ]; then echo "slf validate $*: exit $got, expected $want"; cat "$dir/out" "$dir/err"; fail=1; fi
}
expect 0 "$dir/valid.slf"
expect 0 "$dir/1008_compatible_features.slf"       # a warning only
expect 0 "$dir/valid_proxy.slf"
expect 3 "$dir/9010_proxy_vertex_nan.slf"
expect 3 "$dir/4010_subblock_offset.slf"
expect 3 "$dir/valid.slf" "$dir/1003_header_crc.slf"
expect 2 "$dir/does_not_exist.slf"
expect 2 "$dir/valid.slf" "$dir/does_not_exist.slf"
expect 1
expect 1 --format xml "$dir/valid.slf"
expect 3 --format json "$dir/6012_mesh_inward.slf"
grep -q '"code": 6012' "$dir/out" || { echo "json lacks code 6012"; cat "$dir/out"; fail=1; }
expect 3 "$dir/2009_chunk_crc.slf"
grep -q "error 2009 at byte" "$dir/out" || { echo "text lacks 'error 2009 at byte'"; cat "$dir/out"; fail=1; }
exit $fail
