"""A run spread over processes: each part of :mod:`hrc.parts` on its own Zenoh bus.

``hrc node tree|robot|dialogue`` runs one part (:func:`run_node`); ``hrc run
--transport zenoh`` starts the three on loopback and waits for them
(:func:`run_distributed`).  One node listens (the tree, for ``hrc run``) and
is the hub the others connect to, so every message between two parts
passes one Zenoh router in the order it was sent.

Joining: a node connects, asks ``hrc/join`` which run and protocol version
the tree serves (with a fresh nonce), and stops with one line (exit 2) if
it is not the run it was told or not its version.  The tree's answer is
signed with the run's key over the nonce too, so an answer that is not
signed (a neighbour's, or a replayed one) is ignored and logged, never
believed: a stranger who answers "protocol version 99" first cannot make
a starting node exit.  The tree waits until the robot and the dialogue
have joined (a signed hello over a nonce each, see :mod:`transport.zenoh_bus`), then runs in lock-step.

Trust: every message is signed with the run's key (``HRC_RUN_SECRET`` or
``--secret-file``), so a session that has not got the key cannot speak for
any part: whatever it publishes is refused and logged.  Beyond loopback
use Zenoh's TLS and user/password or access control as well
(``--zenoh-config``, see the README).
"""

from __future__ import annotations

import json
import logging
import os
import re
import secrets
import signal
import socket
import stat
import subprocess
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from dialogue.team import robot_peer
from transport.bus import NoAnswer
from kit.errors import InputError
from transport.lockstep import ClockOwner
from transport.zenoh_bus import (JOIN_KEY, PROTOCOL_VERSION, RefusalLog, ZenohBus, ZenohEndpoints, open_session,
                                  read_envelope, sign, signed)

from .analysis import read_events
from .finish import RunResult, drive, print_summary, start_recording, write_report
from .parts import DialoguePart, RobotPart, TreePart, scene_parts, tree_spec
from .progress import NodeLog, Progress
from .recording.run_recording import RecordingOptions
from .report import Report
from .team import TeamDialoguePart, TeamMind, TeamTreePart, TeamWorldPart, team_robots
from .topics import DIALOGUE, END_TOPIC, MAY_PUBLISH, ROBOT, ROLES, TREE, WORLD, team_policy
SECRET_ENV = "HRC_RUN_SECRET"
log = logging.getLogger(__name__)
_KEY_WORD = re.compile(r"[A-Za-z0-9_-]+")
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
#: wall seconds a node waits to join (or the tree for the others) before it gives up
JOIN_WAIT_S = 30.0
#: wall seconds a follower waits between two messages of the tree before it calls the tree lost
TREE_SILENCE_S = 600.0


@dataclass
class NodeOptions:
    role: str
    run_id: str
    secret: bytes
    endpoints: ZenohEndpoints
    report_dir: str | None = None     # write into this (partial) report folder, made by the launcher
    report_final: str | None = None   # ... whose finished name is this
    out: str | None = None            # or: a report folder of this node's own
    quiet: bool = False
    mic: bool = False
    device: str | None = None
    recogniser: str | None = None
    realtime: bool = False
    dialogue_timeout_s: float = 60.0  # simulated seconds without a dialogue before an issue takes its fallback
    wait_s: float = JOIN_WAIT_S
    #: the tree's run.rrd (the node that writes the report records the run)
    recording: RecordingOptions = field(default_factory=RecordingOptions)
    #: in a team run: which robot this robot node is the controller of (``hrc node robot --name B``)
    name: str | None = None

    @property
    def bus_role(self) -> str:
        """Who this node is on the bus: its role, or a team robot's controller (robot_<name>)."""
        return robot_peer(self.name) if self.role == ROBOT and self.name else self.role


def read_secret(secret_file: str | None) -> bytes:
    """The run's key: a line of text in a file only its owner can read (mode 0600), or ``$HRC_RUN_SECRET``."""
    if secret_file:
        text = _read_key_file(Path(secret_file))
    else:
        text = os.environ.get(SECRET_ENV, "").strip()
    if not text:
        raise InputError(f"no key for this run: give --secret-file FILE or set {SECRET_ENV} (the same on every node of the run)")
    return text.encode()


