#!/usr/bin/env bash
# render-scene -> convert (one pass and 2 shards) -> merge -> validate -> info -> view -> export.
# Each step must succeed, the merged file must equal the one-pass file byte for byte, and
# bad input must fail with the documented exit status and a message naming the file.
set -euo pipefail
slf=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$slf" --help | grep -q convert || fail "slf --help does not list convert"
for c in convert merge export validate info view render-scene bench demo; do
  "$slf" "$c" --help >/dev/null || fail "slf $c --help"
done

"$slf" render-scene --phantom --cube "$work/cube" --cube-uv 4 --cube-st 32 >/dev/null 2>&1 \
  || fail "render-scene --cube"
[ -f "$work/cube/cube.lid" ] || fail "no cube.lid"

common=(--positional-level 3 --directional-level 3 --centre 0,0,0 --radius 1.2)
"$slf" convert "$work/cube/cube.lid" -o "$work/one.slf" "${common[@]}" > "$work/convert.txt" \
  || fail "convert"
grep -qi coverage "$work/convert.txt" || fail "convert prints no coverage"
"$slf" convert "$work/cube/cube.lid" -o "$work/part0" --shard 0/2 "${common[@]}" >/dev/null || fail "shard 0/2"
"$slf" convert "$work/cube/cube.lid" -o "$work/part1" --shard 1/2 "${common[@]}" >/dev/null || fail "shard 1/2"
"$slf" merge "$work/part1" "$work/part0" -o "$work/merged.slf" >/dev/null || fail "merge"
cmp -s "$work/one.slf" "$work/merged.slf" || fail "merged shards differ from the one-pass file"

"$slf" validate "$work/one.slf" >/dev/null || fail "validate rejects a converted file"
"$slf" validate --format json "$work/one.slf" | grep -q '"valid"' || fail "validate --format json"
"$slf" info "$work/one.slf" --json | grep -q '"alpha"' || fail "info --json"
"$slf" info "$work/one.slf" | grep -q "features" && fail "info names features a 1.0 file does not use"
# A generated mesh left out of the file (--omit-mesh, required-feature bit 1): info says so.
"$slf" convert "$work/cube/cube.lid" -o "$work/omitted.slf" "${common[@]}" --omit-mesh >/dev/null \
  || fail "convert --omit-mesh"
"$slf" info "$work/omitted.slf" >"$work/omitted.txt" || fail "info of a field without its mesh"
grep -q "features: required 2 (generated mesh omitted)" "$work/omitted.txt" || fail "info names no omitted mesh feature"
grep -q "mesh not stored (generated when read)" "$work/omitted.txt" || fail "info does not say the mesh is not stored"
"$slf" info "$work/omitted.slf" --json | grep -q '"mesh_stored": false' || fail "info --json: mesh_stored"

"$slf" view "$work/one.slf" -o "$work/view.png" --size 64x64 --turntable 3 >"$work/view.txt" || fail "view"
[ -s "$work/view.png" ] || fail "view wrote no image"
grep -qi lookup "$work/view.txt" || fail "view --turntable prints no lookup time"

"$slf" export "$work/one.slf" --slab "$work/cube/cube.lid" -o "$work/back/back.lid" >"$work/export.txt" \
  || fail "export --slab"
grep -qi psnr "$work/export.txt" || fail "export prints no PSNR"
"$slf" export "$work/one.slf" --sphere 0 -o "$work/sphere.png" >/dev/null || fail "export --sphere"
"$slf" export "$work/one.slf" --mesh --view 1,0,0 -o "$work/mesh.ply" >/dev/null || fail "export --mesh"

# Bad input: a truncated file is invalid (3), a missing one an I/O failure (2).
head -c 100 "$work/one.slf" > "$work/cut.slf"
set +e
"$slf" validate "$work/cut.slf" >/dev/null 2>&1; rc=$?
[ $rc -eq 3 ] || fail "validate of a truncated file exited $rc, want 3"
"$slf" validate "$work/nothing.slf" >/dev/null 2>"$work/err.txt"; rc=$?
[ $rc -eq 2 ] || fail "validate of a missing file exited $rc, want 2"
grep -q nothing.slf "$work/err.txt" || fail "the error does not name the missing file"
"$slf" convert "$work/missing.lid" -o "$work/x.slf" >/dev/null 2>"$work/err.txt"; rc=$?
"$slf" convert "$work/cube/cube.lid" -o "$work/far.slf" --radius 1e300 >/dev/null 2>"$work/err_radius.txt"; rc_radius=$?
set -e
[ $rc_radius -eq 1 ] || fail "convert --radius 1e300 exited $rc_radius, want 1 (usage)"
grep -q "radius 1e300 is outside" "$work/err_radius.txt" || fail "the --radius error does not say the bounds"
[ ! -e "$work/far.slf" ] || fail "a refused --radius left an output file"
[ $rc -ne 0 ] || fail "convert of a missing input succeeded"
grep -q missing.lid "$work/err.txt" || fail "convert's error does not name the input"
[ ! -e "$work/x.slf" ] || fail "a failed convert left an output file"

