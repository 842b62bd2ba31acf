#!/usr/bin/python3
"""Stabilizes a video file with stableflow into an MP4 (H.264), keeping its
sound, its orientation and what can be kept of its metadata, and shows how
far it has got.

Usage:
  pipelines/file-to-file.py INPUT OUTPUT.mp4 [PROPERTY=VALUE ...]
PROPERTY=VALUE are stableflow properties, e.g. k=1.9 window=15 border=crop
(gst-inspect-1.0 stableflow lists them).

- Sound: the first audio track is copied as it is when MP4 takes it (AAC,
  MP3, AC-3, ALAC: what mp4mux accepts, Opus aside), else decoded and
  encoded to AAC.  Its timestamps are the input's, and so are the picture's:
  stableflow holds frames back but gives each its own PTS, so both stay in
  sync.  A file without sound gives a file without sound.
- Orientation: a phone's portrait clip is stored sideways with a rotation
  tag.  The picture is turned upright (videoflip video-direction=auto reads
  the tag) before it is stabilized, and written upright with no tag.  Doing
  it first means the motion estimator, the smoothing and the crop all work
  in the coordinates the viewer sees: a vertical shake is corrected as a
  vertical shake, and the zoom's margins are those of the upright frame.
- Metadata: GStreamer's mp4mux keeps the title of the tags that reach it,
  but not the creation time or the place.  When ffmpeg is installed, the
  finished file is remuxed (streams copied, not re-encoded) with the
  input's container metadata: title, creation time, location and the other
  tags ffmpeg's MP4 writer knows; Apple's location key is written as the
  standard one.  Not kept: other vendor keys (Apple's make, model, software
  under com.apple.quicktime.*), per-track tags, chapters, further audio
  tracks, subtitles and data tracks (such as a camera's GPS track).
- Progress on stderr: redrawn in place on a terminal, a line every few
  seconds otherwise, and a last line with the frames, seconds and fps.
"""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD_PLUGIN = os.path.join(HERE, "..", "build", "gst")
# As in monitor.py: the plugin from the build tree when there is one, unless
# the caller chose with GST_PLUGIN_PATH_1_0.  Before Gst.init, which reads it.
if os.path.exists(os.path.join(BUILD_PLUGIN, "libgststableflow.so")) and \
        "GST_PLUGIN_PATH_1_0" not in os.environ:
    os.environ["GST_PLUGIN_PATH"] = os.pathsep.join(
        p for p in (os.path.normpath(BUILD_PLUGIN),
                    os.environ.get("GST_PLUGIN_PATH")) if p)

import gi  # noqa: E402

gi.require_version("Gst", "1.0")
gi.require_version("GstPbutils", "1.0")
from gi.repository import GLib, Gst, GstPbutils  # noqa: E402

PROGRAM = "file-to-file"
MUXER = "mp4mux"
AAC_ENCODER = "avenc_aac"
AAC_BITRATE = 192000
# Samples of silence FFmpeg's AAC encoder puts before the sound (its
# initial padding).  mp4mux writes them as sound, which would start that
# much late (23 ms at 44.1 kHz); the remux marks them as priming instead.
AAC_PRIMING = 1024
# mp4mux takes Opus, but GStreamer 1.22 writes its header (dOps) little
# endian: other players read a pre-skip of 14337 samples for 312 and drop
# the first 0.3 s of sound.  Opus is re-encoded.
NOT_COPIED = ("audio/x-opus",)
# Seconds between progress reports: redrawn on a terminal, lines in a log.
TTY_EVERY = 0.25
LOG_EVERY = 5.0
# Apple writes a clip's place under its own key; ffmpeg writes "location"
# (the standard udta entry other players read) only from that name.
LOCATION_KEYS = ("location", "com.apple.quicktime.location.ISO6709")


INTEGERS = ("gint", "guint", "glong", "gulong", "gint64", "guint64")


class Failure(Exception):
    """An error to show the user as one line, without a traceback."""


class Interrupted(Failure):
    pass


def make(factory, **props):
    element = Gst.ElementFactory.make(factory)
    if element is None:
        raise Failure("the GStreamer element %s is missing "
                      "(tools/install-deps.sh installs it)" % factory)
    for name, value in props.items():
        Gst.util_set_object_arg(element, name.replace("_", "-"), str(value))
    return element