def _read_key_file(path: Path) -> str:
    flag = f"--secret-file {path}"
    try:
        mode = path.stat().st_mode
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"{flag}: cannot read it ({err.strerror}); give the file with this run's key") from None
    if not stat.S_ISREG(mode):
        raise InputError(f"{flag}: not a file; give the file with this run's key")
    if mode & 0o077:
        raise InputError(f"{flag}: others can read or change it (mode {stat.S_IMODE(mode):04o}); "
                         f"make it yours alone with 'chmod 600 {path}'")
    try:
        return data.decode("utf-8").strip()
    except UnicodeDecodeError:
        raise InputError(f"{flag}: not text; a key is one line of text, e.g. made with "
                         f"'python3 -c \"import secrets; print(secrets.token_hex(16))\" > {path}'") from None


def is_key_word(text: str) -> bool:
    """Whether ``text`` can be one chunk of a Zenoh key expression as a run's name: letters, digits, '-', '_'."""
    return bool(_KEY_WORD.fullmatch(text))


def check_run_id(run_id: str) -> str:
    if not is_key_word(run_id):
        raise InputError(f"--run {run_id!r}: a run id is one word of letters, digits, '-' or '_'")
    return run_id


# -- one node ----------------------------------------------------------------

def connect(options: NodeOptions):
    """Open the session; a node that connects retries until the listener is up or ``wait_s`` is over."""
    deadline = time.monotonic() + options.wait_s
    while True:
        try:
            return open_session(options.endpoints)
        except InputError:
            if options.endpoints.listen or time.monotonic() > deadline:
                raise
            time.sleep(0.2)  # a retry pace, not a correctness wait


def serve_join(session, run_id: str, clock, secret: bytes):
    """The tree answers joining nodes: which run this is, which protocol, what time it is; signed over their nonce."""
    def answer(query) -> None:
        nonce = query.payload.to_bytes().decode(errors="replace")[:64] if query.payload is not None else ""
        reply = sign(secret, {"run": run_id, "version": PROTOCOL_VERSION, "t": clock.now, "nonce": nonce})
        query.reply(JOIN_KEY, json.dumps(reply))

    return session.declare_queryable(JOIN_KEY, answer)


def join(session, options: NodeOptions) -> dict:
    """Ask the tree which run it serves; one line and exit 2 if it is not ours.  Unsigned answers are ignored."""
    import zenoh

    deadline = time.monotonic() + options.wait_s
    where = ", ".join(options.endpoints.listen + options.endpoints.connect)
    ignored = RefusalLog(log, senders=ROLES)
    strangers = 0
    while time.monotonic() < deadline:
        nonce = secrets.token_hex(16)
        # every answer, not only one per key: a stranger's must not hide the tree's
        replies = session.get(JOIN_KEY, payload=nonce, consolidation=zenoh.ConsolidationMode.NONE,
                              timeout=min(2.0, options.wait_s))
        for reply in replies:
            if reply.ok is None:
                continue
            found = _join_answer(reply.ok.payload.to_bytes(), options.secret, nonce)
            if isinstance(found, str):
                strangers += 1
                ignored.refused("unknown sender", f"ignored an answer to the join from {reply.replier_id}: {found}")
                continue
            if found.get("version") != PROTOCOL_VERSION:
                raise InputError(f"{where}: the tree speaks protocol version {found.get('version')!r}, this node "
                                 f"{PROTOCOL_VERSION}; run the same version of hrc on every node")
            if found.get("run") != options.run_id:
                raise InputError(f"--run {options.run_id}: the tree at {where} runs {found.get('run')!r}; "
                                 f"give this node --run {found.get('run')}")
            ignored.close()
            return found
        time.sleep(0.2)
    ignored.close()
    unsigned = (f" ({strangers} answers were ignored: not signed with this run's key, so another run's tree "
                f"or a stranger; give every node the same key)") if strangers else ""
    raise InputError(f"{where}: no tree answered within {options.wait_s:.0f} s{unsigned}; start 'hrc node tree' first, "
                     f"or check the endpoint")


