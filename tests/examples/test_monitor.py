"""Smoke test of pipelines/monitor.py: two seconds of its test source, with
no window; it must print each frame's figures, in order, and a summary in
which the output is steadier than the input."""
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MONITOR = os.path.join(HERE, "..", "..", "pipelines", "monitor.py")
NUMBER = r"([-+]?\d+\.\d+)"
# The running shake figures are "nan" until a frame's motion is known (a
# pair of frames and enough RANSAC inliers: the test pattern's first frames
# can have fewer than the 10 needed), then numbers to the end.
SHAKE = r"(nan|\d+\.\d+)"
LINE = re.compile(
    r"^frame +(\d+)  t +%s s  motion +%s +%s px  correction +%s +%s px +%s "
    r"deg  zoom %s  inliers +(\d+)/ *(\d+) +%s ms  shake +%s -> +%s px$"
    % ((NUMBER,) * 8 + (SHAKE,) * 2))
SUMMARY = re.compile(r"^(\d+) frames: frame-to-frame motion %s px RMS in, "
                     r"%s px out$" % (NUMBER, NUMBER))
SECONDS = 2
FPS = 30


def main():
    run = subprocess.run(
        [sys.executable, MONITOR, "--no-display", "--seconds", str(SECONDS),
         "test"], capture_output=True, text=True, timeout=60)
    sys.stderr.write(run.stderr)
    assert run.returncode == 0, "monitor.py exited with %d" % run.returncode
    lines = run.stdout.splitlines()
    frames = [LINE.match(line) for line in lines[:-1]]
    assert all(frames), "not a line of figures: %r" % next(
        line for line, m in zip(lines, frames) if not m)
    numbers = [int(m.group(1)) for m in frames]
    # A live source for SECONDS: about that many frames, every one of them
    # (stableflow's held frames come out at the end of stream).
    assert len(numbers) >= 0.75 * SECONDS * FPS, "%d frames" % len(numbers)
    assert numbers == list(range(len(numbers))), numbers
    shake_known = False
    for m in frames:
        values = [float(v) for v in m.groups()]
        shake = values[-2:]
        assert all(math.isfinite(v) for v in values[:-2]), m.group(0)
        if shake_known:
            assert all(math.isfinite(v) for v in shake), m.group(0)
        shake_known = all(math.isfinite(v) for v in shake)
        if not shake_known:
            assert all(math.isnan(v) for v in shake), m.group(0)
        assert int(m.group(9)) <= int(m.group(10)), "more inliers than corners"
    assert shake_known, "the running shake figures never became known"
    assert int(frames[-1].group(10)) > 20, "too few corners tracked"
    summary = SUMMARY.match(lines[-1])
    assert summary, "no summary: %r" % lines[-1]
    assert int(summary.group(1)) == len(numbers)
    rms_in, rms_out = float(summary.group(2)), float(summary.group(3))
    assert rms_in > 1.0, "the test source is not shaky: %.2f px" % rms_in
    assert rms_out < 0.3 * rms_in, "%.2f px out of %.2f in" % (rms_out, rms_in)
    print("%d frames, %.2f px in, %.2f px out" % (len(numbers), rms_in,
                                                   rms_out))


if __name__ == "__main__":
    main()
