#!/usr/bin/env bash
# A live webcam, stabilized on screen.  A short window keeps the delay low:
# window=9 holds 4 frames (133 ms at 30 fps).
# Usage: pipelines/webcam.sh [/dev/video0] [property=value ...]
set -euo pipefail
source "$(dirname "$0")/env.sh"
device="${1:-/dev/video0}"
shift || true
gst-launch-1.0 v4l2src device="$device" ! videoconvert ! \
  stableflow window=9 "$@" ! videoconvert ! autovideosink