def _join_answer(data: bytes, secret: bytes, nonce: str) -> dict | str:
    """The tree's answer to our join, or why it is not one to believe."""
    try:
        found = read_envelope(data)
    except ValueError as err:
        return str(err)
    if not signed(secret, found):
        return "not signed with this run's key"
    if found.get("nonce") != nonce:
        return "signed, but for another join (a replay)"
    return found


def node_report(options: NodeOptions) -> Report:
    if options.report_dir:
        return Report.existing(options.report_dir, options.report_final)
    return Report(options.out)


def run_node(scenario, options: NodeOptions) -> int:
    """Run one part of ``scenario`` until the run ends; 0 if it completed cleanly."""
    session = connect(options)
    try:
        clock = ClockOwner(realtime=options.realtime)
        if options.role == TREE:
            queryable = serve_join(session, options.run_id, clock, options.secret)
            try:
                return _run_tree(scenario, options, session, clock)
            finally:
                queryable.undeclare()
        found = join(session, options)
        return _run_follower(scenario, options, session, found)
    finally:
        session.close()


def _run_tree(scenario, options: NodeOptions, session, clock: ClockOwner) -> int:
    wall0 = time.perf_counter()
    robots = team_robots(scenario)
    team = len(robots) > 1
    bus = ZenohBus(session, options.run_id, TREE, options.secret, clock, may_publish=policy_of(robots))
    if team:
        tree = TeamTreePart(scenario, bus, clock, robots, dialogue_timeout_s=options.dialogue_timeout_s)
        others = {WORLD, *map(robot_peer, robots), DIALOGUE}
    else:
        tree = TreePart(scenario, bus, clock, dialogue_timeout_s=options.dialogue_timeout_s)
        others = {ROBOT, DIALOGUE}
    bus.join()
    Progress(bus, clock, enabled=not options.quiet).line(
        f"scenario {scenario.name}: run {options.run_id}, {options.endpoints.describe()}; "
        f"waiting for {' and '.join(sorted(others))}")
    try:
        bus.spin_until(lambda: others <= bus.peers, options.wait_s,
                       waiting_for=lambda: " and ".join(sorted(others - bus.peers)) + " to join")
    except NoAnswer as err:
        start = "hrc node world|robot --name N|dialogue" if team else "hrc node robot|dialogue"
        raise InputError(f"run {options.run_id}: {err}; start them with '{start} --connect ...'") from None
    report = node_report(options)
    report.keep_media(bus)
    recording = start_recording(report, options.recording, bus, scenario) if options.recording.enabled else None
    with _removed_if_stopped(report, options):
        try:
            drive(tree)
        finally:
            recorded = {"recording": recording.close()} if recording else {}
        summary = write_report(report, scenario, tree, bus.messages, time.perf_counter() - wall0, recorded)
    bus.close()
    if not options.report_dir:  # on its own (not under 'hrc run', which finishes and prints the report)
        report.finish()
        if not options.quiet:
            print_summary(summary)
    return 0 if summary["completed"] and summary["constraint_violations"] == 0 else 1


def _run_follower(scenario, options: NodeOptions, session, found: dict) -> int:
    # the robot's snapshots go to the report on the media channel; the dialogue renders its audio into
    # a folder of its own (or the launcher's) and sends it on too
    report = None if options.role in (ROBOT, WORLD) else node_report(options)
    with _removed_if_stopped(report, options):
        return _follow(scenario, options, session, found, report)


@contextmanager
def _removed_if_stopped(report: Report | None, options: NodeOptions):
    """A node's own report folder (--out) is removed if the node is stopped; the launcher's is the launcher's."""
    try:
        yield
    except KeyboardInterrupt as stop:
        if report is not None and not options.report_dir:
            report.discard()
            stop.add_note(f"the {options.role} node's unfinished report {report.path} was removed")
        raise


