"""``hrc view REPORT_DIR``: a finished run's recording (run.rrd) in the Rerun viewer."""

from __future__ import annotations

import os
import subprocess

from kit.errors import InputError


def register(commands) -> None:
    view = commands.add_parser(
        "view", help="open a run's recording (REPORT_DIR/run.rrd) in the Rerun viewer",
        description="Checks the recording with 'rerun rrd verify', then serves it to the Rerun web viewer on "
        "localhost and prints the URL to open (works headless: open it from a browser on this machine or "
        "through an SSH tunnel). Ctrl-C stops the viewer. --native opens Rerun's desktop viewer instead.",
        epilog="example: hrc view runs/20261215-214500",
    )
    view.add_argument("report", metavar="REPORT_DIR", help="a report folder of 'hrc run' (or a .rrd file)")
    add_viewer_ports(view)
    view.add_argument("--native", action="store_true", help="open Rerun's desktop viewer (needs a display)")
    view.set_defaults(func=view_command)


def add_viewer_ports(parser) -> None:
    from hrc.recording.viewer import DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT

    parser.add_argument("--web-port", type=int, default=DEFAULT_WEB_PORT, metavar="PORT",
                        help=f"port of the web viewer on 127.0.0.1 (default {DEFAULT_WEB_PORT})")
    parser.add_argument("--grpc-port", type=int, default=DEFAULT_GRPC_PORT, metavar="PORT",
                        help=f"port the recording is served on to the viewer (default {DEFAULT_GRPC_PORT})")


def view_command(args) -> int:
    from hrc.recording import rerun_program
    from hrc.recording.viewer import WebViewer, disable_analytics, recording_in

    recording = recording_in(args.report)
    if args.native:
        if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
            raise InputError("--native: no display here (DISPLAY is not set); leave out --native to use the web viewer")
        disable_analytics()
        return subprocess.run([rerun_program(), str(recording)]).returncode
    with WebViewer(args.web_port, args.grpc_port, recording) as viewer:
        print(f"viewer: {viewer.url}", flush=True)
        print(f"showing {recording}; Ctrl-C stops the viewer", flush=True)
        viewer.wait()
    return 0
