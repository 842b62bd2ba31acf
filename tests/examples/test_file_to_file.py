"""End-to-end test of pipelines/file-to-file.sh on short clips made here
with ffmpeg: a shaken test picture with a beeping tone, turned sideways by
a rotation tag the way a phone stores a portrait clip.  What comes out is
read back with ffprobe and ffmpeg, which serve as the reference for how a
file plays: every frame, the sound copied (AAC) or re-encoded (Opus) and
in time with the picture, the picture upright, the container's metadata,
the progress display, and a clear error for a bad input."""
import json
import os
import pty
import re
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "pipelines", "file-to-file.sh")
FPS = 30
FRAME = 1.0 / FPS
SECONDS = 3
TONE = 440
# ffmpeg's sine source beeps at the start of every second, at this multiple
# of its tone: a mark in the sound whose time is known.
BEEP_FACTOR = 4
# Picture and sound are in time when a beep is where it was in the input to
# within half a frame: an AAC encoder's priming left unmarked (1024
# samples, 21 ms at 48 kHz) is more than that.
SYNC = FRAME / 2
# Samples a beep is looked for in: 5 ms at 48 kHz.
WINDOW = 240
ANALYSIS_RATE = 48000
METADATA = {"title": "Harbour walk",
            "creation_time": "2023-05-04T10:20:30.000000Z",
            "location": "+48.8577+002.2950/"}
FINAL = re.compile(r"^(\d+) frames in \d+\.\d s, \d+\.\d fps: .+$", re.M)
PROGRESS = re.compile(r"\r *(\d+\.\d)%  (\d+) frames  \d+\.\d fps  "
                      r"\d+:\d\d left")


def ffmpeg(*args):
    return subprocess.run(["ffmpeg", "-nostdin", "-v", "error", "-y"]
                          + list(args), capture_output=True, check=True)


def make_clip(path, audio, rotate=None, metadata=None, pixels="yuv420p"):
    """SECONDS of 320x240 at FPS: ffmpeg's test picture (numbers, a
    gradient, edges to track) under a moving crop, the shake; with the
    beeping tone as audio (an ffmpeg encoder's name) or none."""
    shaken = ("testsrc=size=352x272:rate=%d,"
              "crop=320:240:'16+12*sin(n*1.3)':'16+10*cos(n*1.7)'" % FPS)
    args = ["-f", "lavfi", "-i", shaken]
    if audio:
        args += ["-f", "lavfi", "-i", "sine=frequency=%d:beep_factor=%d:"
                 "sample_rate=48000" % (TONE, BEEP_FACTOR)]
    args += ["-t", str(SECONDS), "-c:v", "libx264", "-pix_fmt", pixels]
    args += ["-c:a", audio] if audio else []
    for key, value in (metadata or {}).items():
        args += ["-metadata", "%s=%s" % (key, value)]
    if rotate is None:
        ffmpeg(*args + [path])
        return
    # ffmpeg 5.1 writes a display matrix from the "rotate" tag only when it
    # copies the stream: encode, then copy with the tag.
    plain = path + ".plain.mp4"
    ffmpeg(*args + [plain])
    ffmpeg("-i", plain, "-map", "0", "-map_metadata", "0", "-c", "copy",
           "-metadata:s:v:0", "rotate=%d" % rotate, path)
    os.remove(plain)


def probe(path):
    out = subprocess.run(
        ["ffprobe", "-v", "error", "-count_packets", "-show_streams",
         "-show_format", "-of", "json", path],
        capture_output=True, text=True, check=True).stdout
    info = json.loads(out)
    streams = {}
    for s in info["streams"]:
        streams.setdefault(s["codec_type"], s)
    return streams, info["format"].get("tags", {})


def rotation(stream):
    """The display matrix's turn in degrees counterclockwise (ffprobe's
    sense), 0 to 359; 0 without one."""
    for side in stream.get("side_data_list", []):
        if "rotation" in side:
            return int(side["rotation"]) % 360
    return 0


def displayed_size(stream):
    size = (stream["width"], stream["height"])
    return size[::-1] if rotation(stream) in (90, 270) else size


def coarse_picture(path, frame):
    """Frame number `frame` as players show it (ffmpeg applies the rotation
    tag), in 8x8 gray blocks."""
    raw = ffmpeg("-i", path, "-vf", "select=eq(n\\,%d),scale=8:8:flags=area,"
                 "format=gray" % frame, "-frames:v", "1", "-f", "rawvideo",
                 "-").stdout
    return np.frombuffer(raw, np.uint8).reshape(8, 8).astype(float)


def correlation(a, b):
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


