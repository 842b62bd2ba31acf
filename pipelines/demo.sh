#!/usr/bin/env bash
# The main job, from nothing: installs what is needed, builds, then
#  1. shakes a real clip with known jitter (Debian's opencv-doc vtest.avi, a
#     fixed surveillance camera), writing out/shaky.mp4 and the applied
#     shake to out/shake.csv;
#  2. stabilizes it with stableflow at its defaults: out/stabilized.mp4;
#  3. puts both side by side: out/side-by-side.mp4 (left shaky, right
#     stabilized).
# Usage: pipelines/demo.sh [input-video]   (default: vtest.avi)
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
source pipelines/env.sh

input="${1:-/usr/share/doc/opencv-doc/examples/data/vtest.avi}"
out=out
mkdir -p "$out"
encode="videoconvert ! video/x-raw,format=I420 ! x264enc speed-preset=veryfast bitrate=4000 ! mp4mux"

echo "1/3 shaking $input -> $out/shaky.mp4"
gst-launch-1.0 -q filesrc location="$input" ! decodebin ! videoconvert ! \
  shake seed=7 translation=6 rotation=0.5 low-hz=0.5 high-hz=4 location="$out/shake.csv" ! \
  $encode ! filesink location="$out/shaky.mp4"

echo "2/3 stabilizing -> $out/stabilized.mp4"
gst-launch-1.0 -q filesrc location="$out/shaky.mp4" ! decodebin ! videoconvert ! \
  stableflow ! $encode ! filesink location="$out/stabilized.mp4"

echo "3/3 side by side -> $out/side-by-side.mp4"
pipelines/side-by-side.sh "$out/shaky.mp4" "$out/stabilized.mp4" "$out/side-by-side.mp4"
echo "done: $out/shaky.mp4 $out/stabilized.mp4 $out/side-by-side.mp4"
