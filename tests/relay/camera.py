#!/usr/bin/python3
"""A test camera: an RTSP server on loopback serving, at each path it is
given, shaky H.264 with AAC sound.

The picture is a pinwheel shaken by this project's `shake` element (known,
seeded jitter, no rotation, so that phase correlation measures it), with a
square in its left part that turns from black to white or back at every
whole second; the sound has a tick at every whole second.  A client that
finds the square's turns and the ticks on its own clock can tell how far
picture and sound are apart.

Usage: camera.py [--size WxH] PORT PATH [PATH ...]   (PORT 0: any free port)
Prints the port it listens on, then serves until its stdin closes.  The
picture is 320x240 unless --size says otherwise; the marker scales with its
width.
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


def launch(seed, width, height):
    x, y, side = (v * width // 320 for v in MARKER)
    return (
        "( compositor name=mix background=black "
        "sink_1::xpos=%d sink_1::ypos=%d sink_1::width=%d sink_1::height=%d "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 "
        "! shake seed=%d translation=4 rotation=0 "
        "! videoconvert ! video/x-raw,format=I420 "
        # One slice a frame (threads=1), as most cameras send: ffmpeg
        # decodes x264's sliced frames wrong over RTSP.
        "! x264enc tune=zerolatency speed-preset=ultrafast key-int-max=15 "
        "threads=1 bitrate=%d ! rtph264pay name=pay0 pt=96 config-interval=-1 "
        "videotestsrc is-live=true pattern=pinwheel "
        "! video/x-raw,width=%d,height=%d,framerate=%d/1 ! mix.sink_0 "
        "videotestsrc is-live=true pattern=blink "
        "! video/x-raw,width=%d,height=%d,framerate=1/1 ! mix.sink_1 "
        "audiotestsrc is-live=true wave=ticks freq=%d "
        "sine-periods-per-tick=40 "
        "tick-interval=1000000000 ! audio/x-raw,rate=48000,channels=1 "
        "! audioconvert ! %s ! rtpmp4gpay name=pay1 pt=97 )"
        % (x, y, side, side, width, height, FPS, seed,
           # 1 Mbit/s at 320x240, as much a pixel at other sizes
           1000 * width * height // (320 * 240), width, height, FPS,
           side, side, TICK_HZ, aac_encoder()))


def main():
    p = argparse.ArgumentParser(description="A shaky test camera on RTSP.")
    p.add_argument("--size", default="320x240")
    p.add_argument("port")
    p.add_argument("paths", nargs="+")
    args = p.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    Gst.init(None)
    server = GstRtspServer.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(args.port)
    mounts = server.get_mount_points()
    for seed, path in enumerate(args.paths, 5):
        factory = GstRtspServer.RTSPMediaFactory()
        factory.set_launch(launch(seed, width, height))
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
