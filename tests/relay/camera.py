#!/usr/bin/python3
"""A test camera: an RTSP server on loopback serving, at each path it is
given, shaky H.264 with AAC sound.

The picture is a pinwheel shaken by this project's `shake` element (known,
seeded jitter, no rotation, so that phase correlation measures it), with a
square in its left part that turns from black to white or back at every
whole second; the sound has a tick at every whole second.  A client that
finds the square's turns and the ticks on its own clock can tell how far
picture and sound are apart.

Usage: camera.py PORT PATH [PATH ...]   (PORT 0: any free port)
Prints the port it listens on, then serves until its stdin closes.
"""
import sys

import gi

gi.require_version("Gst", "1.0")
gi.require_version("GstRtspServer", "1.0")
from gi.repository import GLib, Gst, GstRtspServer  # noqa: E402

WIDTH, HEIGHT, FPS = 320, 240, 30
# The marker square, in the scene (so that it shakes with it).
MARKER = (16, 88, 64)       # x, y, side
TICK_HZ = 2000


def aac_encoder():
    for name in ("voaacenc", "avenc_aac"):
        if Gst.ElementFactory.find(name):
            return name
    raise SystemExit("camera: no AAC encoder (voaacenc, avenc_aac)")


def launch(seed):
    x, y, side = MARKER
    return (
        "( compositor name=mix background=black "
        "sink_1::xpos=%d sink_1::ypos=%d sink_1::width=%d sink_1::height=%d "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 "
        "! shake seed=%d translation=4 rotation=0 "
        "! videoconvert ! video/x-raw,format=I420 "
        # One slice a frame (threads=1), as most cameras send: ffmpeg
        # decodes x264's sliced frames wrong over RTSP.
        "! x264enc tune=zerolatency speed-preset=ultrafast key-int-max=15 "
        "threads=1 bitrate=1000 ! rtph264pay name=pay0 pt=96 config-interval=-1 "
        "videotestsrc is-live=true pattern=pinwheel "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 ! mix.sink_0 "
        "videotestsrc is-live=true pattern=blink "
        "! video/x-raw,width=%d,height=%d,framerate=1/1 ! mix.sink_1 "
        "audiotestsrc is-live=true wave=ticks freq=%d sine-periods-per-tick=40 "
        "tick-interval=1000000000 ! audio/x-raw,rate=48000,channels=1 "
        "! audioconvert ! %s ! rtpmp4gpay name=pay1 pt=97 )"
        % (x, y, side, side, WIDTH, HEIGHT, FPS, seed, WIDTH, HEIGHT, FPS,
           side, side, TICK_HZ, aac_encoder()))


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    Gst.init(None)
    server = GstRtspServer.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(sys.argv[1])
    mounts = server.get_mount_points()
    for seed, path in enumerate(sys.argv[2:], 5):
        factory = GstRtspServer.RTSPMediaFactory()
        factory.set_launch(launch(seed))
        # One stream however many clients: the relay and a test's direct
        # client see the same frames.
        factory.set_shared(True)
        mounts.add_factory("/" + path, factory)
    if server.attach(None) == 0:
        raise SystemExit("camera: cannot listen on port %s" % sys.argv[1])
    print(server.get_bound_port(), flush=True)
    loop = GLib.MainLoop()
    # The test closed our stdin or died: a camera must not outlive it.
    GLib.io_add_watch(GLib.IOChannel.unix_new(0), GLib.PRIORITY_DEFAULT,
                      GLib.IOCondition.IN | GLib.IOCondition.HUP,
                      lambda *a: loop.quit())
    loop.run()


if __name__ == "__main__":
    main()
