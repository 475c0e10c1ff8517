#!/usr/bin/env bash
# slf-viewer under Xvfb: a scripted session (orbit drags, a filter key, a projection key)
# whose screenshots, read back from the X server, must match `slf view`'s offscreen image for
# the camera the viewer reports. Expected identical (the window shows the offscreen
# renderer's own pixels); the stated tolerance is PSNR >= 50 dB, for displays that lose bits.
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
