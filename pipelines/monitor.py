#!/usr/bin/python3
"""Stabilizes a camera, a file or a test source with stableflow and shows
what it does, frame by frame, the way a monitoring application would: each
frame's figures (read from the StableflowFrameMeta on the buffer, by a pad
probe) are printed as they come and written over the picture, with a running
figure of how much steadier the output is than the input.

A live source that goes away (an RTSP camera rebooting) does not end the
program: the pipeline is restarted until the source is back.

Usage:
  pipelines/monitor.py [options] [INPUT]
INPUT is rtsp://..., any other URI, a file, or "test" (the default): a
shaken test pattern.  --no-display runs without a window, --seconds N stops
after N seconds of playing, --every N prints every Nth frame.  Properties for
stableflow go after --set, e.g. --set window=9 k=1.0.
"""
import argparse
import math
import os
import signal
import sys
from collections import deque

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD_PLUGIN = os.path.join(HERE, "..", "build", "gst")
# Like env.sh: the plugin from the build tree when there is one, else the
# installed one; unless the caller chose with GST_PLUGIN_PATH_1_0, which
# overrides GST_PLUGIN_PATH.  Before Gst.init, which reads them.
if os.path.exists(os.path.join(BUILD_PLUGIN, "libgststableflow.so")) and \
        "GST_PLUGIN_PATH_1_0" not in os.environ:
    os.environ["GST_PLUGIN_PATH"] = os.pathsep.join(
        p for p in (os.path.normpath(BUILD_PLUGIN),
                    os.environ.get("GST_PLUGIN_PATH")) if p)

import gi  # noqa: E402

gi.require_version("Gst", "1.0")
from gi.repository import GLib, Gst  # noqa: E402

META = "StableflowFrameMeta"
# Frames the running steadiness figure is taken over: one second at 30 fps.
RECENT = 30
# Seconds between attempts to restart a live source that went away.
RETRY_SECONDS = 2
# --seconds counts from PLAYING; a pipeline that never plays (a camera that
# cannot be reached, retried) still stops this long after the --seconds.
START_GRACE_SECONDS = 30


def source_description(where):
    """The part of the pipeline up to decoded video, ending in an element
    named "decoded"."""
    if where == "test":
        # A pinwheel with known shake: a few dozen corners to track (its
        # first frames can have fewer than the 10 inliers a motion needs).
        return ("videotestsrc is-live=true pattern=pinwheel ! "
                "video/x-raw,width=640,height=360,framerate=30/1 ! "
                "shake seed=7 translation=6 rotation=0.3 ! "
                "videoconvert name=decoded")
    # uridecodebin (its uri set in build) takes rtsp://, file://, http://...
    # and any codec.  Its pads are linked in on_decoded_pad, not here: a link
    # made by parse_launch holds for the first pad only, and a restarted
    # source makes new ones.
    return "uridecodebin name=decode  videoconvert name=decoded"


class Steadiness:
    """RMS frame-to-frame motion of the input and of the output over the
    last frames.  The output's motion is the measured motion plus the change
    of the correction applied (see docs/usage.md, per-frame figures)."""

    def __init__(self):
        self.recent = deque(maxlen=RECENT)
        self.total_in = self.total_out = 0.0
        self.count = 0
        self.last_correction = None

    def add(self, s):
        correction = (s.get_value("correction-dx"),
                      s.get_value("correction-dy"))
        valid = s.get_value("motion-valid") and self.last_correction
        if valid:
            mx, my = s.get_value("motion-dx"), s.get_value("motion-dy")
            ox = mx + correction[0] - self.last_correction[0]
            oy = my + correction[1] - self.last_correction[1]
            pair = (mx * mx + my * my, ox * ox + oy * oy)
            self.recent.append(pair)
            self.total_in += pair[0]
            self.total_out += pair[1]
            self.count += 1
        self.last_correction = correction

    def reset(self):
        self.__init__()

    @staticmethod
    def rms(pairs):
        n = len(pairs)
        if n == 0:
            return float("nan"), float("nan")
        return (math.sqrt(sum(p[0] for p in pairs) / n),
                math.sqrt(sum(p[1] for p in pairs) / n))

    def now(self):
        return self.rms(self.recent)