def beeps(path):
    """Seconds from the start of the picture to each beep's onset."""
    streams, _ = probe(path)
    raw = ffmpeg("-i", path, "-map", "0:a:0", "-ac", "1", "-ar",
                 str(ANALYSIS_RATE), "-f", "s16le", "-").stdout
    x = np.frombuffer(raw, np.int16).astype(float)
    n = len(x) // WINDOW
    t = np.arange(WINDOW) / ANALYSIS_RATE
    beep = np.exp(-2j * np.pi * TONE * BEEP_FACTOR * t)
    energy = np.abs((x[:n * WINDOW].reshape(n, WINDOW) * beep).sum(axis=1))
    loud = energy > 0.5 * energy.max()
    onsets = np.flatnonzero(loud[1:] & ~loud[:-1]) + 1
    offset = float(streams["audio"]["start_time"]) - \
        float(streams["video"]["start_time"])
    return [i * WINDOW / ANALYSIS_RATE + offset for i in onsets]


def audio_packets(path):
    """(seconds from the picture's start, checksum) of each audio packet,
    as stored (not decoded)."""
    streams, _ = probe(path)
    lines = ffmpeg("-i", path, "-map", "0:a:0", "-c", "copy", "-f",
                   "framemd5", "-").stdout.decode().splitlines()
    base = next(line for line in lines if line.startswith("#tb 0:"))
    num, den = map(int, base.split(":")[1].strip().split("/"))
    start = float(streams["video"]["start_time"])
    packets = []
    for line in lines:
        if line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        packets.append((int(fields[2]) * num / den - start, fields[5]))
    return packets


