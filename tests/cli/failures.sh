#!/usr/bin/env bash
# Clean failures (issue 17, item 7): sizes a command cannot afford are refused before any
# output exists, with the number; bad meshes are named; an interrupted convert leaves no
# temporary; the limits messages say the real limits; --quiet is quiet; a view and its ground
# truth share one camera default, and `view --compare` prints the PSNR.
set -euo pipefail
slf=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# run EXPECTED_RC PATTERN CMD...: the command exits EXPECTED_RC and its stderr matches PATTERN.
expect() {
  local want=$1 pattern=$2; shift 2
  local rc=0
  "$@" >"$work/out.txt" 2>"$work/err.txt" || rc=$?
  [ "$rc" -eq "$want" ] || { cat "$work/err.txt" >&2; fail "$* exited $rc, want $want"; }
  grep -q -- "$pattern" "$work/err.txt" || { cat "$work/err.txt" >&2; fail "$*: no \"$pattern\" in the error"; }
}

# Memory: refused with the number, before any folder or file is made. 64 workers each holding
# a 32768^2 slab image need about 2 TiB, more than any machine this runs on.
expect 3 "needs about .* GiB of memory, more than the" \
  "$slf" render-scene --phantom --cube "$work/cube_huge" --cube-uv 4096 --cube-st 32768 --threads 64
[ ! -e "$work/cube_huge" ] || fail "a refused --cube left a folder"
# Under a 4 GB address-space limit (not where a sanitizer's shadow memory needs more).
if (ulimit -v 4000000 && "$slf" --version) >/dev/null 2>&1; then
  expect 3 "a 16384x16384 image needs about 8.5 GiB of memory, more than the .* (ulimit -v) leaves" \
    bash -c 'ulimit -v 4000000 && exec "$0" render-scene --phantom --image "$1" --size 16384x16384' "$slf" "$work/big.png"
  [ ! -e "$work/big.png" ] || fail "a refused render left an image"
  expect 3 "a 16384x16384 frame needs about .* GiB of memory" \
    bash -c 'ulimit -v 4000000 && exec "$0" view --demo -o "$1" --size 16384x16384' "$slf" "$work/big_view.png"
  expect 3 "needs about .* GiB of memory" \
    bash -c 'ulimit -v 4000000 && exec "$0" render-scene --phantom --cube "$1" --cube-uv 4096 --cube-st 32768' \
    "$slf" "$work/cube_4g"
  [ ! -e "$work/cube_4g" ] || fail "a refused --cube left a folder under ulimit -v"
else
  echo "note: ulimit -v 4000000 leaves this build no room to start (a sanitizer?); the 4 GB cases are skipped"
fi

# The limits say what they are: one image side for view and render-scene.
expect 1 "1 <= W, H <= 16384" "$slf" render-scene --phantom --image "$work/a.png" --size 32768x32768
expect 1 "1 <= W, H <= 16384" "$slf" view --demo -o "$work/a.png" --size 16385x16
expect 1 "not in range 1 to 32768" "$slf" render-scene --phantom --cube "$work/c" --cube-st 100000
expect 1 "not in range 1 to 4096" "$slf" render-scene --phantom --cube "$work/c" --cube-uv 5000
expect 1 "not in range 8 to 128" "$slf" convert "$work/none.lid" -o "$work/v.slf" --volume-resolution 5
[ ! -e "$work/c" ] || fail "a refused --cube-st left a folder"

# A mesh with no triangles is named, not rendered black.
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n' \
  >"$work/empty.ply"
echo '{"meshes": [{"path": "empty.ply"}]}' >"$work/empty.json"
expect 1 "meshes\[0\]: '.*empty.ply' has 0 triangles" "$slf" render-scene "$work/empty.json" --image "$work/e.png" --size 8x8
[ ! -e "$work/e.png" ] || fail "a scene without triangles rendered an image"

# convert --quiet prints nothing but warnings and errors.
"$slf" render-scene --phantom --cube "$work/cube" --cube-uv 4 --cube-st 32 --quiet || fail "render-scene --cube"
"$slf" convert "$work/cube/cube.lid" -o "$work/q.slf" --positional-level 2 --directional-level 2 --fit box \
  --resample quadrilinear --quiet >"$work/q.txt" 2>&1 || fail "convert --quiet"
[ -s "$work/q.slf" ] || fail "convert --quiet wrote no field"
[ ! -s "$work/q.txt" ] || { cat "$work/q.txt" >&2; fail "convert --quiet printed something"; }

# SIGTERM during convert: the temporary goes, the exit status says so. A job long enough
# (seconds) not to finish before the temporary appears.
"$slf" convert "$work/cube/cube.lid" -o "$work/killed.slf" --positional-level 6 --directional-level 5 --fit box \
  --resample quadrilinear -q & pid=$!
for _ in $(seq 1 1200); do
  compgen -G "$work/killed.slf.tmp-*" >/dev/null && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.05
done
compgen -G "$work/killed.slf.tmp-*" >/dev/null || fail "convert made no temporary within 60 s"
kill -TERM $pid
rc=0; wait $pid || rc=$?
[ $rc -ne 0 ] || fail "convert ended by SIGTERM exited 0"
! compgen -G "$work/killed.slf*" >/dev/null || fail "SIGTERM left $(ls "$work"/killed.slf*)"

