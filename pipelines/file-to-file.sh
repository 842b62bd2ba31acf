#!/usr/bin/env bash
# Stabilizes a video file into an MP4 (H.264), keeping its sound, turning a
# phone's portrait clip upright before it is stabilized (so that the motion
# and the crop are those the viewer sees), keeping the container's metadata
# where it can, and showing its progress.  Extra arguments are stableflow
# properties, e.g.  k=1.9 window=15 border=crop
# Usage: pipelines/file-to-file.sh input output.mp4 [property=value ...]
# The work is done by file-to-file.py, next to this script: see its comment.
exec /usr/bin/python3 "$(dirname "$0")/file-to-file.py" "$@"
