#!/bin/sh
# Screenshots of the Rerun viewer without a display: Xvfb and Mesa's software Vulkan.
#   apt-get install xvfb mesa-vulkan-drivers      (once)
#   sh benchmarks/rerun_screenshot.sh logs/puma_circle.rrd out.png [WIDTHxHEIGHT]
# Each shot takes ~15-30 s of software rendering. A fresh HOME and a private port keep a
# viewer already running (port 9876) from receiving the file; the X screen is larger than
# the window so the pointer sits outside it and no tooltip shows.
set -eu
rrd=$1
out=$2
size=${3:-1600x1000}
rerun=$(python -c "from kinsim.recording.write import viewer_executable as v; print(v())")
display=:57
Xvfb "$display" -screen 0 3600x2400x24 -nolisten tcp >/dev/null 2>&1 &
xvfb=$!
trap 'kill "$xvfb"' EXIT
sleep 1
home=$(mktemp -d)
runtime=$(mktemp -d)
HOME=$home DISPLAY=$display XDG_RUNTIME_DIR=$runtime \
    VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json \
    "$rerun" "$rrd" --port 29876 --screenshot-to "$out" --window-size "$size" >/dev/null 2>&1
rm -rf "$home" "$runtime"
echo "$out"
