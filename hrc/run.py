"""The wiring of one run, in one place.

A run is three parts (:mod:`hrc.parts`): the task tree, which owns the
run's one simulated clock; the robot (PR2 world, cameras, fault monitors,
simulated human), whose physics follows that clock; and the dialogue
manager, whose words are released on that clock when they are said.  They
talk only through a bus: here one in-process bus, or Zenoh between three
processes (:mod:`hrc.distributed`).  The report is made from the recorded
messages alone (:mod:`hrc.analysis`).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from kit.errors import InputError
from transport.bus import InProcessBus
from transport.lockstep import ClockOwner

from .distributed import run_distributed
from .finish import RunResult, drive, start_recording, write_report
from .parts import DialoguePart, RobotPart, TreePart
from .progress import Progress
from .recording.run_recording import RecordingOptions
from .report import Report
from .scenario import Scenario
from .team import team_robots
from .topics import DIALOGUE, MAY_PUBLISH, ROBOT, TREE


@dataclass
class RunOptions:
    mic: bool = False
    gui: bool = False
    out: str | None = None
    device: str | int | None = None
    #: which yes/no recogniser hears the answers (None: the default, see speech.asr)
    recogniser: str | None = None
    quiet: bool = False
    runs_dir: str = "runs"
    #: stands in for the human at the microphone (tests play answers into the room with it);
    #: called with (the run's microphone listener, the scenario), returns the listener the dialogue uses
    human_at_mic: object = None
    #: "inprocess" (one process, one bus) or "zenoh" (tree, robot and dialogue as three processes)
    transport: str = "inprocess"
    #: with "zenoh": where the tree listens (default: a free port on loopback)
    listen: str | None = None
    #: simulated time no faster than the wall clock (None: only with --mic, where a person answers)
    realtime: bool | None = None
    #: run.rrd for the Rerun viewer, and a live viewer to stream to (in-process runs; not yet over Zenoh)
    recording: RecordingOptions = field(default_factory=RecordingOptions)
    #: draw timeline.png (False: a campaign's run, whose timeline is drawn only if it fails)
    timeline: bool = True

    @property
    def paced(self) -> bool:
        return self.mic if self.realtime is None else self.realtime


class ScenarioRun:
    """Builds every part of one run from a scenario, runs it, writes its report."""

    def __init__(self, scenario: Scenario, options: RunOptions | None = None) -> None:
        self.scenario = scenario
        self.options = options or RunOptions()

    def execute(self) -> RunResult:
        if self.options.transport == "zenoh":
            robots = team_robots(self.scenario)
            if len(robots) > 1 and self.options.mic:
                raise InputError(f"{self.scenario.path}: a team run ({', '.join(robots)}) takes its answers from the scenario; "
                                 "--mic is for one robot")
            return run_distributed(self.scenario, self.options)
        wall0 = time.perf_counter()
        report = Report(self.options.out, self.options.runs_dir)
        try:
            parts = _InProcessParts(self.scenario, self.options, report)
        except BaseException:
            report.discard()  # nothing ran: no report at all
            raise
        try:
            progress = Progress(parts.bus, parts.clock, enabled=not self.options.quiet)
            progress.line(f"scenario {self.scenario.name}: tree {self.scenario.tree.name}, "
                          f"{'microphone' if self.options.mic else 'replayed audio'} answers")
            drive(parts.tree)
            recorded = {"recording": parts.recording.close()} if parts.recording else {}
            summary = write_report(report, self.scenario, parts.tree, parts.bus.messages, time.perf_counter() - wall0, recorded,
                                   timeline=self.options.timeline)
        except KeyboardInterrupt as stop:  # Ctrl-C or SIGTERM (hrc.stopping): no report that looks like one
            parts.close()  # first: nothing may still be writing into the folder
            report.discard()
            stop.add_note(f"the run did not finish, and its unfinished report {report.path} was removed")
            raise
        except BaseException:
            parts.close()
            print(f"hrc: the run did not finish; what it wrote so far is in {report.path}", file=sys.stderr)
            raise
        parts.close()
        final = report.finish()
        return RunResult(summary, final, parts.bus.messages)


class _InProcessParts:
    """The three parts on one in-process bus (kept apart from the run's control flow)."""

    def __init__(self, scenario: Scenario, options: RunOptions, report: Report) -> None:
        self.clock = ClockOwner(realtime=options.paced)
        self.bus = InProcessBus(self.clock, may_publish=MAY_PUBLISH)
        self.parts = []
        self.recording = None
        try:
            robots = team_robots(scenario)
            if len(robots) > 1:
                self._team(scenario, options, report, robots)
            else:
                self.tree = TreePart(scenario, self.bus.view(TREE), self.clock)
                self.parts.append(RobotPart(scenario, self.bus.view(ROBOT), gui=options.gui))
                self.parts.append(DialoguePart(scenario, self.bus.view(DIALOGUE), report, mic=options.mic, device=options.device,
                                               human_at_mic=options.human_at_mic, recogniser=options.recogniser))
            report.keep_media(self.bus)
            if options.recording.enabled:
                self.recording = start_recording(report, options.recording, self.bus.view(TREE), scenario)
                self.parts.append(self.recording)
        except BaseException:
            self.close()  # a half-built run must not leave the simulator or the decoder running
            raise

    def _team(self, scenario: Scenario, options: RunOptions, report: Report, robots: list[str]):
        """A team's parts (:mod:`hrc.team`): one tree, the robots in their one world, one dialogue."""
        from .team import TeamDialoguePart, TeamMind, TeamTreePart, TeamWorldPart

        if options.mic:
            raise InputError(f"{scenario.path}: a team run ({', '.join(robots)}) takes its answers from the scenario; --mic is for one robot")
        self.tree = TeamTreePart(scenario, self.bus, self.clock, robots)
        world = TeamWorldPart(scenario, self.bus, gui=options.gui)
        self.parts.append(world)
        self.minds = [TeamMind(self.bus, name, [leaf.name for leaf in world.spec.root.leaves()]) for name in robots]
        self.parts.append(TeamDialoguePart(scenario, self.bus, report, robots, recogniser=options.recogniser))

    def close(self) -> None:
        for part in reversed(self.parts):
            part.close()


def run_scenario(scenario: Scenario, options: RunOptions | None = None) -> RunResult:
    return ScenarioRun(scenario, options).execute()