# Built-in benchmark scenes; a 4-channel field from exact rays; export of chosen cameras only.
for b in textured-mesh ct-volume; do
  "$slf" render-scene --builtin "$b" --describe --image "$work/$b.png" --size 32x32 --quiet >"$work/describe.txt" \
    || fail "render-scene --builtin $b"
  grep -q "^$b: " "$work/describe.txt" || fail "render-scene --builtin $b --describe names no scene"
  [ -s "$work/$b.png" ] || fail "render-scene --builtin $b wrote no image"
done
"$slf" render-scene --builtin textured-mesh --slf "$work/rgba.slf" --rgba --positional-level 2 --directional-level 2 \
  --radius 1.2 --quiet || fail "render-scene --slf --rgba"
"$slf" info "$work/rgba.slf" --json >"$work/rgba.json" || fail "info of the --rgba field"
grep -q 'RGBA8' "$work/rgba.json" || fail "render-scene --rgba wrote no 4-channel field"
grep -q 'straight' "$work/rgba.json" || fail "render-scene --rgba: alpha is not straight"
"$slf" export "$work/one.slf" --slab "$work/cube/cube.lid" -o "$work/only/only.lid" --only 1,2 --only 3,0 \
  >"$work/only.txt" || fail "export --only"
[ "$(ls "$work/only" | grep -c '\.png$')" -eq 12 ] || fail "export --only wrote other than 6 slabs x 2 images"
[ -f "$work/only/cube_px.1.2.png" ] && [ -f "$work/only/cube_nz.3.0.png" ] && [ ! -e "$work/only/cube_px.0.0.png" ] \
  || fail "export --only wrote the wrong cameras"
[ -f "$work/only/only.lid" ] || fail "export --only wrote no .lid"
grep -q "PSNR against .*camera(s) 1,2 3,0 of every slab" "$work/only.txt" || fail "export --only prints no PSNR"
[ "$(grep -c "^  slab " "$work/only.txt")" -eq 6 ] || fail "export --only prints no PSNR per slab"
set +e
"$slf" export "$work/one.slf" --slab "$work/cube/cube.lid" -o "$work/bad/bad.lid" --only 4,0 >/dev/null 2>"$work/err.txt"
rc=$?
"$slf" render-scene --builtin teapot --describe >/dev/null 2>&1; rc_builtin=$?
set -e
[ $rc -eq 1 ] || fail "export --only 4,0 of a 4 x 4 grid exited $rc, want 1 (usage)"
grep -q "outside slab 0 'cube_px' (4 x 4 cameras" "$work/err.txt" || fail "the --only error does not name the slab and its grid"
[ $rc_builtin -ne 0 ] || fail "render-scene --builtin teapot succeeded"
# Sphere fitting, depth-aware resampling, the stored proxy and held-out cameras.
small=(--positional-level 3 --directional-level 3)
"$slf" convert "$work/cube/cube.lid" -o "$work/fit.slf" "${small[@]}" --hold-out 1,2 >"$work/fit.txt" \
  || fail "convert with the default fit"
grep -q "^fit: silhouette hull (background detected" "$work/fit.txt" || fail "convert prints no silhouette fit"
# At 32 px from 4 x 4 cameras more than half of the phantom's hull is photo-consistent: depth.
grep -q "^sphere: silhouette, resampling: depth" "$work/fit.txt" || fail "default is not silhouette + depth"
"$slf" info "$work/fit.slf" >"$work/fit_info.txt" || fail "info of a fitted field"
grep -Eq "^proxy: (photo-consistent hull|visual hull)," "$work/fit_info.txt" || fail "the fitted field stores no proxy"
grep -q "fit = silhouette" "$work/fit_info.txt" || fail "the fit is not in the metadata"
grep -q "held_out = 1,2" "$work/fit_info.txt" || fail "the held-out camera is not in the metadata"
"$slf" validate "$work/fit.slf" >/dev/null || fail "validate rejects a field with a proxy"
"$slf" export "$work/fit.slf" --slab "$work/cube/cube.lid" -o "$work/held/held.lid" --only 1,2 >"$work/held.txt" \
  || fail "export of the held-out camera"
grep -q "PSNR against" "$work/held.txt" || fail "the held-out export prints no PSNR"
"$slf" convert "$work/cube/cube.lid" -o "$work/box.slf" "${small[@]}" --fit box --resample quadrilinear \
  >"$work/box.txt" || fail "convert --fit box --resample quadrilinear"
grep -q "^sphere: box, resampling: quadrilinear" "$work/box.txt" || fail "--fit box --resample quadrilinear ignored"
"$slf" convert "$work/cube/cube.lid" -o "$work/volume.slf" "${small[@]}" --resample volume --volume-epochs 2 \
  >"$work/volume.txt" || fail "convert --resample volume"
grep -q "^sphere: silhouette, resampling: volume" "$work/volume.txt" || fail "--resample volume ignored"
grep -q "^  volume fit: " "$work/volume.txt" || fail "the coverage does not count the rays the volume answered"
"$slf" info "$work/volume.slf" | grep -q "resample = volume (emission-absorption fit: " \
  || fail "the volume fit is not in the metadata"
