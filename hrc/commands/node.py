"""``hrc node tree|robot|dialogue``: one part of a run, in its own process, over Zenoh."""

from __future__ import annotations

import argparse
import sys

from kit.errors import InputError
from transport.zenoh_bus import ZenohEndpoints
from hrc.commands import options
from hrc.commands.asr import add_recogniser_option
from hrc.commands.run import add_extension_options, keep_viewing, live_viewer
from hrc.commands.view import add_viewer_ports
from hrc.recording.run_recording import RecordingOptions


def register(commands) -> None:
    from hrc.distributed import DEFAULT_ENDPOINT, JOIN_WAIT_S, SECRET_ENV

    node = commands.add_parser(
        "node", help="run one part of a scenario (tree, robot or dialogue) in this process, over Zenoh",
        description="Runs one part of a run and connects it to the others over Zenoh. One node listens (usually "
        "the tree) and the others connect to it; all must be given the same --run id and the same key "
        f"(--secret-file, or the {SECRET_ENV} environment variable). Multicast scouting is off: endpoints are "
        "explicit, loopback unless you say otherwise.",
        epilog="e.g. on the robot's machine: hrc node tree --listen tcp/0.0.0.0:7447 --run r1 & "
        "hrc node robot --connect tcp/127.0.0.1:7447 --run r1; on the laptop: "
        "hrc node dialogue --connect tcp/ROBOT_HOST:7447 --run r1 --mic. A team (paper_team): hrc node tree paper_team "
        "--run r2 & hrc node world paper_team --run r2 & hrc node robot paper_team --name A --run r2 & "
        "hrc node robot paper_team --name B --run r2 & hrc node dialogue paper_team --run r2",
    )
    node.add_argument("role", choices=["tree", "robot", "world", "dialogue"],
                      help="which part of the run this process is (a team run: tree, world, one robot per --name, dialogue)")
    node.add_argument("scenario", nargs="?", help="scenario YAML file or shipped name (default: paper); the same on every node")
    node.add_argument("--run", required=True, metavar="ID", help="the run's id: every key is under hrc/ID/")
    side = node.add_mutually_exclusive_group()
    side.add_argument("--listen", metavar="ENDPOINT", help=f"listen here and be the hub (the tree's default: {DEFAULT_ENDPOINT})")
    side.add_argument("--connect", metavar="ENDPOINT", help=f"connect to the hub here (the others' default: {DEFAULT_ENDPOINT})")
    node.add_argument("--secret-file", metavar="FILE", help=f"the run's key (default: ${SECRET_ENV})")
    node.add_argument("--zenoh-config", metavar="FILE", help="a Zenoh JSON5 config to start from (TLS, user/password, access control)")
    node.add_argument("--out", metavar="DIR", help="this node's report folder: the tree's holds the whole report (summary, "
                      "transcript, events, snapshots, audio, run.rrd); the dialogue keeps its own audio there too")
    node.add_argument("--report-dir", help=argparse.SUPPRESS)  # the launcher's report folder ('hrc run --transport zenoh')
    node.add_argument("--report-final", help=argparse.SUPPRESS)
    node.add_argument("--wait", type=options.WAIT_S.argtype, default=JOIN_WAIT_S, metavar="S",
                      help=f"seconds to wait for the hub / the other parts to join (default {JOIN_WAIT_S:.0f})")
    node.add_argument("--dialogue-timeout", type=options.DIALOGUE_TIMEOUT_S.argtype, default=60.0, metavar="S",
                      help="tree: simulated seconds an issue waits for a lost dialogue before it takes its fallback (default 60)")
    node.add_argument("--name", metavar="ROBOT", help="robot, in a team run: which robot of the scene this process controls "
                      "(its bids, claims and every command to its arm; the world node holds its body)")
    node.add_argument("--mic", action="store_true", help="dialogue: answer at the microphone")
    node.add_argument("--device", help="dialogue: sound device for --mic")
    add_recogniser_option(node)
    add_extension_options(node)
    node.add_argument("--realtime", action="store_true", help="tree: simulated time no faster than the wall clock (on with --mic)")
    node.add_argument("--quiet", action="store_true", help="no progress lines (each node says when it joins and at each "
                      "fault, dialogue and resolution)")
    node.add_argument("--no-record", action="store_true", help="tree: no run.rrd in the report")
    node.add_argument("--camera-hz", type=float, default=RecordingOptions.camera_hz, metavar="HZ",
                      help=f"tree: camera frames recorded per simulated second, each camera (default {RecordingOptions.camera_hz:g})")
    node.add_argument("--live-url", help=argparse.SUPPRESS)  # the launcher's viewer ('hrc run --transport zenoh --view')
    node.add_argument("--view", action="store_true",
                      help="tree: watch the run live: serve it to the Rerun web viewer on 127.0.0.1 and print the URL "
                      "(after the run the viewer stays up until Ctrl-C)")
    add_viewer_ports(node)
    node.set_defaults(func=node_command)


def node_command(args) -> int:
    from hrc.commands.run import resolve_scenario
    from hrc.distributed import DEFAULT_ENDPOINT, NodeOptions, check_node, check_run_id, read_secret, run_node

    scenario = resolve_scenario(args.scenario, args.faults, args.dialogues)
    check_node(scenario, args.role, robot_name(args), mic=args.mic)
    if args.out:
        from hrc.report import Report

        Report.check_out(args.out)  # before the wait for the other nodes, not after
    listen = args.listen or (DEFAULT_ENDPOINT if args.role == "tree" and not args.connect else None)
    endpoints = ZenohEndpoints(listen=[listen] if listen else [], connect=[] if listen else [args.connect or DEFAULT_ENDPOINT],
                               config_file=args.zenoh_config)
    options = NodeOptions(role=args.role, run_id=check_run_id(args.run), secret=read_secret(args.secret_file),
                          endpoints=endpoints, report_dir=args.report_dir, report_final=args.report_final, out=args.out,
                          quiet=args.quiet, mic=args.mic, device=args.device, recogniser=args.recogniser, realtime=args.realtime or args.mic,
                          dialogue_timeout_s=args.dialogue_timeout, wait_s=args.wait,
                          recording=recording_options(args), name=robot_name(args))
    with live_viewer(args, sys.stdout) as viewer:
        if viewer:
            options.recording.live_url = viewer.grpc_url
        code = run_node(scenario, options)
        keep_viewing(viewer, sys.stdout)
    return code


def robot_name(args) -> str | None:
    from kit.errors import InputError

    if args.name is not None and args.role != "robot":
        raise InputError(f"--name {args.name}: only a robot node is one robot of a team; the {args.role} node serves them all")
    return args.name


def recording_options(args) -> RecordingOptions:
    if args.view and args.role != "tree":
        raise InputError(f"--view: the tree records the run, not the {args.role}; give --view to 'hrc node tree'")
    if args.view and args.no_record:
        raise InputError("--view and --no-record: the viewer shows the recording; leave out one of them")
    if args.view and args.live_url:
        raise InputError("--view: this node already streams to the launcher's viewer (--live-url); leave out one of them")
    recording = RecordingOptions(enabled=args.role == "tree" and not args.no_record, camera_hz=args.camera_hz,
                                 live_url=args.live_url).check()
    if recording.enabled:
        from hrc.recording import rerun_module

        rerun_module()  # before the node joins: a missing Rerun is one line
    return recording
