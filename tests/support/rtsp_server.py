#!/usr/bin/python3
"""A real RTSP server for the camera tests (GStreamer's gst-rtsp-server, Debian packages
gir1.2-gst-rtsp-server-1.0, gstreamer1.0-plugins-good, python3-gi).

  rtsp_server.py --frames N [--width W --height H --fps F] [--port 0]

Serves rtsp://127.0.0.1:PORT/cam: a live JPEG-over-RTP stream of N frames of a moving test
pattern, then end of stream. Prints "ready PORT" on stdout once it listens; exits on SIGINT/SIGTERM.
Exit status 3 when GStreamer or its RTSP server is not installed (tests skip).
"""
import argparse
import signal
import socket
import sys

try:
    import gi
    gi.require_version("Gst", "1.0")
    gi.require_version("GstRtspServer", "1.0")
    from gi.repository import GLib, Gst, GstRtspServer
except (ImportError, ValueError) as e:
    print(f"rtsp_server: GStreamer RTSP server not available: {e}", file=sys.stderr)
    sys.exit(3)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--fps", type=int, default=30)
    ap.add_argument("--port", type=int, default=0)
    a = ap.parse_args()
    Gst.init(None)
    port = a.port or free_port()
    server = GstRtspServer.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(str(port))
    factory = GstRtspServer.RTSPMediaFactory()
    factory.set_launch(
        f"( videotestsrc is-live=true pattern=ball num-buffers={a.frames} ! "
        f"video/x-raw,format=I420,width={a.width},height={a.height},framerate={a.fps}/1 ! "
        "jpegenc quality=85 ! rtpjpegpay name=pay0 pt=26 )")
    factory.set_shared(True)
    server.get_mount_points().add_factory("/cam", factory)
    if server.attach(None) == 0:
        print(f"rtsp_server: cannot listen on 127.0.0.1:{port}", file=sys.stderr)
        sys.exit(1)
    loop = GLib.MainLoop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        GLib.unix_signal_add(GLib.PRIORITY_DEFAULT, sig, loop.quit)
    print(f"ready {port}", flush=True)
    loop.run()


if __name__ == "__main__":
    main()