# One camera default: a field's view and the scene's truth need no camera options to line up.
"$slf" render-scene --phantom --slf "$work/t.slf" --positional-level 5 --directional-level 4 \
  --image "$work/truth.png" --size 64x64 --quiet || fail "render-scene --slf --image"
"$slf" view "$work/t.slf" -o "$work/v.png" --size 64x64 --compare "$work/truth.png" >"$work/same.txt" \
  || fail "view --compare"
"$slf" view "$work/t.slf" -o "$work/w.png" --size 64x64 --azimuth 45 --compare "$work/truth.png" >"$work/other.txt" \
  || fail "view --compare, another azimuth"
same=$(sed -n "s/^PSNR against '.*truth.png': \([0-9.]*\) dB$/\1/p" "$work/same.txt")
other=$(sed -n "s/^PSNR against '.*truth.png': \([0-9.]*\) dB$/\1/p" "$work/other.txt")
[ -n "$same" ] && [ -n "$other" ] || fail "view --compare printed no PSNR"
# Measured: 30.1 dB, 27.4 dB 15 degrees off; the old render-scene default (azimuth 0,
# elevation 0, distance 4) against view's gave 13.5 dB.
awk -v a="$same" -v b="$other" 'BEGIN { exit !(a > 25 && a > b + 1.5) }' \
  || fail "the default cameras do not line up: PSNR $same dB, against $other dB 15 degrees off"
expect 1 "is 64x64, the view 32x32" "$slf" view "$work/t.slf" -o "$work/x.png" --size 32x32 --compare "$work/truth.png"
# One name per idea: --filter nearest|interpolated everywhere; the old "linear" still reads
# as interpolated for one release, with a note.
"$slf" view --demo --size 32x32 -o "$work/interp.png" --filter interpolated 2>"$work/err.txt" || fail "view --filter interpolated"
# (the note itself, not any stderr: a sanitizer build prints its suppression summary there)
! grep -q "deprecated" "$work/err.txt" || fail "view --filter interpolated printed a deprecation note"
"$slf" view --demo --size 32x32 -o "$work/linear.png" --filter linear 2>"$work/err.txt" || fail "view --filter linear"
grep -q "deprecated: use --filter interpolated" "$work/err.txt" || fail "view --filter linear gave no deprecation note"
cmp -s "$work/interp.png" "$work/linear.png" || fail "--filter linear is not --filter interpolated"
# (help into a file first: grep -q closing the pipe early would fail the pipeline)
"$slf" view --help >"$work/help.txt"
grep -q "'linear' (the old spelling) is deprecated" "$work/help.txt" || fail "view --help has no deprecation note"
"$slf" convert --help >"$work/help.txt"
grep -q "{nearest,interpolated}" "$work/help.txt" || fail "convert --filter is not nearest|interpolated"
"$slf" convert "$work/cube/cube.lid" -o "$work/old_filter.slf" --positional-level 2 --directional-level 2 --fit box \
  --resample quadrilinear --quiet --filter linear 2>/dev/null || fail "convert --filter linear (old spelling)"
cmp -s "$work/q.slf" "$work/old_filter.slf" || fail "convert --filter linear differs from the default (interpolated)"
"$slf" bench --help >"$work/help.txt"
grep -q -- "-o,--output,--out" "$work/help.txt" || fail "bench has no -o/--output"
# Camera numbers must be finite (CLI11 reads "nan" as a number; a NaN distance meant "fit").
# One spelling of a point for view and render-scene: X,Y,Z (render-scene still takes X Y Z).
"$slf" render-scene --phantom --size 16x16 --image "$work/tc.png" --target 0.1,0,0 >/dev/null 2>&1 || fail "--target X,Y,Z"
"$slf" render-scene --phantom --size 16x16 --image "$work/ts.png" --target 0.1 0 0 >/dev/null 2>&1 || fail "--target X Y Z"
cmp -s "$work/tc.png" "$work/ts.png" || fail "--target 0.1,0,0 and 0.1 0 0 differ"
expect 1 "--target: At least 3 required but received 2" "$slf" render-scene --phantom --size 16x16 --image "$work/t2.png" --target 0,0
expect 1 "--distance: must be finite, got nan" "$slf" render-scene --phantom --distance nan --image "$work/nan.png"
[ ! -e "$work/nan.png" ] || fail "a refused render-scene --distance nan wrote an image"
expect 1 "--distance: must be finite, got inf" "$slf" view --demo --distance inf -o "$work/inf.png"
expect 1 "--ortho-height: must be > 0, got -2" "$slf" view --demo --parallel --ortho-height -2 -o "$work/neg.png"
expect 1 "--azimuth: must be finite, got nan" "$slf" view --demo --azimuth nan -o "$work/az.png"
expect 1 "--fov: must be > 0, got 0" "$slf" render-scene --phantom --fov 0 --image "$work/fov.png"
echo "cli failures: ok (default cameras: $same dB, 15 degrees off: $other dB)"