class Monitor:
    def __init__(self, args):
        self.args = args
        self.live = args.input == "test" or (
            "://" in args.input and not args.input.startswith("file://"))
        self.steadiness = Steadiness()
        self.frames = 0
        self.loop = GLib.MainLoop()
        self.status = 0
        self.stopping = False
        self.timing = False  # the --seconds timer is running
        self.build()

    def build(self):
        sink = ("fakesink sync=true" if self.args.no_display
                else "autovideosink")
        settings = " ".join(self.args.set or [])
        desc = ("%s ! stableflow name=sf %s ! videoconvert ! "
                "textoverlay name=overlay valignment=top halignment=left "
                "font-desc=\"Monospace 11\" shaded-background=true ! "
                "videoconvert ! %s" % (source_description(self.args.input),
                                       settings, sink))
        self.pipeline = Gst.parse_launch(desc)
        decode = self.pipeline.get_by_name("decode")
        if decode:
            where = self.args.input
            decode.set_property("uri", where if Gst.uri_is_valid(where)
                                else Gst.filename_to_uri(where))
            decode.connect("pad-added", self.on_decoded_pad)
        self.overlay = self.pipeline.get_by_name("overlay")
        sf = self.pipeline.get_by_name("sf")
        sf.get_static_pad("src").add_probe(Gst.PadProbeType.BUFFER,
                                           self.on_frame)
        bus = self.pipeline.get_bus()
        bus.add_signal_watch()
        bus.connect("message", self.on_message)

    def on_decoded_pad(self, decode, pad):
        caps = pad.get_current_caps() or pad.query_caps(None)
        if not caps.get_structure(0).get_name().startswith("video/"):
            return
        target = self.pipeline.get_by_name("decoded").get_static_pad("sink")
        if not target.is_linked():
            pad.link(target)

    # The streaming thread: figures from the meta, printed and overlaid.
    def on_frame(self, pad, info):
        buf = info.get_buffer()
        meta = buf.get_custom_meta(META)
        if meta is None:
            return Gst.PadProbeReturn.OK
        s = meta.get_structure()
        if s.get_value("frame") == 0:
            # stableflow started afresh (start, or a restarted source).
            self.steadiness.reset()
        self.steadiness.add(s)
        self.frames += 1
        rms_in, rms_out = self.steadiness.now()
        line = ("frame %5d  t %8.3f s  motion %+6.2f %+6.2f px  "
                "correction %+6.2f %+6.2f px %+5.2f deg  zoom %.3f  "
                "inliers %3d/%3d  %5.1f ms  shake %5.2f -> %5.2f px" % (
                    s.get_value("frame"), s.get_value("pts") / Gst.SECOND,
                    s.get_value("motion-dx"), s.get_value("motion-dy"),
                    s.get_value("correction-dx"),
                    s.get_value("correction-dy"),
                    s.get_value("correction-angle"), s.get_value("zoom"),
                    s.get_value("inliers"), s.get_value("features"),
                    s.get_value("estimate-ms") + s.get_value("smooth-ms")
                    + s.get_value("warp-ms"), rms_in, rms_out))
        if self.frames % self.args.every == 0:
            print(line, flush=True)
        self.overlay.set_property(
            "text", "frame %d   correction %+.1f %+.1f px   inliers %d\n"
            "shake %.2f px in, %.2f px out (last %d frames)" % (
                s.get_value("frame"), s.get_value("correction-dx"),
                s.get_value("correction-dy"), s.get_value("inliers"),
                rms_in, rms_out, RECENT))
        return Gst.PadProbeReturn.OK

    def on_message(self, bus, msg):
        if msg.type == Gst.MessageType.EOS:
            self.loop.quit()
        elif msg.type == Gst.MessageType.ERROR:
            err, debug = msg.parse_error()
            print("error from %s: %s" % (msg.src.get_name(), err.message),
                  file=sys.stderr, flush=True)
            self.source_lost()
        elif msg.type == Gst.MessageType.WARNING:
            err, debug = msg.parse_warning()
            print("warning from %s: %s" % (msg.src.get_name(), err.message),
                  file=sys.stderr, flush=True)
            # rtspsrc warns (rather than fails) when the camera closes the
            # connection, and then waits: only a restart brings it back.
            if err.matches(Gst.resource_error_quark(), Gst.ResourceError.READ):
                self.source_lost()
        elif msg.type == Gst.MessageType.LATENCY:
            self.pipeline.recalculate_latency()
        elif (msg.type == Gst.MessageType.STATE_CHANGED
              and msg.src == self.pipeline):
            _, new, _ = msg.parse_state_changed()
            if new == Gst.State.PLAYING:
                self.start_clock()

    def start_clock(self):
        """--seconds counts from the first time the pipeline plays, not from
        launch: starting (loading plugins, connecting to a camera) can take
        seconds of its own on a loaded machine."""
        if self.args.seconds and not self.timing:
            self.timing = True
            GLib.timeout_add(int(self.args.seconds * 1000), self.stop)

    def stop_if_never_played(self):
        if not self.timing:
            print("the pipeline never played: stopping", file=sys.stderr,
                  flush=True)
            self.status = 1
            self.stop()
        return GLib.SOURCE_REMOVE

    def source_lost(self):
        if not self.live or self.stopping:
            self.status = 1
            self.loop.quit()
            return
        print("source lost: restarting in %d s" % RETRY_SECONDS,
              file=sys.stderr, flush=True)
        self.pipeline.set_state(Gst.State.NULL)
        GLib.timeout_add_seconds(RETRY_SECONDS, self.restart)

    def restart(self):
        if not self.stopping:
            self.pipeline.set_state(Gst.State.PLAYING)
        return GLib.SOURCE_REMOVE

    def stop(self):
        """End of stream: the frames stableflow holds come out first."""
        if self.stopping:
            self.loop.quit()  # a second ^C, or EOS did not come
            return GLib.SOURCE_REMOVE
        self.stopping = True
        self.pipeline.send_event(Gst.Event.new_eos())
        GLib.timeout_add_seconds(5, self.stop)
        return GLib.SOURCE_REMOVE

    def run(self):
        GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, signal.SIGINT, self.stop)
        if self.pipeline.set_state(Gst.State.PLAYING) == \
                Gst.StateChangeReturn.FAILURE:
            print("could not start the pipeline", file=sys.stderr)
            return 1
        if self.args.seconds:
            GLib.timeout_add(
                int((self.args.seconds + START_GRACE_SECONDS) * 1000),
                self.stop_if_never_played)
        self.loop.run()
        self.pipeline.set_state(Gst.State.NULL)
        s = self.steadiness
        if s.count:
            print("%d frames: frame-to-frame motion %.2f px RMS in, %.2f px "
                  "out" % (self.frames, math.sqrt(s.total_in / s.count),
                           math.sqrt(s.total_out / s.count)), flush=True)
        return self.status


def main():
    parser = argparse.ArgumentParser(
        description="Stabilize video with stableflow and show its figures.")
    parser.add_argument("input", nargs="?", default="test",
                        help="rtsp://... or another URI, a file, or 'test'")
    parser.add_argument("--no-display", action="store_true",
                        help="no window (figures on the terminal only)")
    parser.add_argument("--seconds", type=float, default=0,
                        help="stop after playing this long (default: run on)")
    parser.add_argument("--every", type=int, default=1,
                        help="print every Nth frame's figures")
    parser.add_argument("--set", nargs="+", metavar="PROPERTY=VALUE",
                        help="stableflow properties")
    args = parser.parse_args()
    if args.every < 1:
        parser.error("--every must be at least 1")
    Gst.init(None)
    if not Gst.ElementFactory.find("stableflow"):
        print("stableflow not found: build it (meson setup build && ninja "
              "-C build) or install it", file=sys.stderr)
        return 1
    return Monitor(args).run()


if __name__ == "__main__":
    sys.exit(main())
