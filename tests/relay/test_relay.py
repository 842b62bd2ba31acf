"""stableflow-relay with real parts, on loopback: test cameras (an RTSP
server serving shaky H.264 and AAC, tests/relay/camera.py) -> the relay ->
real clients (ffmpeg, and GStreamer's rtspsrc).

Checks that frames arrive and are steadier than the camera's (the test's
own phase correlation, not stableflow's figures), that sound stays within
a frame of the picture, the latency the relay adds (measured, and as it
reports it), that a client keeps getting frames after its camera is killed
and comes back, or stops sending for a while as in a network cut
(without reconnecting), that four cameras go through at once, that a bad URL, a camera that never answers and a stream a camera
refuses each get a clear log line and leave the others alone, that a bad
config stops the relay with a line that says where, and a clean stop.

Usage: test_relay.py RELAY   (the build tree's stableflow-relay)
Every wait is bounded; the whole run takes about a minute.
"""
import os
import re
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import cv2

import gi

gi.require_version("Gst", "1.0")
from gi.repository import Gst  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
CAMERA = os.path.join(HERE, "camera.py")
WIDTH, HEIGHT, FPS = 320, 240, 30
FRAME = 1.0 / FPS
# stableflow's live look-ahead: 7 frames at 30 fps.
LOOKAHEAD = 7 * FRAME
# What a loaded machine may add to the relay's latency (see
# check_added_latency).
SLACK = 2.0
# Where the camera's marker square is in a 320x240 picture the relay serves
# (the scene's square, through the camera's and stableflow's zooms), well
# inside it: the test reads its brightness there.  It scales with the width.
MARKER_BOX = (16, 108, 24, 24)      # x, y, width, height


def log(text, *args):
    print(("test_relay: " + text) % args, flush=True)


# ---- processes ----

class LineReader:
    """The lines a child process writes, collected by a thread, so that
    the test can wait for one with a bound."""

    def __init__(self, stream, echo):
        self.lines, self.cond = [], threading.Condition()
        self.echo = echo
        threading.Thread(target=self._read, args=(stream,),
                         daemon=True).start()

    def _read(self, stream):
        for line in iter(stream.readline, ""):
            if self.echo:
                sys.stdout.write(self.echo + line)
            with self.cond:
                self.lines.append(line.rstrip("\n"))
                self.cond.notify_all()

    def wait_for(self, pattern, seconds, start=0):
        """The first match of `pattern` in the lines from `start` on, within
        `seconds`; None if none came."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + seconds
        with self.cond:
            while True:
                for line in self.lines[start:]:
                    m = regex.search(line)
                    if m:
                        return m
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(left)

    def count(self):
        with self.cond:
            return len(self.lines)


class Camera:
    """A test camera process serving `paths`; killed, as a camera losing
    power, and started again on the same port."""

    def __init__(self, paths, size="320x240", recorded=None):
        self.paths, self.size, self.port, self.proc = paths, size, 0, None
        self.options = ["--recorded", recorded] if recorded else []

    def start(self):
        self.proc = subprocess.Popen(
            [sys.executable, CAMERA, "--size", self.size] + self.options +
            [str(self.port)] + self.paths,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], 20)
        line = self.proc.stdout.readline() if ready else ""
        assert line.strip().isdigit(), "the camera did not start"
        self.port = int(line)

    def url(self, path):
        return "rtsp://127.0.0.1:%d/%s" % (self.port, path)

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
        if self.proc:
            self.proc.wait(10)


class Relay:
    def __init__(self, relay, cameras, echo=True, options=()):
        self.proc = subprocess.Popen(
            [relay, "--port", "0"] + list(options) + cameras,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True)
        self.log = LineReader(self.proc.stderr, "  relay| " if echo else None)
        m = self.log.wait_for(r"serving on \S+ port (\d+)", 20)
        assert m, "the relay did not start serving in 20 s"
        self.port = int(m.group(1))

    def url(self, name):
        return "rtsp://127.0.0.1:%d/%s" % (self.port, name)

    def stop(self):
        """SIGTERM: it must stop cleanly and soon."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return None