def policy_of(robots: list[str]):
    """Who may publish what: a team's roles besides the one robot's."""
    return team_policy(robots) if len(robots) > 1 else MAY_PUBLISH


def check_node(scenario, role: str, name: str | None, mic: bool = False) -> None:
    """Refuse, before any wait, a node that is no part of this scenario's run (one line, exit 2)."""
    robots = team_robots(scenario)
    if len(robots) < 2:
        if name:
            raise InputError(f"--name {name}: {scenario.path} has one robot; --name picks a robot of a team")
        if role == WORLD:
            raise InputError(f"hrc node world: {scenario.path} has one robot, whose node holds its world; run 'hrc node robot'")
        return
    if role == ROBOT and name not in robots:
        given = f"--name {name}: no such robot" if name else "no --name"
        raise InputError(f"{given} in {scenario.path}; a team's robot node is one of its robots: "
                         f"{', '.join(f'--name {r}' for r in robots)}")
    if mic:
        raise InputError(f"{scenario.path}: a team run takes its answers from the scenario; --mic is for one robot")


def follower_part(scenario, options: NodeOptions, bus, report: Report | None):
    """The part a follower node runs: the robot or the dialogue; in a team the world, a robot's controller or the dialogue."""
    robots = team_robots(scenario)
    if len(robots) < 2:
        if options.role == ROBOT:
            return RobotPart(scenario, bus)
        return DialoguePart(scenario, bus, report, mic=options.mic, device=options.device, recogniser=options.recogniser)
    if options.role == WORLD:
        return TeamWorldPart(scenario, bus)
    if options.role == ROBOT:
        return TeamMind(bus, options.name, [leaf.name for leaf in tree_spec(scenario, scene_parts(scenario)).root.leaves()])
    return TeamDialoguePart(scenario, bus, report, robots, recogniser=options.recogniser)


def _follow(scenario, options: NodeOptions, session, found: dict, report: Report | None) -> int:
    # a follower reads only what it handles; the tree takes all and records the run
    bus = ZenohBus(session, options.run_id, options.bus_role, options.secret, may_publish=policy_of(team_robots(scenario)),
                   takes_all=False)
    part = follower_part(scenario, options, bus, report)
    bus.clock = part.clock  # messages carry the time this part has been told
    NodeLog(bus, options.bus_role, part.clock, enabled=not options.quiet).connected(options.run_id, options.endpoints.describe())
    bus.join()
    part.clock.advance_to(float(found.get("t", 0.0)))  # a node that joins late starts at the run's time
    ended = []
    bus.subscribe(END_TOPIC, lambda message: ended.append(message.payload))
    try:
        bus.spin_until(lambda: bool(ended), TREE_SILENCE_S, waiting_for="the run to end", peer=TREE)
    except NoAnswer as err:
        print(f"hrc node {options.bus_role}: {err}", file=sys.stderr)
        return 1
    finally:
        part.close()
    try:  # stay until the tree has its answer and leaves (bounded)
        bus.spin_until(lambda: TREE in bus.lost, 10.0, waiting_for="the tree to leave")
    except NoAnswer:
        pass
    finally:
        bus.close()
    if report is not None and not options.report_dir:
        report.finish()  # the dialogue's own folder: its audio
    return 0


# -- three nodes on loopback -----------------------------------------------------

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def node_command(role: str, scenario_path, run_id: str, endpoint: str, report: Report, quiet: bool, extra=()) -> list[str]:
    """The command line of one node of a run on loopback (the launcher's --quiet silences the followers too)."""
    side = ["--listen", endpoint] if role == TREE else ["--connect", endpoint]
    command = [sys.executable, "-m", "hrc.cli", "node", role, str(scenario_path), "--run", run_id, *side,
               "--report-dir", str(report.path), "--report-final", str(report.final), *extra]
    return command + (["--quiet"] if quiet else [])


