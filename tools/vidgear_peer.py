"""vidgear's Stabilizer as a peer for tools/benchmark-real.

    PYTHON vidgear_peer.py [--smoothing-radius 25] IN OUT.mkv

Reads IN with OpenCV, stabilizes every frame with vidgear's Stabilizer
(its default mode, the average sliding window, at smoothing_radius 25 and
its default border: black, no border_size, no crop_n_zoom) and writes OUT
losslessly (FFV1). Run it with a Python that has vidgear installed
(benchmark-real makes a virtual environment for it).

Every input frame comes out, in order. vidgear's stabilizer returns None
until its window of smoothing_radius frames is full and then one frame per
input, smoothing_radius - 1 frames behind; it has no flush, and the first
frame it is given does not come out (0.3.6: the full queue drops it on the
next append). So the stabilizer is given the first frame twice and, after
the last frame, the last frame again until every frame has come out: at
both ends the path is held where it was (a repeated frame is no motion).
The helper fails if the count of frames out differs from the count in.
"""
import argparse
import sys

import cv2


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("src")
    p.add_argument("dst")
    p.add_argument("--smoothing-radius", type=int, default=25)
    args = p.parse_args()

    from vidgear.gears.stabilizer import Stabilizer
    stabilizer = Stabilizer(smoothing_radius=args.smoothing_radius)

    cap = cv2.VideoCapture(args.src)
    if not cap.isOpened():
        sys.exit(f"cannot open {args.src}")
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    writer = None
    frames_in = frames_out = 0

    def put(frame):
        nonlocal writer, frames_out
        out = stabilizer.stabilize(frame)
        if out is None or frames_out == frames_in:
            return
        if writer is None:
            h, w = out.shape[:2]
            writer = cv2.VideoWriter(args.dst, cv2.VideoWriter_fourcc(*"FFV1"),
                                     fps, (w, h))
            if not writer.isOpened():
                sys.exit(f"cannot write {args.dst}")
        writer.write(out)
        frames_out += 1

    last = None
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        if last is None:
            put(frame)  # the copy the stabilizer drops
        frames_in += 1
        put(frame)
        last = frame
    if last is None:
        sys.exit(f"{args.src}: no frames")
    # Flush: the last frame again until every input frame has come out
    # (bounded, in case a later vidgear holds more than its window).
    for _ in range(4 * args.smoothing_radius + 4):
        if frames_out == frames_in:
            break
        put(last)
    if writer is not None:
        writer.release()
    if frames_out != frames_in:
        sys.exit(f"{frames_out} frames out of {frames_in}")


if __name__ == "__main__":
    main()
