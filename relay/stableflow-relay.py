#!/usr/bin/python3
"""stableflow-relay: RTSP in, stabilized RTSP out.

Each camera is read over RTSP, its picture decoded, stabilized by stableflow
(the live defaults: a quarter of a second ahead), encoded to H.264 and served
at rtsp://HOST:PORT/NAME; its sound, if any, goes through as it came (no
re-encoding), with its timestamps, so that it stays in step with the
picture.

Usage:
  stableflow-relay [--port PORT] [--address ADDR] [--config FILE]
                   [NAME=URL ...]

A config file has one camera a line: a name, the camera's URL, then
key=value settings: bitrate (kbit/s of the H.264 served; by default it
follows the camera's), latency (ms the RTSP jitter buffer waits, 200),
transport (tcp, udp or auto), and any stableflow property (lookahead=0.5,
tripod=true...).  '#' starts a comment.

Each camera has a pipeline of its own (the ingest), which runs whether or
not anyone watches: a camera that goes away is reconnected with a growing
delay (up to --retry-max seconds) and a client of the relay sees its picture
again without reconnecting; a camera that is down does not hold up the
others.  Clients of one camera share one served stream (a shared media),
fed from the ingest through appsrc.
"""
import argparse
import logging
import os
import re
import signal
import sys
import threading
import time

# Where the stableflow plugin is: the build tree for the copy meson makes
# there, the install's plugin directory for the installed one (meson fills
# this in; left as is, GStreamer's own search applies).
PLUGIN_DIR = "@PLUGIN_DIR@"
if not PLUGIN_DIR.startswith("@") and "GST_PLUGIN_PATH_1_0" not in os.environ:
    os.environ["GST_PLUGIN_PATH"] = os.pathsep.join(
        p for p in (PLUGIN_DIR, os.environ.get("GST_PLUGIN_PATH")) if p)

import gi  # noqa: E402