def chain(pipeline, elements):
    """Adds elements to a playing pipeline, linked in a row."""
    for element in elements:
        pipeline.add(element)
    for a, b in zip(elements, elements[1:]):
        if not a.link(b):
            raise Failure("could not link %s to %s" % (a.get_name(),
                                                       b.get_name()))
    for element in elements:
        element.sync_state_with_parent()


def enum_nicks(pspec):
    """The names an enum property takes, or None for another type."""
    values = getattr(type(pspec.default_value), "__enum_values__", None)
    return [v.value_nick for v in values.values()] if values else None


def number_in_range(pspec, text):
    """None if pspec takes no number or text is one within its range, else
    what is wrong.  GObject would only print a warning and keep the default
    for a value out of range."""
    low, high = getattr(pspec, "minimum", None), getattr(pspec, "maximum", None)
    if low is None or high is None:
        return None
    whole = pspec.value_type.name in INTEGERS
    try:
        if low <= (int(text) if whole else float(text)) <= high:
            return None
    except ValueError:
        pass
    return "%s=%s: %s takes a %s from %g to %g" % (
        pspec.name, text, pspec.name, "whole number" if whole else "number",
        low, high)


def stableflow(settings):
    """The stableflow element with the user's PROPERTY=VALUE settings, each
    checked: a mistyped name or value stops before anything is read."""
    probe = Gst.ElementFactory.make("stableflow")
    if probe is None:
        raise Failure("stableflow not found: build it (meson setup build && "
                      "ninja -C build) or install it")
    words = ["stableflow"]
    for setting in settings:
        name, sep, value = setting.partition("=")
        if not sep or not name:
            raise Failure("%r is not a stableflow PROPERTY=VALUE" % setting)
        pspec = probe.find_property(name)
        if pspec is None or name in ("name", "parent"):
            raise Failure("stableflow has no property %r "
                          "(gst-inspect-1.0 stableflow lists them)" % name)
        problem = number_in_range(pspec, value)
        if problem:
            raise Failure(problem)
        quoted = value.replace("\\", "\\\\").replace('"', '\\"')
        words.append('%s="%s"' % (name, quoted))
    try:
        return Gst.parse_launch(" ".join(words))
    except GLib.Error as err:
        raise Failure(bad_value(probe, settings, err)) from None


def bad_value(probe, settings, err):
    """What the parser refused, with the names an enum takes."""
    for setting in settings:
        name, _, value = setting.partition("=")
        nicks = enum_nicks(probe.find_property(name))
        if nicks and value not in nicks and '"%s"' % name in err.message:
            return "%s=%s: %s is one of %s" % (name, value, name,
                                               ", ".join(nicks))
    return "stableflow: %s" % err.message


def muxable_audio():
    """The compressed audio the muxer takes as it is, as caps."""
    factory = Gst.ElementFactory.find(MUXER)
    for template in factory.get_static_pad_templates():
        if template.name_template.startswith("audio"):
            taken = template.get_caps()
            caps = Gst.Caps.new_empty()
            for i in range(taken.get_size()):
                if taken.get_structure(i).get_name() not in NOT_COPIED:
                    caps.append_structure(taken.get_structure(i).copy())
            return caps
    return Gst.Caps.new_empty()


