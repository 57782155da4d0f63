"""``hrc run``: the paper's scenario (or another) end to end, by voice."""

from __future__ import annotations

import json
import os
import sys
from contextlib import contextmanager

from kit.errors import InputError
from hrc.commands import options
from hrc.commands.asr import add_recogniser_option
from hrc.commands.view import add_viewer_ports
from hrc.finish import print_summary
from hrc.recording.run_recording import RecordingOptions
from hrc.scenario import DEFAULT_SCENARIO, SCENARIOS, load_scenario


#: what ``hrc run`` exits with
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_NOT_AS_EXPECTED = 0, 1, 2, 3
EXIT_CODES = ("exit status: 0 the task completed with no constraint broken and no dialogue failed (and the scenario's "
              "expect, if any, was met); 1 it did not; 2 bad input; 3 the scenario's expect was not met "
              "(with or without --json)")


def register(commands) -> None:
    run = commands.add_parser(
        "run", help="run a scenario end to end: tree, PR2 world, simulated human, spoken dialogue",
        description="Runs a scenario headless on simulated time. With no SCENARIO it runs the paper's "
        f"({DEFAULT_SCENARIO.relative_to(DEFAULT_SCENARIO.parents[2])}); the human's answers are replayed as audio "
        "through the real recogniser. Each run writes a report folder (events, transcript, timeline.png, "
        "snapshots, audio, summary.json, and run.rrd: the run for the Rerun viewer, see 'hrc view').",
        epilog=f"shipped scenarios: {', '.join(sorted(p.stem for p in SCENARIOS.glob('*.yaml')))}. {EXIT_CODES}",
    )
    run.add_argument("scenario", nargs="?", help="scenario YAML file, or the name of a shipped one (default: paper)")
    run.add_argument("--mic", action="store_true", help="answer at the microphone; prompts play on the speaker")
    run.add_argument("--device", type=options.device, help="sound device for --mic (name or index; see 'hrc talk --list-devices')")
    run.add_argument("--gui", action="store_true", help="open PyBullet's window (needs a display)")
    run.add_argument("--out", metavar="DIR", help="report folder (default runs/<time>/)")
    run.add_argument("--json", action="store_true", help="print only the summary as JSON")
    run.add_argument("--no-timeline", action="store_true",
                     help="no timeline.png in the report (a campaign's runs: it draws the picture for those that fail)")
    add_recogniser_option(run)
    add_extension_options(run)
    run.add_argument("--check", action="store_true", help="check the scenario and everything it names (tree, scene, "
                     "faults, dialogues, answers, voices), print ok and stop: nothing is run or written")
    run.add_argument("--transport", choices=["inprocess", "zenoh"], default="inprocess",
                     help="inprocess: one process, one bus (default); zenoh: tree, robot and dialogue as three "
                     "processes over Zenoh on loopback, in lock-step, with the same report")
    run.add_argument("--listen", metavar="ENDPOINT", help="with --transport zenoh: where the tree listens "
                     "(default: a free port on 127.0.0.1)")
    recording = run.add_argument_group("recording (run.rrd, for the Rerun viewer)")
    recording.add_argument("--view", action="store_true",
                           help="watch the run live: serve it to the Rerun web viewer on 127.0.0.1 and print the URL "
                           "(after the run the viewer stays up until Ctrl-C)")
    add_viewer_ports(recording)
    recording.add_argument("--camera-hz", type=float, default=RecordingOptions.camera_hz, metavar="HZ",
                           help=f"camera frames recorded per simulated second, each camera (default {RecordingOptions.camera_hz:g})")
    recording.add_argument("--no-record", action="store_true",
                           help="no run.rrd (the rest of the report is the same)")
    run.set_defaults(func=run_command)


def add_extension_options(parser) -> None:
    """--faults and --dialogues: fault types and dialogues as data, over the scenario's own."""
    parser.add_argument("--faults", metavar="FILE", help="a faults file declaring the fault types the monitors watch "
                        "for (over the scenario's faults:; default sim/faults.yaml; see docs/formats.md)")
    parser.add_argument("--dialogues", metavar="DIR", help="a folder of dialogue configs, one per issue, over the "
                           "scenario's dialogues:; one that replaces a shipped dialogue is named in a warning")


