#!/usr/bin/env bash
# Stabilizes a video file into an MP4 (H.264).  Extra arguments are
# stableflow properties, e.g.  k=1.9 window=15 border=crop
# Usage: pipelines/file-to-file.sh input output.mp4 [property=value ...]
set -euo pipefail
source "$(dirname "$0")/env.sh"
input="$1" output="$2"
shift 2
gst-launch-1.0 -q filesrc location="$input" ! decodebin ! videoconvert ! \
  stableflow "$@" ! videoconvert ! video/x-raw,format=I420 ! \
  x264enc speed-preset=veryfast ! mp4mux ! filesink location="$output"
