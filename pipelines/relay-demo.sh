#!/usr/bin/env bash
# stableflow-relay without a camera: a shaky test camera (tests/relay/camera.py,
# H.264 and AAC) on port 8555 and the relay in front of it on 8554.  Compare
#   ffplay -rtsp_transport tcp rtsp://127.0.0.1:8555/demo   (the camera)
#   ffplay -rtsp_transport tcp rtsp://127.0.0.1:8554/demo   (through the relay)
# Usage: pipelines/relay-demo.sh [WxH] [stableflow property=value ...]
# Ctrl-C stops both.
set -euo pipefail
source "$(dirname "$0")/env.sh"
size="${1:-640x360}"
[ $# -gt 0 ] && shift
relay="$here/build/relay/stableflow-relay"
[ -x "$relay" ] || relay=stableflow-relay
config="$(mktemp)"
trap 'kill $(jobs -p) 2>/dev/null; rm -f "$config"' EXIT
echo "demo rtsp://127.0.0.1:8555/demo $*" > "$config"
# The camera lives as long as its stdin: a pipe from this script.
sleep infinity | /usr/bin/python3 "$here/tests/relay/camera.py" --size "$size" 8555 demo >/dev/null &
sleep 1
echo "camera: rtsp://127.0.0.1:8555/demo  relay: rtsp://127.0.0.1:8554/demo"
"$relay" --port 8554 --config "$config"
