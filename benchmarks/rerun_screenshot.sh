#!/bin/sh
# Screenshots of the Rerun viewer without a display: Xvfb, Mesa's software Vulkan, xdotool.
#   apt-get install xvfb mesa-vulkan-drivers xdotool      (once)
#   sh benchmarks/rerun_screenshot.sh logs/puma_circle.rrd out.png [WIDTHxHEIGHT] [--timeout S]
# ~15-30 s a shot. Each shot has its own X display and port (several may run at once), the
# pointer away from the window (no tooltip), and leaves nothing running; see
# kinsim/recording/screenshot.py.
exec python -m kinsim.recording.screenshot "$@"
