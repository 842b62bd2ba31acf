#!/usr/bin/python3
"""A test camera: an RTSP server on loopback serving, at each path it is
given, shaky H.264 with AAC sound.

The picture is a pinwheel shaken by this project's `shake` element (known,
seeded jitter, no rotation, so that phase correlation measures it), with a
square in its left part that turns from black to white or back at every
whole second; the sound has a tick at every whole second.  A client that
finds the square's turns and the ticks on its own clock can tell how far
picture and sound are apart.

Usage: camera.py [--size WxH] [--recorded FILE] PORT PATH [PATH ...]
       camera.py [--size WxH] --record FILE [--seconds S]
(PORT 0: any free port.)  Prints the port it listens on, then serves until
its stdin closes.  The picture is 320x240 unless --size says otherwise; the
marker scales with its width.  --record writes the same picture and sound
to an MP4 once; --recorded serves that file (every path the same stream)
without encoding, for a benchmark in which the cameras must not take the
cores of the box under test.
"""
import argparse

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer  # noqa: E402

FPS = 30
# The marker square at 320x240, in the scene (so that it shakes with it).
MARKER = (16, 88, 64)       # x, y, side
TICK_HZ = 2000


def aac_encoder():
    for name in ("voaacenc", "avenc_aac"):
        if Gst.ElementFactory.find(name):
            return name
    raise SystemExit("camera: no AAC encoder (voaacenc, avenc_aac)")


def scene(seed, width, height, live, frames=-1):
    """The shaken picture and its ticks, H.264 as pay0's input and AAC as
    pay1's (left as `video.` and `sound.` for the caller to finish)."""
    x, y, side = (v * width // 320 for v in MARKER)
    # Recorded, the sources run as fast as the encoder and stop after
    # `frames` (the marker and the ticks last as long).
    live_src = "is-live=true" if live else "num-buffers=%d" % frames
    blink = "is-live=true" if live else "num-buffers=%d" % -(-frames // FPS)
    sound = ("is-live=true" if live else
             "num-buffers=%d samplesperbuffer=%d" % (frames, 48000 // FPS))
    return (
        "compositor name=mix background=black "
        "sink_1::xpos=%d sink_1::ypos=%d sink_1::width=%d sink_1::height=%d "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 "
        "! shake seed=%d translation=4 rotation=0 "
        "! videoconvert ! video/x-raw,format=I420 "
        # One slice a frame (threads=1), as most cameras send: ffmpeg
        # decodes x264's sliced frames wrong over RTSP.
        "! x264enc tune=zerolatency speed-preset=ultrafast key-int-max=15 "
        "threads=1 bitrate=%d ! h264parse name=video "
        "videotestsrc %s pattern=pinwheel "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 ! mix.sink_0 "
        "videotestsrc %s pattern=blink "
        "! video/x-raw,width=%d,height=%d,framerate=1/1 ! mix.sink_1 "
        "audiotestsrc %s wave=ticks freq=%d "
        "sine-periods-per-tick=40 "
        "tick-interval=1000000000 ! audio/x-raw,rate=48000,channels=1 "
        "! audioconvert ! %s ! aacparse name=sound "
        % (x, y, side, side, width, height, FPS, seed,
           # 1 Mbit/s at 320x240, as much a pixel at other sizes
           1000 * width * height // (320 * 240), live_src, width, height,
           FPS, blink, side, side, sound, TICK_HZ, aac_encoder()))


PAYLOADERS = ("video. ! rtph264pay name=pay0 pt=96 config-interval=-1 "
              "sound. ! rtpmp4gpay name=pay1 pt=97")


def launch(seed, width, height):
    return "( %s %s )" % (scene(seed, width, height, True), PAYLOADERS)


def record(path, seconds, width, height, seed=5):
    """The camera's picture and sound for `seconds`, into an MP4 at
    `path`: served by --recorded, it costs the camera process no encoding,
    as a camera that encodes in hardware costs the box it serves."""
    pipeline = Gst.parse_launch(
        "%s mp4mux name=mux ! filesink location=%s "
        "video. ! queue ! mux. sound. ! queue ! mux."
        % (scene(seed, width, height, False, int(seconds * FPS)), path))
    pipeline.set_state(Gst.State.PLAYING)
    msg = pipeline.get_bus().timed_pop_filtered(
        Gst.CLOCK_TIME_NONE, Gst.MessageType.EOS | Gst.MessageType.ERROR)
    pipeline.set_state(Gst.State.NULL)
    if msg.type == Gst.MessageType.ERROR:
        raise SystemExit("camera: recording failed: %s"
                         % msg.parse_error()[0].message)


def playback(path):
    """A recorded camera: its file played at its own pace (the server's
    sinks keep to the clock), paid for by parsing alone."""
    # The idle live source makes the media live, as a camera's is: the
    # server then neither seeks the shared stream back to its start for
    # each new client nor holds it for them.
    return ("( filesrc location=%s ! qtdemux name=demux "
            "demux.video_0 ! queue ! h264parse name=video "
            "demux.audio_0 ! queue ! aacparse name=sound %s "
            "videotestsrc is-live=true pattern=black "
            "! video/x-raw,width=16,height=16,framerate=1/1 "
            "! fakesink sync=false async=false )"
            % (path, PAYLOADERS))


def main():
    p = argparse.ArgumentParser(description="A shaky test camera on RTSP.")
    p.add_argument("--size", default="320x240")
    p.add_argument("--recorded", metavar="FILE",
                   help="serve this recording (made with --record) at "
                   "every path instead of the live picture")
    p.add_argument("--record", metavar="FILE",
                   help="record --seconds of the picture and sound into "
                   "FILE and exit")
    p.add_argument("--seconds", type=float, default=80.0)
    p.add_argument("port", nargs="?")
    p.add_argument("paths", nargs="*")
    args = p.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    Gst.init(None)
    if args.record:
        record(args.record, args.seconds, width, height)
        return
    if args.port is None or not args.paths:
        p.error("PORT and at least one PATH are needed")
    server = GstRtspServer.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(args.port)
    mounts = server.get_mount_points()
    for seed, path in enumerate(args.paths, 5):
        factory = GstRtspServer.RTSPMediaFactory()
        factory.set_launch(playback(args.recorded) if args.recorded
                           else launch(seed, width, height))
        # One stream however many clients: the relay and a test's direct
        # client see the same frames.
        factory.set_shared(True)
        mounts.add_factory("/" + path, factory)
    if server.attach(None) == 0:
        raise SystemExit("camera: cannot listen on port %s" % args.port)
    print(server.get_bound_port(), flush=True)
    loop = GLib.MainLoop()
    # The test closed our stdin or died: a camera must not outlive it.
    GLib.io_add_watch(GLib.IOChannel.unix_new(0), GLib.PRIORITY_DEFAULT,
                      GLib.IOCondition.IN | GLib.IOCondition.HUP,
                      lambda *a: loop.quit())
    loop.run()


if __name__ == "__main__":
    main()