"$slf" validate "$work/volume.slf" >/dev/null || fail "validate rejects a volume-resampled field"
"$slf" info "$work/box.slf" | grep -q "proxy: none" || fail "a quadrilinear field stores a proxy"
set +e
# Everything differs from a white key: no silhouette bounds anything.
"$slf" convert "$work/cube/cube.lid" -o "$work/nofit.slf" "${small[@]}" --fit silhouette --key-colour 1,1,1 \
  --key-threshold 0 >/dev/null 2>"$work/err_fit.txt"; rc_fit=$?
"$slf" convert "$work/cube/cube.lid" -o "$work/nohold.slf" "${small[@]}" --hold-out 9,0 >/dev/null 2>"$work/err_hold.txt"
rc_hold=$?
set -e
[ $rc_fit -ne 0 ] || fail "--fit silhouette without a usable silhouette succeeded"
grep -q "silhouette fit failed" "$work/err_fit.txt" || fail "the failed fit says nothing"
[ ! -e "$work/nofit.slf" ] || fail "a failed fit left an output file"
[ $rc_hold -ne 0 ] || fail "--hold-out 9,0 of a 4 x 4 grid succeeded"
grep -q "outside slab 0 (4 x 4 cameras)" "$work/err_hold.txt" || fail "the --hold-out error does not name the slab"

# Depth-corrected views (spec/viewer.md section 8): render-scene --slf stores the scene's
# surface as the proxy; view --depth-correct uses it, or a mesh given with --proxy.
"$slf" render-scene --builtin textured-mesh --slf "$work/dc.slf" --positional-level 3 --directional-level 3 \
  --quiet >/dev/null 2>&1 || fail "render-scene --slf with the scene's surface"
"$slf" info "$work/dc.slf" | grep -q "proxy: scene surface, .* 6156 triangles" || fail "no scene-surface proxy in the exact-ray field"
dc_cam=(--azimuth 30 --elevation 20 --distance 4 --fov 40 --size 48x48 --target 0,0,0)
"$slf" view "$work/dc.slf" "${dc_cam[@]}" --depth-correct -o "$work/dc.png" > "$work/dc.txt" \
  || fail "view --depth-correct"
grep -q "corrected" "$work/dc.txt" && [ -s "$work/dc.png" ] || fail "view --depth-correct wrote no image or stats"
"$slf" view "$work/dc.slf" "${dc_cam[@]}" --depth-correct --turntable 2 --no-occlusion | grep -q "steady state:" \
  || fail "view --depth-correct --turntable"
"$slf" view "$work/dc.slf" "${dc_cam[@]}" --depth-correct --correct-by vertices -o "$work/dc_v.png" >/dev/null \
  && ! cmp -s "$work/dc.png" "$work/dc_v.png" || fail "view --depth-correct --correct-by vertices"
# The same view through the compute shader (spec/viewer.md section 8.3): the CPU's picture
# within the stated tolerance (40 dB; measured identical).
"$slf" view "$work/dc.slf" "${dc_cam[@]}" --depth-correct --gpu-decode -o "$work/dc_gpu.png" --compare "$work/dc.png" \
  > "$work/dc_gpu.txt" || fail "view --depth-correct --gpu-decode"
grep -q "depth-corrected (GPU" "$work/dc_gpu.txt" || fail "view --depth-correct --gpu-decode did not say it ran on the GPU"
dc_psnr=$(sed -n "s/^PSNR against .*: \(.*\) dB$/\1/p" "$work/dc_gpu.txt")
[ "$dc_psnr" = inf ] || awk -v p="$dc_psnr" 'BEGIN { exit !(p > 40) }' \
  || fail "the GPU's depth-corrected view is ${dc_psnr} dB from the CPU's"
"$slf" export "$work/dc.slf" --mesh --view 1,0,0 -o "$work/dc_proxy.ply" >/dev/null || fail "export --mesh for a proxy"
"$slf" view "$work/dc.slf" "${dc_cam[@]}" --depth-correct --proxy "$work/dc_proxy.ply" -o "$work/dc2.png" \
  | grep -q "through '$work/dc_proxy.ply'" || fail "view --depth-correct --proxy"
"$slf" render-scene --builtin textured-mesh --slf "$work/dc_none.slf" --positional-level 2 --directional-level 2 \
  --no-proxy --quiet >/dev/null 2>&1 || fail "render-scene --no-proxy"
if "$slf" view "$work/dc_none.slf" --depth-correct -o "$work/never.png" 2> "$work/dc_err.txt"; then
  fail "view --depth-correct without a proxy succeeded"
fi
grep -q "has no depth proxy" "$work/dc_err.txt" || fail "the missing-proxy error does not say so"
"$slf" view "$work/dc.slf" --proxy "$work/dc_proxy.ply" -o "$work/never.png" 2>/dev/null \
  && fail "--proxy without --depth-correct was accepted"
echo "cli end to end: ok"
