#!/usr/bin/env bash
# An IP camera over RTSP (H.264), stabilized on screen.  The pipeline's
# latency includes stableflow's (window - 1) / 2 frames, reported through the
# LATENCY query, so the sink schedules frames correctly.
# Usage: pipelines/rtsp-camera.sh rtsp://camera/stream [property=value ...]
set -euo pipefail
source "$(dirname "$0")/env.sh"
url="$1"
shift
gst-launch-1.0 rtspsrc location="$url" latency=200 ! rtph264depay ! \
  h264parse ! avdec_h264 ! videoconvert ! stableflow "$@" ! videoconvert ! \
  autovideosink
