#!/usr/bin/env bash
# Installs slf's build and test dependencies from Debian 12's packages (apt-get only).
# Runs apt-get only for what is missing, so a second run costs a second.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libopenexr-dev libdraco-dev libzstd-dev libglm-dev libosmesa6-dev
  libpng-dev libspng-dev libtiff-dev libjpeg-dev
  libgtest-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev
  clang-14 libclang-rt-14-dev   # libFuzzer and the sanitizer runtimes
  python3-matplotlib            # bench report plots
  python3-numpy python3-pytest python3-pip python3-setuptools python3-wheel  # python/ and its tests
  parallel                      # GNU parallel: the sharded-conversion recipe and its test
  libglfw3-dev libx11-dev xvfb xauth  # slf-viewer (window) and its test under xvfb-run
  libxrandr-dev                 # X11/extensions/Xrandr.h: glfw3native.h includes it for X11
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=sudo
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