gi.require_version("Gst", "1.0")
gi.require_version("GstVideo", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer, GstVideo  # noqa: E402

log = logging.getLogger("stableflow-relay")

DEFAULT_PORT = 8554
NAME = re.compile(r"^[A-Za-z0-9_.-]+$")
URL_SCHEMES = ("rtsp://", "rtsps://", "rtspt://", "rtsph://")
# Settings of a camera line that are the relay's, not stableflow's.
RELAY_KEYS = ("bitrate", "latency", "transport")
TRANSPORTS = {"tcp": "tcp", "udp": "udp", "auto": "udp+udp-mcast+tcp"}
# A camera's H.264 stream: a key frame at least every 2 s at 30 fps, so that
# a client joining a shared stream waits no longer for a picture.
KEY_INTERVAL_FRAMES = 60
# The bitrate served until the camera's own is known, kbit/s per pixel of a
# 30 fps frame (about 2.8 Mbit/s at 720p30).
START_BITS_PER_PIXEL = 0.1
# Seconds of the camera's stream its bitrate is measured over.
BITRATE_WINDOW = 5.0
# Sound the relay passes through, and the payloader for each.
AUDIO_PAYLOADERS = {
    "audio/mpeg": "aacparse ! rtpmp4gpay",
    "audio/x-alaw": "rtppcmapay",
    "audio/x-mulaw": "rtppcmupay",
    "audio/x-opus": "opusparse ! rtpopuspay",
    "audio/G722": "rtpg722pay",
}


class ConfigError(Exception):
    pass


class CameraConfig:
    def __init__(self, name, url, settings=None, where="command line"):
        self.name, self.url, self.where = name, url, where
        self.bitrate = None          # kbit/s; None follows the camera
        self.latency = 200           # ms
        self.transport = "auto"
        self.stableflow = {}
        for key, value in (settings or {}).items():
            self._set(key, value)

    def _set(self, key, value):
        try:
            if key == "bitrate":
                self.bitrate = int(value)
                if self.bitrate <= 0:
                    raise ValueError
            elif key == "latency":
                self.latency = int(value)
                if self.latency < 0:
                    raise ValueError
            elif key == "transport":
                if value not in TRANSPORTS:
                    raise ValueError
                self.transport = value
            else:
                self.stableflow[key] = value
        except ValueError:
            raise ConfigError("%s: camera %r: bad %s=%r" %
                              (self.where, self.name, key, value))


def parse_config_line(line, where):
    """A CameraConfig from "name url key=value ...", None for a blank or
    comment line."""
    words = line.split("#", 1)[0].split()
    if not words:
        return None
    if len(words) < 2:
        raise ConfigError("%s: expected 'name url [key=value ...]'" % where)
    settings = {}
    for word in words[2:]:
        key, sep, value = word.partition("=")
        if not sep or not key:
            raise ConfigError("%s: %r is not key=value" % (where, word))
        settings[key] = value
    return CameraConfig(words[0], words[1], settings, where)


def read_config(path):
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise ConfigError("cannot read config %s: %s" % (path, e.strerror))
    cameras = []
    for number, line in enumerate(lines, 1):
        camera = parse_config_line(line, "%s:%d" % (path, number))
        if camera:
            cameras.append(camera)
    return cameras


def check_stableflow_settings(camera):
    """Fails on a property stableflow does not have or a value it does not
    take, before anything runs."""
    element = Gst.ElementFactory.make("stableflow", None)
    if element is None:
        raise ConfigError("the stableflow plugin is not installed (or not on "
                          "GST_PLUGIN_PATH)")
    for key, value in camera.stableflow.items():
        where = "%s: camera %r" % (camera.where, camera.name)
        spec = element.find_property(key)
        if spec is None:
            raise ConfigError("%s: stableflow has no property %r (the "
                              "relay's own: %s)" % (where, key,
                                                    ", ".join(RELAY_KEYS)))
        if not in_range(spec, value):
            raise ConfigError("%s: %s=%s: out of range [%s, %s]" % (
                where, key, value, spec.minimum, spec.maximum))
        try:
            # Parsed as gst-launch-1.0 parses it.
            Gst.parse_launchv(["stableflow", "%s=%s" % (key, value)])
        except GLib.Error as e:
            raise ConfigError("%s: %s=%s: %s" % (where, key, value,
                                                 e.message))


def in_range(spec, value):
    """Whether a numeric property takes the value (GObject would refuse it
    with a mere warning); true of other kinds."""
    if not hasattr(spec, "minimum"):
        return True
    try:
        number = float(value)
    except ValueError:
        return True     # an enum's nick, or parse_launch's own syntax
    return spec.minimum <= number <= spec.maximum


def h264_encoder(bitrate_kbps):
    """x264enc tuned for low latency, else OpenH264; None if neither."""
    enc = Gst.ElementFactory.make("x264enc", None)
    if enc is not None:
        enc.set_property("bitrate", bitrate_kbps)
        Gst.util_set_object_arg(enc, "tune", "zerolatency")
        Gst.util_set_object_arg(enc, "speed-preset", "ultrafast")
        enc.set_property("key-int-max", KEY_INTERVAL_FRAMES)
        # One slice a frame: zerolatency's sliced threads cut each frame
        # in slices, and ffmpeg (behind many recorders) was seen to decode
        # all but the last of them wrong over RTSP.  Ultrafast on one
        # thread keeps up with 1080p30.
        enc.set_property("threads", 1)
        return enc
    enc = Gst.ElementFactory.make("openh264enc", None)
    if enc is not None:
        enc.set_property("bitrate", bitrate_kbps * 1000)
        enc.set_property("gop-size", KEY_INTERVAL_FRAMES)
    return enc


def set_encoder_bitrate(enc, kbps):
    factory = enc.get_factory().get_name()
    enc.set_property("bitrate", kbps if factory == "x264enc" else kbps * 1000)


def add_and_link(pipeline, pad, chain):
    """Adds the elements to the pipeline, links them one after the other
    (and `pad` to the first), and starts them."""
    for element in chain:
        pipeline.add(element)
    for a, b in zip(chain, chain[1:]):
        a.link(b)
    for element in reversed(chain):
        element.sync_state_with_parent()
    if pad is not None:
        pad.link(chain[0].get_static_pad("sink"))


# The elements the relay is made of, and where Debian has them.
NEEDED = {
    "rtspsrc": "gstreamer1.0-plugins-good",
    "parsebin": "gstreamer1.0-plugins-base",
    "decodebin": "gstreamer1.0-plugins-base",
    "videoconvert": "gstreamer1.0-plugins-base",
    "appsink": "gstreamer1.0-plugins-base",
    "appsrc": "gstreamer1.0-plugins-base",
    "queue": "libgstreamer1.0-0",
    "h264parse": "gstreamer1.0-plugins-bad",
    "rtph264pay": "gstreamer1.0-plugins-good",
}


def missing_elements():
    """The elements (and their packages) that cannot be made here."""
    missing = ["%s (%s)" % (name, package) for name, package in
               NEEDED.items() if Gst.ElementFactory.find(name) is None]
    if not any(Gst.ElementFactory.find(e) for e in ("x264enc",
                                                     "openh264enc")):
        missing.append("x264enc (gstreamer1.0-plugins-ugly) or openh264enc")
    return missing


def make(factory, **props):
    element = Gst.ElementFactory.make(factory, None)
    if element is None:
        raise RuntimeError("GStreamer element %s is missing" % factory)
    for key, value in props.items():
        element.set_property(key.replace("_", "-"), value)
    return element


class Served:
    """One served stream of a camera (a shared RTSP media) and its
    appsrcs; the camera's ingest pushes into them."""

    def __init__(self, media):
        self.media = media
        bin_ = media.get_element()
        self.video = bin_.get_by_name("video")
        self.audio = bin_.get_by_name("audio")
        self.video_waits_for_key = True

    def playing(self):
        return self.video.get_state(0)[1] == Gst.State.PLAYING

    def base_time(self):
        return self.video.get_base_time()


class Camera:
    """A camera's ingest pipeline: RTSP in, stabilized H.264 and the
    camera's own sound out to appsinks, from which the served stream is
    fed.  Reconnects with back-off when the camera goes away."""

    def __init__(self, config, relay):
        self.config, self.relay = config, relay
        self.name = config.name
        self.lock = threading.Lock()
        self.pipeline = None
        self.served = None
        self.video_caps = None       # what the served stream is made for
        self.audio_caps = None
        self.audio_unsupported = None
        self.state = "idle"
        self.backoff = relay.retry_min
        self.retry_source = None
        self.last_frame_at = 0.0
        self.frames = 0
        self.last_error = None
        self.failures = 0            # attempts since the last one told
        self.encoder = None
        self.bitrate_bytes = 0
        self.bitrate_started = None
        self.delays = {"video": [], "audio": []}

    # ---- ingest ----

    def start(self):
        self.retry_source = None
        pipeline = Gst.Pipeline.new("ingest-" + self.name)
        pipeline.use_clock(Gst.SystemClock.obtain())
        src = make("rtspsrc", location=self.config.url,
                   latency=self.config.latency,
                   tcp_timeout=5 * 1000000)
        Gst.util_set_object_arg(src, "protocols",
                                TRANSPORTS[self.config.transport])
        pipeline.add(src)
        src.connect("pad-added", self._on_source_pad)
        bus = pipeline.get_bus()
        bus.add_signal_watch()
        bus.connect("message", self._on_message)
        self.pipeline = pipeline
        self.state = "connecting"
        self.last_frame_at = time.monotonic()
        self.bitrate_bytes, self.bitrate_started = 0, None
        # Told once; the retries of a camera that is down are told by
        # restart().
        log.log(logging.INFO if self.last_error is None else logging.DEBUG,
                "camera %r: connecting to %s", self.name, self.config.url)
        if pipeline.set_state(Gst.State.PLAYING) == \
                Gst.StateChangeReturn.FAILURE:
            self.restart("could not start its pipeline")
        return False

    # The pad handlers run on streaming threads, each on the pipeline its
    # element is in (self.pipeline may already be the next one).

    def _on_source_pad(self, src, pad):
        caps = pad.get_current_caps() or pad.query_caps(None)
        media = caps.get_structure(0).get_string("media")
        if media not in ("video", "audio"):
            # ONVIF metadata, a back channel: not served.
            log.info("camera %r: not serving its %s stream", self.name, media)
            add_and_link(src.get_parent(), pad, [make("fakesink", sync=False)])
            return
        parse = make("parsebin")
        parse.connect("pad-added", self._on_parsed_pad, media)
        add_and_link(src.get_parent(), pad, [parse])

    def _on_parsed_pad(self, parse, pad, media):
        caps = pad.get_current_caps() or pad.query_caps(None)
        kind = caps.get_structure(0).get_name()
        pipeline = parse.get_parent()
        if media == "video" and kind.startswith("video/"):
            self._add_video_chain(pipeline, pad, caps)
        elif media == "audio" and kind.startswith("audio/"):
            self._add_audio_chain(pipeline, pad, caps)
        else:
            add_and_link(pipeline, pad, [make("fakesink", sync=False)])

    def _add_video_chain(self, pipeline, pad, caps):
        """decode ! videoconvert ! stableflow ! queue ! encode ! appsink."""
        s = caps.get_structure(0)
        ok_w, width = s.get_int("width")
        ok_h, height = s.get_int("height")
        pixels = width * height if ok_w and ok_h else 1280 * 720
        bitrate = self.config.bitrate or max(
            200, int(pixels * 30 * START_BITS_PER_PIXEL / 1000))
        enc = h264_encoder(bitrate)
        if enc is None:
            log.error("camera %r: no H.264 encoder (x264enc from "
                      "gstreamer1.0-plugins-ugly, or openh264enc)", self.name)
            return
        stab = make("stableflow")
        for key, value in self.config.stableflow.items():
            Gst.util_set_object_arg(stab, key, value)
        sink = make("appsink", emit_signals=True, sync=False, max_buffers=60,
                    drop=False)
        sink.connect("new-sample", self._on_video_sample)
        decode = make("decodebin")
        convert = make("videoconvert")
        # decodebin's pad comes later: the rest is linked now.
        add_and_link(pipeline, None, [
            convert, stab,
            make("queue", max_size_time=Gst.SECOND, max_size_bytes=0,
                 max_size_buffers=0),
            make("videoconvert"), enc, make("h264parse"), sink])
        decode.connect("pad-added", self._on_decoded_pad, convert)
        self.encoder = enc
        if self.config.bitrate is None:
            pad.add_probe(Gst.PadProbeType.BUFFER, self._count_input_bytes,
                          enc)
        add_and_link(pipeline, pad, [decode])

    def _on_decoded_pad(self, decode, pad, convert):
        if pad.query_caps(None).get_structure(0).get_name() == "video/x-raw":
            pad.link(convert.get_static_pad("sink"))

    def _add_audio_chain(self, pipeline, pad, caps):
        kind = caps.get_structure(0).get_name()
        if kind not in AUDIO_PAYLOADERS:
            # Told once a connection; the picture goes on without it.
            if self.audio_unsupported != kind:
                log.warning("camera %r: its sound (%s) is not passed "
                            "through: the relay serves %s", self.name, kind,
                            ", ".join(AUDIO_PAYLOADERS))
            self.audio_unsupported = kind
            sink = make("fakesink", sync=False)
        else:
            # Known before the first picture (which waits for the frames
            # stableflow looks ahead at): a served stream made then has
            # the sound too.
            self.audio_caps = caps
            sink = make("appsink", emit_signals=True, sync=False,
                        max_buffers=200, drop=False)
            sink.connect("new-sample", self._on_audio_sample)
        add_and_link(pipeline, pad, [sink])

    def _count_input_bytes(self, pad, info, encoder):
        """Follows the camera's bitrate: measured over its first seconds,
        then `encoder` (this connection's) is set to it."""
        if encoder.get_parent() is not self.pipeline:
            return Gst.PadProbeReturn.REMOVE     # a connection that ended
        now = time.monotonic()
        if self.bitrate_started is None:
            self.bitrate_started = now
        self.bitrate_bytes += info.get_buffer().get_size()
        elapsed = now - self.bitrate_started
        if elapsed < BITRATE_WINDOW:
            return Gst.PadProbeReturn.OK
        kbps = max(100, int(self.bitrate_bytes * 8 / elapsed / 1000))
        set_encoder_bitrate(encoder, kbps)
        log.info("camera %r: the camera sends %d kbit/s; serving at that",
                 self.name, kbps)
        return Gst.PadProbeReturn.REMOVE

    # ---- samples: ingest to served stream ----

    def _on_video_sample(self, sink):
        sample = sink.emit("pull-sample")
        if sink.get_parent() is not self.pipeline:
            # The last of a pipeline being stopped.
            return Gst.FlowReturn.OK
        now = time.monotonic()
        first = self.frames == 0
        self.frames += 1
        self.last_frame_at = now
        if first:
            GLib.idle_add(self._on_streaming, sample.get_caps())
        self._note_delay("video", sink, sample)
        self._forward(sample, "video")
        return Gst.FlowReturn.OK

    def _on_audio_sample(self, sink):
        sample = sink.emit("pull-sample")
        self._note_delay("audio", sink, sample)
        self._forward(sample, "audio")
        return Gst.FlowReturn.OK

    def _clock_time(self, sink, sample):
        """The sample's time on the system clock (which every pipeline of
        the relay runs on): rtspsrc's timestamp, from when it came in; or
        None."""
        buf = sample.get_buffer()
        segment = sample.get_segment()
        running = segment.to_running_time(Gst.Format.TIME, buf.pts)
        if running == Gst.CLOCK_TIME_NONE or running < 0:
            return None
        return running + sink.get_base_time()

    def _note_delay(self, kind, sink, sample):
        """How long after it came in a frame (a sound buffer) leaves the
        ingest: for the picture decoding, stabilizing and encoding."""
        captured = self._clock_time(sink, sample)
        if captured is None:
            return
        delay = Gst.SystemClock.obtain().get_time() - captured
        with self.lock:
            delays = self.delays[kind]
            delays.append(delay)
            if len(delays) > 300:
                del delays[:100]

    def _forward(self, sample, kind):
        """Pushes the sample into the served stream's appsrc, its
        timestamps moved from the ingest's running time to the served
        pipeline's (both on the system clock, so picture and sound keep
        their distance)."""
        with self.lock:
            served = self.served
        if served is None or not served.playing():
            return
        appsrc = served.video if kind == "video" else served.audio
        if appsrc is None:
            return
        buf = sample.get_buffer()
        if kind == "video" and served.video_waits_for_key:
            if buf.has_flags(Gst.BufferFlags.DELTA_UNIT):
                return
            served.video_waits_for_key = False
        segment = sample.get_segment()
        offset = sample_offset(self, sample, served.base_time())
        if offset is None:
            return
        out = buf.copy()
        out.pts = offset(buf.pts, segment)
        out.dts = offset(buf.dts, segment) if buf.dts != \
            Gst.CLOCK_TIME_NONE else Gst.CLOCK_TIME_NONE
        if out.pts == Gst.CLOCK_TIME_NONE:
            return
        appsrc.emit("push-sample", Gst.Sample.new(out, sample.get_caps(),
                                                   None, None))

    def _on_streaming(self, caps):
        s = caps.get_structure(0)
        self.video_caps = caps
        self.state = "streaming"
        self.backoff = self.relay.retry_min
        self.last_error = None
        ok, num, den = s.get_fraction("framerate")
        rate = "%d/%d fps" % (num, den) if ok and den else "variable rate"
        log.info("camera %r: streaming %dx%d %s, sound: %s; served at %s",
                 self.name, s.get_int("width")[1], s.get_int("height")[1],
                 rate, self._sound_description(),
                 self.relay.url_of(self.name))
        self.request_key_frame()
        return False

    def _sound_description(self):
        if self.audio_unsupported:
            return "%s (not passed through)" % self.audio_unsupported
        if self.audio_caps is not None:
            return self.audio_caps.get_structure(0).get_name()
        return "none"

    def request_key_frame(self):
        """Asks the encoder for a key frame, so that a new served stream
        starts with a picture at once."""
        pipeline = self.pipeline
        if pipeline is None or self.encoder is None:
            return
        event = GstVideo.video_event_new_upstream_force_key_unit(
            Gst.CLOCK_TIME_NONE, True, 0)
        self.encoder.get_static_pad("src").send_event(event)

    # ---- faults ----

    def _on_message(self, bus, msg):
        if self.pipeline is None or bus is not self.pipeline.get_bus():
            return
        if msg.type == Gst.MessageType.ERROR:
            error, debug = msg.parse_error()
            self.restart(error.message, detail_of(debug))
        elif msg.type == Gst.MessageType.EOS:
            self.restart("the camera ended its stream")
        elif msg.type == Gst.MessageType.WARNING:
            warning, debug = msg.parse_warning()
            log.warning("camera %r: %s", self.name, warning.message)
        elif msg.type == Gst.MessageType.LATENCY:
            self.pipeline.recalculate_latency()

    def check_stalled(self):
        """Called every second: a camera that sends nothing (a network cut
        leaves no error for a while) is reconnected."""
        if self.pipeline is None:
            return
        silent = time.monotonic() - self.last_frame_at
        if self.state == "streaming" and silent > self.relay.stall_timeout:
            self.restart("no picture for %.0f s" % silent)
        elif self.state == "connecting" and \
                silent > self.relay.connect_timeout:
            self.restart("no picture %.0f s after connecting" % silent)

    def restart(self, reason, detail=None):
        """Tears the ingest down (off the main loop: a pipeline whose
        camera went away can take a while to stop) and starts it again
        after the back-off."""
        if self.pipeline is None:
            return
        pipeline, self.pipeline, self.encoder = self.pipeline, None, None
        pipeline.get_bus().remove_signal_watch()
        was = self.state
        self.state = "waiting"
        self.frames = 0
        delay = self.backoff
        self.backoff = min(self.backoff * 2, self.relay.retry_max)
        if was == "streaming":
            log.warning("camera %r: lost: %s; reconnecting in %.1f s",
                        self.name, reason, delay)
        elif reason != self.last_error:
            log.warning("camera %r: cannot stream from %s: %s%s; retrying "
                        "every %.0f s at most", self.name, self.config.url,
                        reason, " (%s)" % detail if detail else "",
                        self.relay.retry_max)
        else:
            # A camera down for a day would fill the log: attempts 2, 4,
            # 8... are told (each with --verbose).
            self.failures += 1
            told = self.failures & (self.failures - 1) == 0
            log.log(logging.INFO if told else logging.DEBUG,
                    "camera %r: still unreachable after %d attempts; "
                    "retrying in %.1f s", self.name, self.failures + 1, delay)
        if reason != self.last_error:
            self.failures = 0
        self.last_error = reason
        with self.lock:
            if self.served is not None:
                # The next picture starts a new stream for the encoder.
                self.served.video_waits_for_key = True

        def stop_then_retry():
            pipeline.set_state(Gst.State.NULL)
            GLib.idle_add(self._schedule_start, delay)

        threading.Thread(target=stop_then_retry, daemon=True).start()

    def _schedule_start(self, delay):
        if self.relay.stopping:
            return False
        self.retry_source = GLib.timeout_add(int(delay * 1000), self.start)
        return False

    def stop(self):
        if self.retry_source:
            GLib.source_remove(self.retry_source)
            self.retry_source = None
        if self.pipeline is not None:
            self.pipeline.get_bus().remove_signal_watch()
            self.pipeline.set_state(Gst.State.NULL)
            self.pipeline = None

    # ---- served stream ----

    def served_launch(self):
        """The served stream's pipeline, for what the camera sends; None
        while the camera is not streaming (the client is refused and can
        try again: a served stream with nothing to send would keep it
        waiting for the server's 20 s timeout)."""
        if self.video_caps is None or self.state != "streaming":
            return None
        parts = ["appsrc name=video is-live=true format=time "
                 "do-timestamp=false max-bytes=4000000 ! h264parse "
                 "! rtph264pay name=pay0 pt=96 config-interval=-1"]
        if self.audio_caps is not None:
            kind = self.audio_caps.get_structure(0).get_name()
            parts.append("appsrc name=audio is-live=true format=time "
                         "do-timestamp=false max-bytes=1000000 ! %s "
                         "name=pay1 pt=97" % AUDIO_PAYLOADERS[kind])
        return "( %s )" % " ".join(parts)

    def attach(self, media):
        served = Served(media)
        for appsrc, caps in ((served.video, self.video_caps),
                             (served.audio, self.audio_caps)):
            if appsrc is not None:
                appsrc.set_property("caps", caps)
                # Bounded: a served stream that stops taking data drops
                # its oldest, it does not grow.
                Gst.util_set_object_arg(appsrc, "leaky-type", "downstream")
        with self.lock:
            self.served = served
        media.connect("unprepared", self._on_unprepared)
        self.request_key_frame()
        log.info("camera %r: a served stream starts", self.name)

    def _on_unprepared(self, media):
        with self.lock:
            if self.served is not None and self.served.media is media:
                self.served = None
        log.info("camera %r: its served stream ended (no client left)",
                 self.name)

    def report(self):
        """Frames so far and the latency the relay adds: how long after it
        came in (its timestamp: rtspsrc's, from when it arrived) a picture
        leaves the ingest, median of the last seconds; the sound's own wait
        (parsing only) is told beside it."""
        with self.lock:
            video = sorted(self.delays["video"])
            audio = sorted(self.delays["audio"])
        if self.state != "streaming" or not video:
            return
        text = "camera %r: %d frames; a picture leaves the relay %.0f ms " \
            "after it came in" % (self.name, self.frames,
                                  median(video) / Gst.MSECOND)
        if audio:
            text += " (its sound: %.0f ms)" % (median(audio) / Gst.MSECOND)
        log.info(text)


def median(values):
    return values[len(values) // 2]


def detail_of(debug):
    """The last line of a GStreamer error's debug text: what went wrong,
    without the source file and element path."""
    lines = (debug or "").strip().splitlines()
    return lines[-1].strip() if lines else None


def sample_offset(camera, sample, served_base_time):
    """A function moving the camera's timestamps into the served pipeline,
    or None when the served pipeline started after this sample's time."""
    pipeline = camera.pipeline
    if pipeline is None:
        return None
    ingest_base = pipeline.get_base_time()

    def move(ts, segment):
        running = segment.to_running_time(Gst.Format.TIME, ts)
        if running == Gst.CLOCK_TIME_NONE:
            return Gst.CLOCK_TIME_NONE
        moved = running + ingest_base - served_base_time
        return moved if moved >= 0 else Gst.CLOCK_TIME_NONE
    return move


class CameraFactory(GstRtspServer.RTSPMediaFactory):
    """The served stream of one camera, shared by all its clients."""

    def __init__(self, camera):
        super().__init__()
        self.camera = camera
        self.set_shared(True)
        self.set_clock(Gst.SystemClock.obtain())
        self.connect("media-configure", self._on_media_configure)

    def do_create_element(self, url):
        launch = self.camera.served_launch()
        if launch is None:
            log.warning("camera %r: a client asked for it while it is not "
                        "streaming; refused (503)", self.camera.name)
            return None
        return Gst.parse_launch(launch)

    def _on_media_configure(self, factory, media):
        self.camera.attach(media)


class Relay:
    def __init__(self, args, cameras):
        self.retry_min = 0.5
        self.retry_max = args.retry_max
        self.stall_timeout = args.stall_timeout
        self.connect_timeout = max(10.0, args.stall_timeout)
        self.stopping = False
        self.report_seconds = args.report_seconds
        self.address = args.address
        self.port = args.port
        self.loop = GLib.MainLoop()
        self.server = GstRtspServer.RTSPServer()
        self.server.set_address(args.address)
        self.server.set_service(str(args.port))
        self.cameras = [Camera(c, self) for c in cameras]
        mounts = self.server.get_mount_points()
        for camera in self.cameras:
            mounts.add_factory("/" + camera.name, CameraFactory(camera))

    def url_of(self, name):
        host = self.address if self.address != "0.0.0.0" else "HOST"
        return "rtsp://%s:%d/%s" % (host, self.port, name)

    def run(self):
        if self.server.attach(None) == 0:
            log.error("cannot listen on %s port %s", self.address, self.port)
            return 1
        self.port = self.server.get_bound_port()
        log.info("serving on %s port %d: %s", self.address, self.port,
                 ", ".join(self.url_of(c.name) for c in self.cameras))
        for camera in self.cameras:
            camera.start()
        GLib.timeout_add_seconds(1, self._every_second)
        GLib.timeout_add_seconds(self.report_seconds, self._report)
        for sig in (signal.SIGINT, signal.SIGTERM):
            GLib.unix_signal_add(GLib.PRIORITY_HIGH, sig, self._quit)
        self.loop.run()
        for camera in self.cameras:
            camera.stop()
        log.info("stopped")
        return 0

    def _every_second(self):
        for camera in self.cameras:
            camera.check_stalled()
        # Sessions of clients that went without a word.
        self.server.get_session_pool().cleanup()
        return True

    def _report(self):
        for camera in self.cameras:
            camera.report()
        return True

    def _quit(self):
        self.stopping = True
        self.loop.quit()
        return False


def camera_from_argument(text):
    name, sep, url = text.partition("=")
    if not sep or not name or not url:
        raise ConfigError("%r: cameras on the command line are NAME=URL" %
                          text)
    return CameraConfig(name, url)


def valid_cameras(cameras):
    """Checks every camera; a bad name or setting stops the relay (a typo
    in the config), a URL it cannot read only leaves that camera out."""
    names = set()
    kept = []
    for camera in cameras:
        if not NAME.match(camera.name):
            raise ConfigError("%s: camera name %r: letters, digits, '.', "
                              "'_' and '-' only" % (camera.where,
                                                    camera.name))
        if camera.name in names:
            raise ConfigError("%s: camera %r named twice" % (camera.where,
                                                             camera.name))
        names.add(camera.name)
        check_stableflow_settings(camera)
        if not camera.url.startswith(URL_SCHEMES):
            log.error("camera %r: cannot read %r: not an RTSP URL (%s); "
                      "left out", camera.name, camera.url,
                      ", ".join(URL_SCHEMES))
            continue
        kept.append(camera)
    return kept


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="stableflow-relay",
        description="Serves IP cameras' streams stabilized: RTSP in, "
        "stabilized RTSP out (rtsp://HOST:PORT/NAME).")
    p.add_argument("cameras", nargs="*", metavar="NAME=URL",
                   help="a camera: its name (the served path) and its "
                   "rtsp:// URL")
    p.add_argument("--config", metavar="FILE",
                   help="cameras, one a line: name url [key=value ...]")
    p.add_argument("--port", type=int, default=DEFAULT_PORT,
                   help="RTSP port to serve on (default %(default)s; 0: any "
                   "free port, told in the log)")
    p.add_argument("--address", default="0.0.0.0",
                   help="address to serve on (default: all)")
    p.add_argument("--retry-max", type=float, default=2.0, metavar="SECONDS",
                   help="longest wait between attempts to reach a camera "
                   "(default %(default)s)")
    p.add_argument("--stall-timeout", type=float, default=5.0,
                   metavar="SECONDS",
                   help="a camera that sends no picture this long is "
                   "reconnected (default %(default)s)")
    p.add_argument("--report-seconds", type=int, default=60,
                   metavar="SECONDS",
                   help="how often each camera's figures (frames, latency) "
                   "go to the log (default %(default)s)")
    p.add_argument("--verbose", action="store_true",
                   help="log more (each retry)")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s stableflow-relay %(levelname)s %(message)s")
    Gst.init(None)
    missing = missing_elements()
    if missing:
        log.error("GStreamer elements missing: %s", ", ".join(missing))
        return 2
    try:
        cameras = read_config(args.config) if args.config else []
        cameras += [camera_from_argument(a) for a in args.cameras]
        if not cameras:
            raise ConfigError("no camera: give NAME=URL or --config FILE")
        cameras = valid_cameras(cameras)
    except ConfigError as e:
        log.error("%s", e)
        return 2
    if not cameras:
        log.error("no camera left to relay")
        return 2
    if not 0 <= args.port <= 65535:
        log.error("--port %d: not a port", args.port)
        return 2
    return Relay(args, cameras).run()


if __name__ == "__main__":
    sys.exit(main())