def resolve_scenario(name: str | None, faults: str | None = None, dialogues: str | None = None, warn=None):
    """The scenario (a file or a shipped name) with --faults / --dialogues applied, its dialogues checked."""
    from pathlib import Path

    from hrc.parts import dialogue_library, replacement_warnings

    if name and not os.path.exists(name) and (SCENARIOS / f"{name}.yaml").is_file():
        name = str(SCENARIOS / f"{name}.yaml")
    if faults is not None and not Path(faults).is_file():
        raise InputError(f"--faults {faults}: no such file; give a faults YAML file (see docs/formats.md)")
    if dialogues is not None and not Path(dialogues).is_dir():
        raise InputError(f"--dialogues {dialogues}: no such folder; give a folder of dialogue configs")
    scenario = load_scenario(name, faults=faults)
    if dialogues is not None:
        scenario.dialogues = Path(dialogues).resolve()
    for line in replacement_warnings(dialogue_library(scenario)):
        if warn:
            warn(line)
    return scenario


def run_command(args) -> int:
    from hrc.run import RunOptions, run_scenario

    scenario = resolve_scenario(args.scenario, args.faults, args.dialogues,
                                warn=lambda line: print(f"hrc: {line}", file=sys.stderr, flush=True))
    if args.gui and not os.environ.get("DISPLAY"):
        raise InputError("--gui: no display here (DISPLAY is not set); run headless without --gui, or under a desktop / xvfb-run")
    if args.gui and args.transport == "zenoh":
        raise InputError("--gui: not with --transport zenoh (the robot runs in its own process); run 'hrc node robot' by hand")
    if args.no_timeline and args.transport == "zenoh":
        raise InputError("--no-timeline: only for a run in one process (over Zenoh the tree's node draws the timeline); "
                         "leave out --no-timeline or --transport zenoh")
    if args.listen and args.transport != "zenoh":
        raise InputError("--listen: only with --transport zenoh (an in-process run listens nowhere); add --transport zenoh "
                         "or leave out --listen")
    recording = RecordingOptions(enabled=not args.no_record, camera_hz=args.camera_hz).check()
    if args.view and args.no_record:
        raise InputError("--view and --no-record: the viewer shows the recording; leave out one of them")
    if args.check:
        print(f"{scenario.path}: ok: tree {scenario.tree.name}, {len(scenario.answers)} fault answers, "
              f"{len(scenario.human)} human rules, faults {scenario.faults or 'sim/faults.yaml'}")
        return 0
    if recording.enabled:
        from hrc.recording import rerun_module

        rerun_module()  # before anything is built: a missing Rerun is one line, not a half-made report
    with live_viewer(args, _notes(args)) as viewer:
        recording.live_url = viewer.grpc_url if viewer else None
        options = RunOptions(mic=args.mic, gui=args.gui, out=args.out, device=args.device, recogniser=args.recogniser,
                             quiet=args.json,
                             transport=args.transport, listen=args.listen, recording=recording, timeline=not args.no_timeline)
        summary = run_scenario(scenario, options).summary
        if args.json:
            print(json.dumps(summary), flush=True)
        else:
            print_summary(summary)
        keep_viewing(viewer, _notes(args))
    return exit_code(summary)


def exit_code(summary: dict) -> int:
    """3 if the scenario's expectations were checked and not met, else 0 for a clean run and 1 for any other."""
    expected = summary.get("expected", {})
    if expected.get("checked") and not expected.get("met"):
        return EXIT_NOT_AS_EXPECTED
    clean = summary["completed"] and summary["constraint_violations"] == 0 and not summary["failures"]
    return EXIT_OK if clean else EXIT_FAILED


def _notes(args):
    """Where lines for the user go: stderr when stdout carries the JSON summary."""
    return sys.stderr if args.json else sys.stdout


@contextmanager
def live_viewer(args, notes):
    """``--view``: the Rerun web viewer the run streams to (None without it), its URL printed; stopped at the end."""
    if not args.view:
        yield None
        return
    from hrc.recording.viewer import WebViewer

    viewer = WebViewer(args.web_port, args.grpc_port).start()
    try:
        print(f"viewer: {viewer.url}  (open it in a browser to watch the run)", file=notes, flush=True)
        yield viewer
    finally:
        viewer.stop()


def keep_viewing(viewer, notes) -> None:
    """After the run the viewer keeps it until Ctrl-C."""
    if viewer:
        print(f"the run is over; the viewer keeps it at {viewer.url} until Ctrl-C", file=notes, flush=True)
        viewer.wait()
