#!/usr/bin/env bash
# slf-viewer under Xvfb: a scripted session (orbit drags, a filter key, a projection key)
# whose screenshots, read back from the X server, must match `slf view`'s offscreen image for
# the camera the viewer reports. Expected identical (the window shows the offscreen
# renderer's own pixels); the stated tolerance is PSNR >= 50 dB, for displays that lose bits.
# Then a file's coarse frame first (spec/viewer.md section 12): the first frame shown is the
# coarse one (`slf view --lod 3`'s image, and not the full one), and after `wait` the window
# shows `slf view`'s full-detail image.
# Exit 77 (ctest: skipped) with a message where Xvfb or the viewer is missing.
set -euo pipefail
slf=$1
viewer=$2
work=$3
if [ ! -x "$viewer" ]; then echo "SKIPPED: slf-viewer was not built (needs libglfw3-dev, libx11-dev)"; exit 77; fi
if ! command -v xvfb-run >/dev/null; then echo "SKIPPED: xvfb-run not installed (apt-get install xvfb xauth)"; exit 77; fi
mkdir -p "$work"
cd "$work"
cat > session.txt <<'SCRIPT'
# 100 px left and 25 px up: azimuth 30 - 40 = -10, elevation 20 - 10 = 10
drag 100 0
drag 0 -25
key n
screenshot shot_linear.png
key p
scroll 1
screenshot shot_parallel.png
quit
SCRIPT
xvfb-run -a -s "-screen 0 640x480x24" "$viewer" --demo --size 96x80 --script session.txt > session.log
cat session.log
grep -q "screenshot shot_linear.png: azimuth -10 elevation 10 .* perspective interpolated" session.log
grep -q "screenshot shot_parallel.png: azimuth -10 elevation 10 .* parallel interpolated" session.log
grep -q "status: lookup .* ms + drawing .* ms" session.log
# The parallel shot was zoomed in one notch: ortho height 2.2222 / 1.1.
ortho=$(sed -n 's/^screenshot shot_parallel.png: .* ortho-height \([0-9.e+-]*\) .*/\1/p' session.log)
check() {
  local shot=$1; shift
  "$slf" view --demo --size 96x80 --azimuth -10 --elevation 10 --filter interpolated "$@" -o "ref_$shot" \
    --compare "$shot" | tee compare.log
  psnr=$(sed -n 's/^PSNR against .*: \(.*\) dB$/\1/p' compare.log)
  if [ "$psnr" != "inf" ] && ! awk -v p="$psnr" 'BEGIN { exit !(p >= 50) }'; then
    echo "FAIL: $shot is $psnr dB from the offscreen image"; exit 1
  fi
}
check shot_linear.png
check shot_parallel.png --parallel --ortho-height "$ortho"
echo "window screenshots match the offscreen viewer"

# Coarse frame first, on a small field file (octahedron level 3, directional level 4).
"$slf" render-scene --builtin textured-mesh --slf field.slf --positional-level 3 --directional-level 4 --quiet
cat > coarse.txt <<'SCRIPT'
# The first command sees the first frame shown; wait: until full detail is shown.
screenshot shot_first.png
wait
screenshot shot_full.png
quit
SCRIPT
xvfb-run -a -s "-screen 0 640x480x24" "$viewer" field.slf --size 96x80 --script coarse.txt > coarse.log
cat coarse.log
grep -q "^first frame (coarse, LOD 3) shown .* ms after opening" coarse.log
grep -q "^full frame (LOD 0) shown .* ms after opening" coarse.log
grep -q "screenshot shot_first.png: .* lod 3 coarse$" coarse.log
grep -q "status: .* | coarse frame, full detail loading" coarse.log
grep -q "screenshot shot_full.png: .* lod 0 full$" coarse.log
grep -q "status: .* | full frame" coarse.log
psnr_of() {  # PSNR of a screenshot against `slf view` with the given options
  local shot=$1; shift
  "$slf" view field.slf --size 96x80 "$@" -o "ref_$shot" --compare "$shot" > compare.log
  sed -n 's/^PSNR against .*: \(.*\) dB$/\1/p' compare.log
}
at_least_50() { [ "$1" = "inf" ] || awk -v p="$1" 'BEGIN { exit !(p >= 50) }'; }
p=$(psnr_of shot_first.png --lod 3)
at_least_50 "$p" || { echo "FAIL: the first frame is $p dB from slf view --lod 3"; exit 1; }
p=$(psnr_of shot_first.png)
if at_least_50 "$p"; then echo "FAIL: the first frame is already the full one ($p dB)"; exit 1; fi
p=$(psnr_of shot_full.png)
at_least_50 "$p" || { echo "FAIL: the full frame is $p dB from slf view"; exit 1; }
# Without it the first frame is the full one.
xvfb-run -a -s "-screen 0 640x480x24" "$viewer" field.slf --size 96x80 --no-coarse-first --script coarse.txt > plain.log
grep -q "^first frame (full, LOD 0)" plain.log
grep -q "screenshot shot_first.png: .* lod 0 full$" plain.log
echo "coarse frame first, then the full frame of the offscreen viewer"
