#!/usr/bin/env bash
# A screenshot of a recording in the real Rerun viewer on a machine with no
# display or GPU (docs/rerun-screenshot.md): Xvfb and Mesa's llvmpipe Vulkan
# driver, and the viewer's own --screenshot-to, which renders one frame and
# quits (exit code 102 after writing the file). Installs what is missing
# (as root: apt for Xvfb and Mesa, pip for the viewer).
# Usage: rerun-screenshot.sh RUN.rrd OUT.png [WIDTHxHEIGHT]
set -euo pipefail
rrd=$1; out=$2; size=${3:-1280x800}
if ! command -v Xvfb >/dev/null || ! ldconfig -p | grep -q libvulkan.so.1; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
    xvfb mesa-vulkan-drivers libvulkan1 libxkbcommon-x11-0 >/dev/null
fi
python3 -c "import rerun" 2>/dev/null \
  || python3 -m pip install -q --disable-pip-version-check rerun-sdk==0.36.3 2>&1 \
     | grep -v "Running pip as the 'root' user" || true
display=:$((100 + RANDOM % 800))
Xvfb "$display" -screen 0 1920x1200x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2>/dev/null || true' EXIT
sleep 2
rm -f "$out"
DISPLAY=$display timeout 180 rerun --screenshot-to "$out" --window-size "$size" "$rrd" >/dev/null 2>&1 || true
test -s "$out" || { echo "the viewer wrote no screenshot to $out"; exit 1; }
echo "wrote $out"