def closed_port():
    """A port nothing listens on: one the system just gave and took back."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---- measuring pictures ----

def ffmpeg_frames(url, count, seconds=40):
    """`count` gray frames read from `url` by ffmpeg over TCP."""
    run = subprocess.run(
        ["ffmpeg", "-nostdin", "-v", "error", "-rtsp_transport", "tcp",
         "-i", url, "-an", "-frames:v", str(count), "-f", "rawvideo",
         "-pix_fmt", "gray", "-"], capture_output=True, timeout=seconds)
    size = WIDTH * HEIGHT
    got = len(run.stdout) // size
    assert got == count, "ffmpeg got %d of %d frames from %s: %s" % (
        got, count, url, run.stderr.decode(errors="replace")[-300:])
    return np.frombuffer(run.stdout, np.uint8).reshape(count, HEIGHT, WIDTH)


def rms_shift(frames):
    """RMS frame-to-frame shift by phase correlation on the central half
    (away from borders, the marker and the zooms' edges)."""
    h, w = frames.shape[1:]
    centre = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    shifts = []
    for a, b in zip(frames[:-1], frames[1:]):
        (dx, dy), _ = cv2.phaseCorrelate(a[centre].astype(np.float64),
                                         b[centre].astype(np.float64))
        shifts.append(dx * dx + dy * dy)
    return float(np.sqrt(np.mean(shifts)))


# ---- a GStreamer client ----

class Client:
    """rtspsrc over TCP, the picture's marker brightness and the sound
    kept with their timestamps (the client's running time, with rtpbin's
    lip-sync from the server's RTCP reports).  With decode=False it only
    counts the pictures (no marker, no sound), at next to no CPU."""

    def __init__(self, url, decode=True):
        self.decode = decode
        self.lock = threading.Lock()
        self.frames, self.audio, self.errors = [], [], []
        self.pipeline = Gst.Pipeline.new("client")
        src = Gst.ElementFactory.make("rtspsrc")
        src.set_property("location", url)
        src.set_property("latency", 300)
        # Timestamps from RTP's, lined up by the server's RTCP reports, as
        # a recorder keeps them: what the relay wrote, not when packets
        # happened to arrive at a busy client.
        Gst.util_set_object_arg(src, "buffer-mode", "none")
        Gst.util_set_object_arg(src, "protocols", "tcp")
        src.connect("pad-added", self._on_pad)
        self.pipeline.add(src)
        bus = self.pipeline.get_bus()
        bus.set_sync_handler(self._on_message)

    def _on_message(self, bus, msg):
        if msg.type == Gst.MessageType.ERROR:
            with self.lock:
                self.errors.append(msg.parse_error()[0].message)
        return Gst.BusSyncReply.DROP

    def _on_pad(self, src, pad):
        media = pad.query_caps(None).get_structure(0).get_string("media")
        if not self.decode:
            if media != "video":
                return
            tail = ("rtph264depay ! video/x-h264,alignment=au ! appsink "
                    "name=sink emit-signals=true sync=false")
            on_sample = self._on_picture
        elif media == "video":
            tail = ("rtph264depay ! avdec_h264 ! videoconvert "
                    "! video/x-raw,format=GRAY8 ! appsink name=sink "
                    "emit-signals=true sync=false")
            on_sample = self._on_frame
        else:
            tail = ("rtpmp4gdepay ! avdec_aac ! audioconvert "
                    "! audio/x-raw,format=F32LE,"
                    "channels=1,layout=interleaved ! appsink name=sink "
                    "emit-signals=true sync=false")
            on_sample = self._on_sound
        chain = Gst.parse_bin_from_description(tail, True)
        chain.get_by_name("sink").connect("new-sample", on_sample)
        self.pipeline.add(chain)
        chain.sync_state_with_parent()
        pad.link(chain.get_static_pad("sink"))

    @staticmethod
    def _running_time(sample):
        buf = sample.get_buffer()
        t = sample.get_segment().to_running_time(Gst.Format.TIME, buf.pts)
        return t / Gst.SECOND

    def _on_frame(self, sink):
        sample = sink.emit("pull-sample")
        buf = sample.get_buffer()
        s = sample.get_caps().get_structure(0)
        w, h = s.get_int("width")[1], s.get_int("height")[1]
        ok, info = buf.map(Gst.MapFlags.READ)
        # GRAY8 rows are padded to 4 bytes.
        stride = (w + 3) // 4 * 4
        pixels = np.frombuffer(info.data, np.uint8)[:stride * h]
        x, y, bw, bh = (v * w // 320 for v in MARKER_BOX)
        level = pixels.reshape(h, stride)[y:y + bh, x:x + bw].mean()
        buf.unmap(info)
        with self.lock:
            self.frames.append((self._running_time(sample), time.monotonic(),
                                float(level)))
        return Gst.FlowReturn.OK

    def _on_picture(self, sink):
        sample = sink.emit("pull-sample")
        with self.lock:
            self.frames.append((self._running_time(sample), time.monotonic(),
                                float("nan")))
        return Gst.FlowReturn.OK

    def _on_sound(self, sink):
        sample = sink.emit("pull-sample")
        buf = sample.get_buffer()
        rate = sample.get_caps().get_structure(0).get_int("rate")[1]
        ok, info = buf.map(Gst.MapFlags.READ)
        samples = np.frombuffer(info.data, np.float32).copy()
        buf.unmap(info)
        with self.lock:
            self.audio.append((self._running_time(sample), rate, samples))
        return Gst.FlowReturn.OK

    def play(self):
        assert self.pipeline.set_state(Gst.State.PLAYING) != \
            Gst.StateChangeReturn.FAILURE

    def stop(self):
        self.pipeline.set_state(Gst.State.NULL)

    def n_frames(self):
        with self.lock:
            return len(self.frames)

    def wait_frames(self, count, seconds):
        deadline = time.monotonic() + seconds
        while self.n_frames() < count and time.monotonic() < deadline:
            time.sleep(0.05)
        return self.n_frames() >= count

    def marker_turns(self, since, arrivals=False):
        """Times (client clock) at which the marker turned, from `since`;
        with `arrivals`, (when the frame arrived, whether it turned white)
        instead."""
        with self.lock:
            frames = [f for f in self.frames if f[0] >= since]
        turns, state = [], None
        for t, arrival, level in frames:
            now = level > 128
            if state is not None and now != state:
                turns.append((arrival, now) if arrivals else t)
            state = now
        return turns

    def tick_onsets(self, since):
        """Times at which a tick starts: loud after a quiet half second."""
        with self.lock:
            audio = [a for a in self.audio if a[0] >= since]
        onsets, last_loud = [], -1.0
        for start, rate, samples in audio:
            for i in np.flatnonzero(np.abs(samples) > 0.2):
                t = start + i / rate
                if t - last_loud > 0.5:
                    onsets.append(t)
                last_loud = t
        return onsets


def av_offsets(client, since):
    """For each turn of the marker, how far after the nearest tick it
    showed (seconds; negative: before)."""
    ticks = np.array(client.tick_onsets(since))
    offsets = []
    for t in client.marker_turns(since):
        if len(ticks):
            nearest = ticks[np.argmin(np.abs(ticks - t))]
            if abs(nearest - t) < 0.5:
                offsets.append(t - nearest)
    return offsets


def added_latency(direct, relayed):
    """How much later each turn of the marker reached the client through
    the relay than the client of the camera itself (seconds), matched by
    the way it turned (the square turns white every other second)."""
    seen = direct.marker_turns(0, arrivals=True)
    added = []
    for arrival, white in relayed.marker_turns(0, arrivals=True):
        earlier = [arrival - a for a, w in seen
                   if w == white and 0 <= arrival - a < 1.5]
        if earlier:
            added.append(min(earlier))
    return added


# ---- the checks ----

def check_stabilized(camera, relay):
    """The same stream read from the camera and through the relay, at
    once: the relay's is steadier."""
    results = {}

    def read(key, url):
        results[key] = ffmpeg_frames(url, 150)
    threads = [threading.Thread(target=read, args=(k, u)) for k, u in
               (("camera", camera.url("cam")), ("relay", relay.url("cam")))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert set(results) == {"camera", "relay"}, "a reader did not finish"
    # The first half second: a client joins between key frames.
    before = rms_shift(results["camera"][15:])
    after = rms_shift(results["relay"][15:])
    log("frame-to-frame shift: camera %.2f px, relay %.2f px (ffmpeg, "
        "phase correlation)", before, after)
    assert before > 1.0, "the camera is not shaky: %.2f px" % before
    assert after < 0.4 * before, "the relay left %.2f px of %.2f" % (
        after, before)


def check_sound_with_picture(client, since, what, seconds=25):
    """Picture and sound within a frame at the client: the last four turns
    of the marker each within a frame of its tick.  Until both ends have
    had the RTCP reports that line the streams up (the camera's at the
    relay, the relay's at the client: a few seconds), a receiver can only
    go by when packets arrive, so this waits up to `seconds` for it."""
    deadline = time.monotonic() + seconds
    while True:
        offsets = av_offsets(client, since)
        settled = len(offsets) >= 4 and \
            max(abs(o) for o in offsets[-4:]) <= FRAME
        if settled or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    log("%s: marker turns after ticks by %s ms", what,
        " ".join("%+.0f" % (1000 * o) for o in offsets))
    assert settled, "%s: picture and sound not within a frame (%.0f ms) " \
        "in %d s" % (what, 1000 * FRAME, seconds)


def check_added_latency(direct, relayed):
    """The picture through the relay is late by what the relay holds:
    stableflow's look-ahead (7 frames, 233 ms), plus decoding and encoding.
    (Its jitter buffer holds only packets that come out of order: the
    relay does not wait on the clock.)"""
    added = added_latency(direct, relayed)
    log("latency added by the relay: %s ms (a marker turn at the camera's "
        "client and at the relay's; the issue's target: at most %.0f ms)",
        " ".join("%.0f" % (1000 * a) for a in added),
        1000 * (LOOKAHEAD + 0.1))
    assert len(added) >= 3, "only %d marker turns matched" % len(added)
    median = sorted(added)[len(added) // 2]
    # Below the look-ahead, frames would not have been held.  The upper
    # bound only catches a relay that waits for something (a clock, a
    # jitter buffer): the target is logged, not asserted, as the
    # figure depends on the machine's load (medians of 273-282 ms at load
    # averages of 3-13 on the shared 2-core machine; 0.8-1.4 s at 14-16
    # with four cameras in the relay, which is why this part has one).
    assert LOOKAHEAD <= median <= LOOKAHEAD + SLACK, \
        "the relay adds %.0f ms" % (1000 * median)


def check_reported_latency(relay):
    """The relay tells how late its pictures leave it: about the
    look-ahead (its next report, a median of its last seconds)."""
    m = relay.log.wait_for(r"camera 'cam': \d+ frames; a picture leaves the "
                           r"relay (\d+) ms after it came in \(its sound: "
                           r"(-?\d+) ms\)", 10, relay.log.count())
    assert m, "the relay did not report its latency"
    picture = int(m.group(1)) / 1000
    log("the relay reports: picture %d ms, sound %s ms", int(m.group(1)),
        m.group(2))
    # Generous, as check_added_latency's.
    assert LOOKAHEAD <= picture <= LOOKAHEAD + SLACK, \
        "the relay reports %d ms" % int(m.group(1))


def check_camera_restart(camera, relay, client):
    """The camera is killed and comes back on its port; the client, still
    in its session, gets frames again within 5 s of the return (the
    issue's target)."""
    mark = relay.log.count()
    camera.kill()
    log("camera killed")
    time.sleep(3)
    camera.start()
    back = time.monotonic()
    log("camera back")
    assert relay.log.wait_for(r"camera 'cam': lost", 10, mark), \
        "the relay did not say it lost the camera"
    deadline = back + 15
    while time.monotonic() < deadline:
        with client.lock:
            after = [f for f in client.frames if f[1] > back]
        if len(after) >= 30:
            break
        time.sleep(0.05)
    assert len(after) >= 30, "the client got %d frames in 15 s after the " \
        "camera came back" % len(after)
    waited = after[0][1] - back
    log("client: frames again %.1f s after the camera came back", waited)
    assert waited <= 5.0, "frames again only %.1f s after the camera came " \
        "back" % waited
    assert not client.errors, client.errors
    return after[0][0]


def check_camera_stall(camera, relay, client):
    """A network cut: the camera stops sending without closing anything
    (its process stopped).  The relay notices the silence, says so, and
    once the camera goes on the client gets frames again, still in its
    session."""
    mark = relay.log.count()
    camera.proc.send_signal(signal.SIGSTOP)
    log("camera stopped")
    try:
        assert relay.log.wait_for(r"camera 'cam': lost: no picture for", 15,
                                  mark), "the relay did not notice the silence"
    finally:
        camera.proc.send_signal(signal.SIGCONT)
    back = time.monotonic()
    log("camera goes on")
    got = wait_frames_after(client, back, 30, 20)
    assert len(got) >= 30, "the client got %d frames in 20 s after the " \
        "camera went on" % len(got)
    waited = got[0][1] - back
    log("client: frames again %.1f s after the camera went on", waited)
    # More than the 5 s of a restart: an attempt made during the cut may
    # first wait out rtspsrc's 5 s TCP timeout.
    assert waited <= 10.0, "frames again only %.1f s after the camera " \
        "went on" % waited
    assert not client.errors, client.errors


def wait_frames_after(client, since, count, seconds):
    """The frames that arrived at the client after `since` (monotonic),
    once there are `count` of them or `seconds` have passed."""
    deadline = time.monotonic() + seconds
    while True:
        with client.lock:
            after = [f for f in client.frames if f[1] > since]
        if len(after) >= count or time.monotonic() > deadline:
            return after
        time.sleep(0.05)


def check_bad_configs(relay_program, folder):
    """A config the relay cannot follow stops it at once, status 2, with
    one line that says where."""
    path = os.path.join(folder, "cameras.conf")
    cases = [
        ("gate rtsp://127.0.0.1:1/a\nyard rtsp://127.0.0.1:1/b nosuch=1\n",
         r"cameras.conf:2: camera 'yard': stableflow has no property "
         r"'nosuch'"),
        ("gate rtsp://127.0.0.1:1/a lookahead=20\n",
         r"cameras.conf:1: camera 'gate': lookahead=20: out of range"),
        ("gate rtsp://127.0.0.1:1/a tripod=maybe\n",
         r"cameras.conf:1: camera 'gate': tripod=maybe: could not set"),
        ("gate http://127.0.0.1/a\n", r"no camera left to relay"),
    ]
    for text, expected in cases:
        with open(path, "w") as f:
            f.write(text)
        run = subprocess.run([relay_program, "--port", "0", "--config",
                              path], capture_output=True, text=True,
                             timeout=30)
        assert run.returncode == 2 and re.search(expected, run.stderr), \
            "config %r: status %d, %r" % (text, run.returncode, run.stderr)
    log("bad configs: refused with a line each")


def check_one_camera(relay_program, cam, others):
    """One camera through the relay, beside three it cannot use."""
    gone_url = "rtsp://127.0.0.1:%d/x" % closed_port()
    cameras = ["cam=" + cam.url("cam"), "gone=" + gone_url,
               "bad=http://127.0.0.1/not-rtsp",
               "refused=" + others.url("no-such-path")]
    relay = Relay(relay_program, cameras, options=["--report-seconds", "5"])
    client = direct = None
    try:
        assert relay.log.wait_for(r"camera 'bad': cannot read .*not an RTSP "
                                  r"URL", 5), "no clear line for a bad URL"
        assert relay.log.wait_for(r"camera 'cam': streaming 320x240", 30), \
            "the relay did not get the camera's picture in 30 s"
        assert relay.log.wait_for(r"camera 'gone': cannot stream from", 10), \
            "no clear line for a camera that does not answer"
        assert relay.log.wait_for(r"camera 'refused': cannot stream from "
                                  r".*Not Found \(404\)", 10), \
            "no clear line for a stream the camera refuses"
        # Let the camera's stream settle (the relay measures its bitrate
        # for 5 s) before a second client joins it: the RTSP server of
        # Debian 12 (1.22.0) was seen to abort on an assertion
        # (gst_rtsp_media_get_rates, fixed upstream in 1.22.12) when a
        # client joined a shared stream in its first seconds.
        assert relay.log.wait_for(r"camera 'cam': the camera sends", 20), \
            "the relay did not measure the camera's bitrate in 20 s"

        check_stabilized(cam, relay)

        client = Client(relay.url("cam"))
        direct = Client(cam.url("cam"))
        client.play()
        direct.play()
        assert client.wait_frames(1, 20), "rtspsrc got no frame in 20 s"
        start = client.frames[0][0]
        assert client.wait_frames(8 * FPS, 20), "rtspsrc: %d frames in " \
            "20 s" % client.n_frames()
        check_sound_with_picture(client, start, "through the relay")
        check_added_latency(direct, client)
        direct.stop()
        direct = None
        check_reported_latency(relay)

        resumed = check_camera_restart(cam, relay, client)
        check_sound_with_picture(client, resumed,
                                 "after the camera's restart")
        check_camera_stall(cam, relay, client)
        client.stop()
        client = None
        check_clean_stop(relay)
        relay = None
    finally:
        for c in (client, direct):
            if c:
                c.stop()
        if relay:
            relay.stop()


def check_clean_stop(relay):
    assert relay.proc.poll() is None, "the relay died"
    code = relay.stop()
    assert code == 0, "the relay exited with %s on SIGTERM" % code


def check_four_cameras(relay_program, cam, others):
    """Every camera served at once, read by four clients at once."""
    names = ["cam"] + others.paths
    relay = Relay(relay_program, ["cam=" + cam.url("cam")] +
                  ["%s=%s" % (p, others.url(p)) for p in others.paths])
    try:
        for name in names:
            assert relay.log.wait_for(r"camera '%s': streaming" % name, 30), \
                "no picture from %s in 30 s" % name
        results = {}

        def read(name):
            try:
                results[name] = ffmpeg_frames(relay.url(name), 60)
            except AssertionError as e:
                results[name] = e
        threads = [threading.Thread(target=read, args=(n,)) for n in names]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        failed = {n: r for n, r in results.items()
                  if isinstance(r, Exception)}
        assert len(results) == len(names) and not failed, failed
        log("four cameras: 60 frames from each of %s", ", ".join(names))
        check_clean_stop(relay)
        relay = None
    finally:
        if relay:
            relay.stop()


def main():
    relay_program = sys.argv[1]
    Gst.init(None)
    with tempfile.TemporaryDirectory() as folder:
        check_bad_configs(relay_program, folder)
    # "others" serves three more cameras (its streams start when the
    # relay of the four asks for them) and refuses a path it does not have.
    cam, others = Camera(["cam"]), Camera(["c2", "c3", "c4"])
    try:
        cam.start()
        others.start()
        check_one_camera(relay_program, cam, others)
        check_four_cameras(relay_program, cam, others)
        log("passed")
    finally:
        cam.kill()
        others.kill()


if __name__ == "__main__":
    main()