def clock(seconds):
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    if hours:
        return "%d:%02d:%02d" % (hours, rest // 60, rest % 60)
    return "%d:%02d" % (rest // 60, rest % 60)


class Progress:
    """Share done, speed and time left, on stderr: redrawn in place on a
    terminal; a line every LOG_EVERY seconds otherwise, so that a log stays
    readable."""

    def __init__(self, stream):
        self.stream = stream
        self.tty = stream.isatty()
        self.every = TTY_EVERY if self.tty else LOG_EVERY
        self.started = time.monotonic()
        self.drawn = False  # a line being redrawn is on the terminal

    def start(self):
        self.started = time.monotonic()

    def text(self, frames, position, duration):
        elapsed = time.monotonic() - self.started
        fps = frames / elapsed if elapsed > 0 else 0.0
        if duration is None or position is None:
            return "%d frames  %.1f fps" % (frames, fps)
        share = min(position / duration, 1.0)
        left = clock(elapsed * (1 - share) / share) if share > 0 else "?:??"
        return "%5.1f%%  %d frames  %.1f fps  %s left" % (
            100 * share, frames, fps, left)

    def show(self, frames, position, duration):
        line = self.text(frames, position, duration)
        if self.tty:
            # Back to the line's start, and clear what a longer one left.
            self.stream.write("\r" + line + "\033[K")
            self.drawn = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def end_line(self):
        if self.drawn:
            self.stream.write("\n")
            self.drawn = False

    def note(self, text):
        self.end_line()
        self.stream.write(text + "\n")
        self.stream.flush()

    def done(self, frames, duration, output):
        elapsed = time.monotonic() - self.started
        if self.tty:
            self.show(frames, duration, duration)
            self.end_line()
        self.stream.write("%d frames in %.1f s, %.1f fps: %s\n" % (
            frames, elapsed, frames / elapsed if elapsed > 0 else 0.0,
            output))
        self.stream.flush()


class FileToFile:
    """The GStreamer part: the input stabilized into an MP4 at target."""

    def __init__(self, source, target, settings):
        self.source = source
        self.target = target
        self.stabilizer = stableflow(settings)
        self.video = self.audio = self.encoder = None
        self.frames = 0
        self.position = None  # stream time reached by the encoded frames
        self.error = None
        self.interrupted = False
        self.loop = GLib.MainLoop()
        self.progress = Progress(sys.stderr)
        self.build()

    def build(self):
        self.pipeline = Gst.Pipeline.new("file-to-file")
        src = make("filesrc", location=self.source)
        self.decode = make("decodebin")
        # Decoding stops at raw video, raw audio, or audio the muxer takes
        # as it is: that audio is copied, any other decoded and re-encoded.
        final = Gst.Caps.from_string("video/x-raw; audio/x-raw")
        final.append(muxable_audio())
        self.decode.set_property("caps", final)
        self.mux = make(MUXER)
        sink = make("filesink", location=self.target)
        for element in (src, self.decode, self.mux, sink):
            self.pipeline.add(element)
        src.link(self.decode)
        self.mux.link(sink)
        self.decode.connect("pad-added", self.on_pad)
        self.decode.connect("no-more-pads", self.on_no_more_pads)
        bus = self.pipeline.get_bus()
        bus.add_signal_watch()
        bus.connect("message", self.on_message)

    # Streaming thread: decodebin exposes its streams.
    def on_pad(self, decode, pad):
        caps = pad.get_current_caps() or pad.query_caps(None)
        kind = caps.get_structure(0).get_name()
        if kind.startswith("video/") and self.video is None:
            self.video = caps
            self.link_video(pad)
        elif kind.startswith("audio/") and self.audio is None:
            self.audio = caps
            self.link_audio(pad, kind == "audio/x-raw")
        else:
            # A further track: not written, but it must flow somewhere, or
            # the demuxer stops with not-linked.
            sink = make("fakesink", sync="false")
            chain(self.pipeline, [sink])
            pad.link(sink.get_static_pad("sink"))

    def link_video(self, pad):
        # Upright first (see the comment at the top), then stabilized.  A
        # converter on each side of videoflip: it takes fewer formats than
        # decoders give (8-bit 4:2:2, planar RGB), and gives some that
        # stableflow does not take (10 bits).
        elements = [
            make("queue"),
            make("videoconvert"),
            make("videoflip", video_direction="auto"),
            make("videoconvert"),
            self.stabilizer,
            make("videoconvert"),
            make("capsfilter", caps="video/x-raw,format=I420"),
            # Stabilizing and encoding in threads of their own.
            make("queue"),
            make("x264enc", speed_preset="veryfast"),
        ]
        chain(self.pipeline, elements)
        out = elements[-1].get_static_pad("src")
        out.add_probe(Gst.PadProbeType.BUFFER, self.on_frame)
        out.link(self.mux.request_pad_simple("video_%u"))
        pad.link(elements[0].get_static_pad("sink"))

    def link_audio(self, pad, decoded):
        # Without a bound: the muxer interleaves by time and the video is
        # behind by stableflow's held frames and the encoder's look ahead,
        # so the sound waits here.  It holds only that much sound: the
        # demuxer reads both tracks at the pace of the slower.
        elements = [make("queue", max_size_buffers=0, max_size_bytes=0,
                         max_size_time=0)]
        if decoded:
            self.encoder = make(AAC_ENCODER, bitrate=AAC_BITRATE)
            elements += [make("audioconvert"), make("audioresample"),
                         self.encoder]
        chain(self.pipeline, elements)
        elements[-1].get_static_pad("src").link(
            self.mux.request_pad_simple("audio_%u"))
        pad.link(elements[0].get_static_pad("sink"))

    def on_no_more_pads(self, decode):
        if self.video is None:
            GLib.idle_add(self.fail, "%s: no video stream" % self.source)
        else:
            GLib.idle_add(self.describe_sound)

    def describe_sound(self):
        if self.audio is None:
            how = "none in the input"
        elif self.encoder:
            how = "re-encoded to AAC"
        else:
            how = "copied (%s)" % GstPbutils.pb_utils_get_codec_description(
                self.audio)
        self.note("sound: " + how)
        return GLib.SOURCE_REMOVE

    # Streaming thread: a frame out of the encoder.
    def on_frame(self, pad, info):
        buf = info.get_buffer()
        self.frames += 1
        event = pad.get_sticky_event(Gst.EventType.SEGMENT, 0)
        if event and buf.pts != Gst.CLOCK_TIME_NONE:
            end = buf.pts + (buf.duration
                             if buf.duration != Gst.CLOCK_TIME_NONE else 0)
            at = event.parse_segment().to_stream_time(Gst.Format.TIME, end)
            if at != Gst.CLOCK_TIME_NONE:
                # Frames leave the encoder in decoding order.
                self.position = max(at, self.position or 0)
        return Gst.PadProbeReturn.OK

    def on_message(self, bus, msg):
        if msg.type == Gst.MessageType.EOS:
            self.loop.quit()
        elif msg.type == Gst.MessageType.ERROR:
            err, _ = msg.parse_error()
            self.fail(self.explain(err, msg.src))
        elif msg.type == Gst.MessageType.WARNING:
            err, _ = msg.parse_warning()
            self.note("warning: %s" % err.message)

    def explain(self, err, where):
        if err.matches(Gst.stream_error_quark(),
                       Gst.StreamError.TYPE_NOT_FOUND):
            return "%s: not a video file GStreamer can read" % self.source
        if isinstance(where, Gst.Element) and \
                where.get_factory().get_name() == "filesink":
            return "writing %s: %s" % (self.target, err.message)
        return "%s: %s" % (self.source, err.message)

    def note(self, text):
        self.progress.note("%s: %s" % (PROGRAM, text))

    def fail(self, message):
        if self.error is None:
            self.error = message
        self.loop.quit()
        return GLib.SOURCE_REMOVE

    def interrupt(self):
        self.interrupted = True
        self.fail("interrupted")
        return GLib.SOURCE_CONTINUE  # removed by run

    def report(self):
        if self.frames:  # nothing to tell while the pipeline starts
            self.progress.show(self.frames, self.position, self.duration())
        return GLib.SOURCE_CONTINUE

    def duration(self):
        ok, duration = self.pipeline.query_duration(Gst.Format.TIME)
        return duration if ok and duration > 0 else None

    def priming(self):
        """Seconds of the encoder's priming at the sound's start, 0 when
        the sound was copied."""
        caps = self.encoder and self.encoder.get_static_pad(
            "src").get_current_caps()
        if not caps:
            return 0.0
        ok, rate = caps.get_structure(0).get_int("rate")
        return AAC_PRIMING / rate if ok and rate > 0 else 0.0

    def run(self):
        """Returns the duration and the priming of the file written."""
        watch = GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, signal.SIGINT,
                                     self.interrupt)
        if self.pipeline.set_state(Gst.State.PLAYING) == \
                Gst.StateChangeReturn.FAILURE and self.error is None:
            self.error = "%s: could not start" % self.source
        if self.error is None:
            self.progress.start()
            timer = GLib.timeout_add(int(self.progress.every * 1000),
                                     self.report)
            self.loop.run()
            GLib.source_remove(timer)
        # Ctrl-C from here on (the remux) is Python's KeyboardInterrupt.
        GLib.source_remove(watch)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        duration, priming = self.duration(), self.priming()
        self.pipeline.set_state(Gst.State.NULL)
        if self.error:
            self.progress.end_line()
            raise (Interrupted if self.interrupted else Failure)(self.error)
        return duration, priming


def input_metadata(source):
    """The input's container tags as ffprobe reads them, or {}."""
    ffprobe = shutil.which("ffprobe")
    if not ffprobe:
        return {}
    run = subprocess.run(
        [ffprobe, "-v", "error", "-show_entries", "format_tags", "-of",
         "json", source], capture_output=True, text=True)
    if run.returncode != 0:
        return {}
    return json.loads(run.stdout).get("format", {}).get("tags", {})


def with_metadata(source, stabilized, output, priming):
    """Copies the stabilized file's streams and the input's container
    metadata into output, the first priming seconds of sound marked as
    priming (an edit list).  None when done, else why not."""
    ffmpeg = shutil.which("ffmpeg")
    if not ffmpeg:
        return "ffmpeg not found"
    command = [ffmpeg, "-nostdin", "-v", "error", "-y", "-i", stabilized]
    if priming:
        # The sound again, from an input starting that much earlier.
        command += ["-itsoffset", "%.6f" % -priming, "-i", stabilized]
        streams = ["-map", "0:v", "-map", "1:a"]
    else:
        streams = ["-map", "0"]
    # The input comes last: its metadata, none of its streams.
    command += ["-i", source] + streams + [
        "-map_metadata", "2" if priming else "1", "-c", "copy"]
    tags = input_metadata(source)
    place = next((tags[k] for k in LOCATION_KEYS if k in tags), None)
    if place and LOCATION_KEYS[0] not in tags:
        command += ["-metadata", "location=" + place]
    # faststart: the index first, so that a player or a browser can start
    # before the whole file is read.
    command += ["-movflags", "+faststart", "-f", "mp4", output]
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:
        return "ffmpeg failed (%s)" % (
            run.stderr.strip().splitlines() or ["no message"])[-1]
    return None


def check_paths(source, output):
    try:
        with open(source, "rb"):
            pass
    except FileNotFoundError:
        raise Failure("%s: no such file" % source) from None
    except OSError as err:
        raise Failure("%s: cannot read it: %s" % (source, err.strerror)) \
            from None
    if os.path.isdir(output):
        raise Failure("%s is a folder: name the MP4 file to write" % output)
    folder = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(folder):
        raise Failure("%s: no such folder for the output" % folder)
    if os.path.exists(output) and os.path.samefile(source, output):
        raise Failure("the output would overwrite the input")


def stabilize(args):
    check_paths(args.input, args.output)
    # Written next to the output, then renamed: a failed or interrupted run
    # leaves no half file under the output's name.
    stem = os.path.splitext(args.output)[0]
    stabilized, remuxed = stem + ".stabilizing.mp4", stem + ".remuxing.mp4"
    try:
        job = FileToFile(args.input, stabilized, args.properties)
        duration, priming = job.run()
        problem = with_metadata(args.input, stabilized, remuxed, priming)
        if problem is None:
            os.replace(remuxed, args.output)
        else:
            late = (", and the re-encoded sound starts %.0f ms late"
                    % (1000 * priming)) if priming else ""
            job.note("%s: the creation time and the place are not kept%s"
                     % (problem, late))
            os.replace(stabilized, args.output)
        job.progress.done(job.frames, duration, args.output)
    finally:
        for path in (stabilized, remuxed):
            if os.path.exists(path):
                os.remove(path)


def main():
    parser = argparse.ArgumentParser(
        prog="file-to-file",
        description="Stabilize a video file with stableflow into an MP4, "
                    "keeping its sound, orientation and metadata.")
    parser.add_argument("input", help="the video file")
    parser.add_argument("output", help="the MP4 file to write")
    parser.add_argument("properties", nargs="*", default=[],
                        metavar="PROPERTY=VALUE",
                        help="stableflow properties, e.g. k=1.9 window=15")
    args = parser.parse_args()
    try:
        Gst.init(None)
        GstPbutils.pb_utils_init()
        stabilize(args)
    except Failure as err:
        sys.stderr.write("%s: %s\n" % (PROGRAM, err))
        return 130 if isinstance(err, Interrupted) else 1
    except KeyboardInterrupt:
        sys.stderr.write("%s: interrupted\n" % PROGRAM)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