def run_nodes(scenario) -> dict[str, tuple[str, list[str]]]:
    """The processes of a run on loopback, each its node's role and flags: tree, robot, dialogue; a team's
    tree, world, one controller per robot (robot_<name>: ``hrc node robot --name <name>``) and dialogue."""
    robots = team_robots(scenario)
    if len(robots) < 2:
        return {role: (role, []) for role in ROLES}
    return {TREE: (TREE, []), WORLD: (WORLD, []), **{robot_peer(name): (ROBOT, ["--name", name]) for name in robots},
            DIALOGUE: (DIALOGUE, [])}


def run_distributed(scenario, options):
    """``hrc run --transport zenoh``: tree, robot and dialogue as three processes on loopback (a team: see run_nodes)."""
    if not is_key_word(scenario.name):  # the run's id is made from it: say so here, not as a --run the user never gave
        raise InputError(f"{scenario.path}: name {scenario.name!r} (its name: field, or the file's name without one): "
                         "over Zenoh the name is part of every key of the run; give a name: of letters, digits, '-' or '_'")
    report = Report(options.out, options.runs_dir)
    run_id = f"{scenario.name}-{secrets.token_hex(3)}"
    env = {**os.environ, SECRET_ENV: secrets.token_hex(16), "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    extra = ["--realtime"] if options.paced else []
    if options.mic:
        extra += ["--mic"] + (["--device", str(options.device)] if options.device is not None else [])
    if options.recogniser:
        extra += ["--recogniser", options.recogniser]
    for flag, path in (("--faults", scenario.faults), ("--dialogues", scenario.dialogues)):
        extra += [flag, str(path)] if path else []
    extra += recording_flags(options.recording)
    nodes = run_nodes(scenario)
    processes = {}
    try:
        endpoint = options.listen or f"tcp/127.0.0.1:{free_port()}"
        logs = {node: report.file(f"logs/{node}.log") for node in nodes}
        logs[TREE].parent.mkdir(exist_ok=True)
        for node, (role, node_flags) in nodes.items():
            with logs[node].open("w") as log:  # each node's stderr, kept in the report
                processes[node] = subprocess.Popen(
                    node_command(role, scenario.path, run_id, endpoint, report, options.quiet, [*node_flags, *extra]), env=env,
                    stdout=(None if not options.quiet else subprocess.DEVNULL) if role == TREE else log, stderr=log,
                    preexec_fn=_stop_with_parent)
        tree_rc = processes[TREE].wait()
        for node in nodes:
            if node != TREE:
                _finish(processes[node])
        errors = {node: logs[node].read_text(errors="replace") for node in nodes}
    except BaseException as err:
        for process in processes.values():
            _stop(process)
        report.discard()
        if isinstance(err, KeyboardInterrupt):  # Ctrl-C or SIGTERM to this launcher (hrc.stopping)
            err.add_note(f"the {len(processes)} node processes were stopped and the unfinished report "
                         f"{report.path} removed")
        raise
    summary_file = report.file("summary.json")
    if tree_rc == 2 or not summary_file.is_file():
        report.discard()
        reason = next((line for node in nodes for line in errors.get(node, "").splitlines() if line.startswith("hrc")), None)
        raise InputError(reason.removeprefix("hrc: ") if reason else f"the tree stopped (exit {tree_rc}) without a report: "
                         f"{errors.get(TREE, '').strip().splitlines()[-1:] or ['no message']}")
    summary = json.loads(summary_file.read_text())
    final = report.finish()
    return RunResult(summary, final, read_events(final / "events.jsonl"))


def _stop_with_parent() -> None:
    """In a node, before it starts: Linux sends it SIGTERM if the launcher dies, even by SIGKILL (no orphans)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: a launcher stopped by SIGTERM still stops its nodes itself


def recording_flags(recording: RecordingOptions) -> list[str]:
    """What the tree node is told of the launcher's recording (only the tree records; the others ignore it)."""
    if not recording.enabled:
        return ["--no-record"]
    return ["--camera-hz", f"{recording.camera_hz:g}"] + (["--live-url", recording.live_url] if recording.live_url else [])


def _finish(process, timeout_s: float = 30.0) -> None:
    """Wait a bounded time for a node to end; stop it if it does not."""
    try:
        process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        _stop(process)


def _stop(process) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