def run_on_terminal(args):
    """Runs the script with stderr on a pseudo-terminal, as a user would."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(["bash", SCRIPT] + args, stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the last writer closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(), b"".join(chunks).decode(errors="replace")


def run_in_log(args):
    run = subprocess.run(["bash", SCRIPT] + args, stdin=subprocess.DEVNULL,
                         capture_output=True, text=True)
    return run.returncode, run.stderr


def check_frames_and_sync(clip, out):
    """Every frame out, the sound there, as long as the picture and in
    time with it: the checks every clip with sound passes."""
    (si, _), (so, _) = probe(clip), probe(out)
    assert so["video"]["nb_read_packets"] == si["video"]["nb_read_packets"], \
        "%s frames in, %s out" % (si["video"]["nb_read_packets"],
                                  so["video"]["nb_read_packets"])
    assert "audio" in so, "no sound in the output"
    assert so["audio"]["codec_name"] == "aac", so["audio"]["codec_name"]
    video, audio = so["video"], so["audio"]
    start = abs(float(audio["start_time"]) - float(video["start_time"]))
    assert start <= FRAME, "sound starts %.3f s off the picture" % start
    length = abs(float(audio["duration"]) - float(video["duration"]))
    assert length <= FRAME, "sound %s s, picture %s s" % (
        audio["duration"], video["duration"])
    # The beeps after the first, at 0 s, where the sound starts loud.
    expected = [t for t in beeps(clip) if t > 0.5]
    found = [t for t in beeps(out) if t > 0.5]
    assert len(expected) == SECONDS - 1 and len(found) == len(expected), \
        (expected, found)
    for a, b in zip(expected, found):
        assert abs(a - b) <= SYNC, "a beep at %.3f s is at %.3f s" % (a, b)


def check_phone_clip(folder):
    """AAC sound (copied), a rotation tag, metadata; on a terminal."""
    clip = os.path.join(folder, "portrait.mp4")
    out = os.path.join(folder, "portrait-stable.mp4")
    # To be turned 90 degrees clockwise, as a phone held upright stores it
    # (ffmpeg's tag and ffprobe's matrix count the other way).
    make_clip(clip, "aac", rotate=270, metadata=METADATA)
    streams, _ = probe(clip)
    assert rotation(streams["video"]) == 270, "the clip has no rotation tag"
    status, text = run_on_terminal([clip, out, "window=9"])
    sys.stderr.write(text)
    assert status == 0, "exit status %d" % status
    check_frames_and_sync(clip, out)
    # Copied: each packet of the output's sound is one of the input's, at
    # the same time.
    source = {digest: at for at, digest in audio_packets(clip)}
    for at, digest in audio_packets(out):
        assert digest in source, "a sound packet at %.3f s was re-encoded" % at
        assert abs(source[digest] - at) < 1e-3, (source[digest], at)
    assert "sound: copied" in text, text
    check_upright(clip, out)
    _, tags = probe(out)
    for key, value in METADATA.items():
        assert tags.get(key) == value, "%s: %r, not %r" % (
            key, tags.get(key), value)
    check_terminal_progress(text, int(streams["video"]["nb_read_packets"]))


def check_upright(clip, out):
    """Shown the way the input is shown: the same size and, at a frame in
    the middle, the same picture (stabilization moves it by a few pixels)
    rather than a turned one."""
    si, _ = probe(clip)
    so, _ = probe(out)
    assert displayed_size(so["video"]) == displayed_size(si["video"]), (
        displayed_size(so["video"]), displayed_size(si["video"]))
    middle = SECONDS * FPS // 2
    shown, written = coarse_picture(clip, middle), coarse_picture(out, middle)
    upright = correlation(shown, written)
    turned = max(correlation(np.rot90(shown, k), written) for k in (1, 2, 3))
    assert upright > 0.5 and upright > turned, \
        "upright %.2f, turned %.2f" % (upright, turned)


def check_terminal_progress(text, frames):
    shares = [float(m.group(1)) for m in PROGRESS.finditer(text)]
    assert shares, "no progress line: %r" % text
    assert shares == sorted(shares) and shares[-1] == 100.0, shares
    final = FINAL.search(text.replace("\r\n", "\n"))
    assert final and int(final.group(1)) == frames, "no final line: %r" % text


def check_reencoded(folder):
    """Opus sound, which GStreamer 1.22 writes into MP4 with a header other
    players misread: re-encoded to AAC, still in time; progress as lines in
    a log."""
    clip = os.path.join(folder, "call.mkv")
    out = os.path.join(folder, "call-stable.mp4")
    make_clip(clip, "libopus")
    status, text = run_in_log([clip, out])
    sys.stderr.write(text)
    assert status == 0, "exit status %d" % status
    check_frames_and_sync(clip, out)
    assert "sound: re-encoded" in text, text
    check_log_progress(text, probe(clip)[0]["video"]["nb_read_packets"])


def check_log_progress(text, frames):
    # Lines, each whole: nothing redrawn, no terminal codes in a log.
    assert "\r" not in text and "\033" not in text, repr(text)
    final = FINAL.search(text)
    assert final and int(final.group(1)) == int(frames), text


def check_silent(folder):
    """No sound; and 4:2:2 pixels, as some cameras record, which videoflip
    does not take."""
    clip = os.path.join(folder, "silent.mp4")
    out = os.path.join(folder, "silent-stable.mp4")
    make_clip(clip, None, pixels="yuv422p")
    status, text = run_in_log([clip, out])
    sys.stderr.write(text)
    assert status == 0, "exit status %d" % status
    streams, _ = probe(out)
    assert "audio" not in streams, "sound from nowhere"
    assert streams["video"]["nb_read_packets"] == \
        probe(clip)[0]["video"]["nb_read_packets"]


def check_errors(folder):
    """One line saying what is wrong, a failure status, no traceback, and
    nothing left behind."""
    text_file = os.path.join(folder, "notes.mp4")
    with open(text_file, "w") as f:
        f.write("not a video\n")
    sound_only = os.path.join(folder, "sound.m4a")
    ffmpeg("-f", "lavfi", "-i", "sine=frequency=%d" % TONE, "-t", "1",
           "-c:a", "aac", sound_only)
    clip = os.path.join(folder, "silent.mp4")  # made by check_silent
    cases = [
        ([os.path.join(folder, "missing.mp4")], "no such file"),
        ([folder], "cannot read"),
        ([text_file], "not a video file"),
        ([sound_only], "no video stream"),
        ([clip, "nosuch=1"], "no property 'nosuch'"),
        ([clip, "k=abc"], "k takes a number"),
        ([clip, "k=-5"], "from 0.01 to 1000"),
        ([clip, "border=sideways"], "border is one of"),
    ]
    before = set(os.listdir(folder))
    for args, says in cases:
        out = os.path.join(folder, "never.mp4")
        status, text = run_in_log([args[0], out] + args[1:])
        assert status == 1, "%s: exit status %d" % (args, status)
        assert "Traceback" not in text, text
        lines = text.strip().splitlines()
        assert lines and lines[-1].startswith("file-to-file: ") and \
            says in lines[-1], "%s: %r" % (args, text)
        assert set(os.listdir(folder)) == before, "%s left %s" % (
            args, set(os.listdir(folder)) - before)
        print("%s -> %s" % (" ".join(os.path.basename(a) for a in args),
                            lines[-1]))


def main():
    with tempfile.TemporaryDirectory() as folder:
        check_phone_clip(folder)
        check_reencoded(folder)
        check_silent(folder)
        check_errors(folder)
    print("file-to-file: copied and re-encoded sound in time, upright, "
          "metadata, progress, errors")


if __name__ == "__main__":
    main()
