#!/usr/bin/env bash
# Puts two clips of the same size side by side (left | right) in one file.
# Usage: pipelines/side-by-side.sh left.mp4 right.mp4 out.mp4
set -euo pipefail
source "$(dirname "$0")/env.sh"
left="$1" right="$2" output="$3"
width=$(gst-discoverer-1.0 "$left" | sed -n 's/.*Width: \([0-9]*\).*/\1/p' | head -1)
gst-launch-1.0 -q compositor name=mix sink_1::xpos="${width:-640}" ! \
  videoconvert ! video/x-raw,format=I420 ! x264enc speed-preset=veryfast bitrate=6000 ! \
  mp4mux ! filesink location="$output" \
  filesrc location="$left" ! decodebin ! videoconvert ! mix.sink_0 \
  filesrc location="$right" ! decodebin ! videoconvert ! mix.sink_1
