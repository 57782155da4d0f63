"""The wiring of one run, in one place.

The task tree, the PR2 world with a fault monitor per leaf, the simulated
human and the dialogue manager all talk through one message bus on one
simulated clock, and the world's physics follows that clock.  A dialogue
talks on a clock of its own and its words are released on the run's clock
when they are said (DialogueTimeline), so the human acts and the arm moves
while the robot and the human talk.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from architecture.bus import InProcessBus
from architecture.checker import check_run, events_from_messages
from architecture.clock import SimClock
from architecture.errors import InputError
from architecture.loader import NodeSpec, build_tree, load_tree_spec
from architecture.tree import TaskTree

from .report import Report
from .scenario import Scenario

#: a part counts as placed when its centre is this close to its target (m)
PLACED_TOLERANCE = 0.03


class WorldClock(SimClock):
    """The run's clock: whenever it advances, the world's physics catches up."""

    def __init__(self, world) -> None:
        super().__init__(world.now)
        self.world = world

    def advance(self, seconds: float) -> float:
        now = super().advance(seconds)
        self.world.advance_to(now)
        return now


class DialogueTimeline:
    """The bus and the clock that the dialogue manager sees.

    A dialogue is worked out as soon as its issue arrives (a replayed
    answer is already known; a live one blocks the run anyway), but it
    talks on a clock of its own that starts when the issue arrived, and
    whatever it publishes is held back until the run's clock reaches the
    moment it was said.  So the dialogue of a minor issue goes on beside the
    moving robot, and a pausing one keeps the tree paused exactly as long
    as the talk takes, while the world and the human go on.
    """

    def __init__(self, bus, clock: SimClock) -> None:
        self.bus = bus
        self.clock = clock
        self.talk_clock = SimClock(clock.now)
        self.held: list[tuple[float, str, dict]] = []

    @property
    def messages(self):
        return self.bus.messages

    def subscribe(self, pattern: str, handler) -> None:
        def start_talking(topic: str, payload: dict) -> None:
            self.talk_clock.advance_to(self.clock.now)  # after the previous dialogue, if that is later
            handler(topic, payload)

        self.bus.subscribe(pattern, start_talking)

    def publish(self, topic: str, payload: dict) -> None:
        self.held.append((self.talk_clock.now, topic, payload))

    def spin(self) -> int:
        return self.bus.spin()

    def release(self) -> None:
        """Publish what the dialogue has said by now on the run's bus."""
        while self.held and self.held[0][0] <= self.clock.now + 1e-9:
            _, topic, payload = self.held.pop(0)
            self.bus.publish(topic, payload)


@dataclass
class RunOptions:
    mic: bool = False
    gui: bool = False
    out: str | None = None
    device: str | int | None = None
    quiet: bool = False
    runs_dir: str = "runs"
    #: stands in for the human at the microphone (tests play answers into the room with it);
    #: called with (the run's microphone listener, the scenario, the bus), returns the listener the dialogue uses
    human_at_mic: object = None


@dataclass
class RunResult:
    summary: dict
    report: Path
    messages: list = field(default_factory=list)


class Progress:
    """Prints what happens as it happens: node, step, simulated time, and the dialogue."""

    def __init__(self, bus, clock, stream=None, enabled: bool = True) -> None:
        self.clock = clock
        self.stream = stream
        self.enabled = enabled
        self.last_step: tuple[str, int] | None = None
        if enabled:
            bus.subscribe("*/state", self._on_state)
            bus.subscribe("dialogue", self._on_issue)
            bus.subscribe("dialogue/turn", self._on_turn)
            bus.subscribe("*/resolution", self._on_resolution)

    def line(self, text: str) -> None:
        if self.enabled:
            print(f"[{self.clock.now:7.2f} s] {text}", file=self.stream or sys.stdout, flush=True)

    def step(self, leaf: str, step: int) -> None:
        if self.enabled and (leaf, step) != self.last_step and step > 0:
            self.last_step = (leaf, step)
            self.line(f"{leaf}: step {step}")

    def _on_state(self, topic, p) -> None:
        extra = f" ({p['issue']})" if p.get("issue") else ""
        self.line(f"{p['node']}: {p['event']}{extra}")

    def _on_issue(self, topic, p) -> None:
        self.line(f"{p['node']}: fault '{p['issue']}' at step {p['step']}{'' if p.get('pauses', True) else ' (minor, no pause)'}")

    def _on_turn(self, topic, p) -> None:
        self.line(f"  robot: {p['robot']}")
        if p.get("heard") is not None:
            self.line(f"  human: heard as '{p['heard']}' (confidence {p['confidence']:.2f})")

    def _on_resolution(self, topic, p) -> None:
        self.line(f"{p['node']}: resolved {p['resolution']}")


class ScenarioRun:
    """Builds every part of one run from a scenario, runs it, writes its report."""

    def __init__(self, scenario: Scenario, options: RunOptions | None = None) -> None:
        self.scenario = scenario
        self.options = options or RunOptions()

    def execute(self) -> RunResult:
        wall0 = time.perf_counter()
        report = Report(self.options.out, self.options.runs_dir)
        try:
            parts = _Parts(self.scenario, self.options, report)
        except BaseException:
            report.discard()  # nothing ran: no report at all
            raise
        try:
            parts.progress.line(f"scenario {self.scenario.name}: tree {self.scenario.tree.name}, "
                                f"{'microphone' if self.options.mic else 'replayed audio'} answers")
            completed = parts.loop()
            summary = parts.summary(completed, time.perf_counter() - wall0)
            parts.keep_answer_audio()
            report.write_events(parts.bus.messages)
            report.write_transcript(parts.manager.sessions)
            from .timeline import draw_timeline

            draw_timeline(parts.bus.messages, [l.name for l in parts.spec.root.leaves()], report.file("timeline.png"),
                          title=f"{self.scenario.name}: {'completed' if completed else 'not completed'}", end_t=parts.clock.now)
            summary["report"] = str(report.final)
            summary["expected"] = compare_with_expectations(summary, self.scenario.expect)
            report.write_json("summary.json", summary)
        except BaseException:
            print(f"hrc: the run did not finish; what it wrote so far is in {report.path}", file=sys.stderr)
            raise
        finally:
            parts.close()
        final = report.finish()
        return RunResult(summary, final, parts.bus.messages)


class _Parts:
    """The live objects of one run (kept apart from the run's control flow)."""

    def __init__(self, scenario: Scenario, options: RunOptions, report: Report) -> None:
        self.scenario = scenario
        self.report = report
        self.closers = []
        self.microphone = None
        self.out_of_wall_time = False
        try:
            self._build(scenario, options, report)
        except BaseException:
            self.close()  # a half-built run must not leave the simulator or the decoder running
            raise

    def _build(self, scenario: Scenario, options: RunOptions, report: Report) -> None:
        from speech.asr import YesNoRecognizer
        from dialogue.config import DialogueLibrary
        from dialogue.manager import DialogueManager
        from speech.tts import TtsSpeaker
        from sim.human import HumanScript, SimulatedHuman
        from sim.monitor import FaultMonitor
        from sim.pick_and_place import PickAndPlace
        from sim.sensing import Sensing
        from sim.world import World

        self.world = World.load(scenario.scene, gui=options.gui)
        self.closers.append(self.world.close)
        self.spec = load_tree_spec(scenario.tree, objects=self.world.parts)
        unknown = sorted(set(scenario.needs_human or ()) - set(self.world.parts))
        if unknown:
            raise InputError(f"{scenario.path}: needs_human: {unknown[0]!r} is not a part of the scene ({', '.join(self.world.parts)})")
        self.clock = WorldClock(self.world)
        self.bus = InProcessBus(self.clock)
        self.sensing = Sensing(self.world)
        self.progress = Progress(self.bus, self.clock, enabled=not options.quiet)
        def pick_and_place(obj: str) -> PickAndPlace:
            monitor = FaultMonitor(self.world, obj, cameras=self.sensing, needs_human=scenario.needs_human)
            return PickAndPlace(self.world, obj, monitor=monitor, locate=self.sensing.locate)

        self.tree = TaskTree(build_tree(self.spec, {"PickAndPlace": pick_and_place}), self.bus, self.clock, scenario.cycle_s)
        self.human = SimulatedHuman(self.world)
        self.script = HumanScript.from_data(self.human, scenario.human, self.bus, source=f"{scenario.path}: human")
        self.recognizer = YesNoRecognizer()
        self.closers.append(self.recognizer.close)
        self.listener = self._listener(options)
        speaker = TtsSpeaker(voice=scenario.robot_voice, rate=scenario.robot_rate, out_dir=report.file("audio/prompts"),
                             live=options.mic, device=options.device,
                             mute=self.microphone.muted if options.mic else None)
        library = DialogueLibrary(extra_dirs=[scenario.dialogues] if scenario.dialogues else [])
        self.talk = DialogueTimeline(self.bus, self.clock)
        self.manager = DialogueManager(self.talk, library, speaker, self.listener, self.talk.talk_clock)
        self.bus.subscribe("dialogue", self._snapshot)
        self.snapshots: list[str] = []

    def _listener(self, options: RunOptions):
        if options.mic:
            from speech.listener import MicrophoneListener

            listener = MicrophoneListener(options.device, recognizer=self.recognizer,
                                          record_dir=self.report.file("audio/answers")).open()
            self.closers.append(listener.close)
            self.microphone = listener
            return options.human_at_mic(listener, self.scenario, self.bus) if options.human_at_mic else listener
        from .answers import ScriptedAnswers

        return ScriptedAnswers(self.bus, self.scenario.answers, self.recognizer, self.report.file("audio/answers"))

    def loop(self) -> bool:
        deadline = time.perf_counter() + self.scenario.max_wall_s
        while not self.tree.done and not self.tree.stuck and self.clock.now < self.scenario.max_sim_s:
            if time.perf_counter() > deadline:
                self.out_of_wall_time = True
                break
            self.talk.release()
            self.tree.tick()
            for leaf in self.tree.running:
                self.progress.step(leaf.name, getattr(leaf.behavior, "step_index", 0))
                self.script.observe(leaf.behavior)
        # the last words of a dialogue, and the human's last move (a part placed on human_finish) before the world is judged
        while (self.talk.held or self.human.busy()) and self.clock.now < self.scenario.max_sim_s:
            self.clock.advance(self.scenario.cycle_s)
            self.talk.release()
            self.bus.spin()
        return self.tree.done

    def _snapshot(self, topic: str, payload: dict) -> None:
        """Camera images at each fault, blobs drawn, into the report."""
        from perception.draw import annotate
        from perception.imageio import write_rgb

        index = len(self.snapshots) + 1
        stem = f"{index:02d}_{payload['object']}_{payload['issue']}"
        head = self.sensing.head_view()
        write_rgb(self.report.file(f"snapshots/{stem}_head.png"),
                  annotate(head.frame.rgb, self.sensing.detector.detect(head.frame.rgb, head.frame.robot_mask)))
        forearm = self.sensing.forearm_frame()
        write_rgb(self.report.file(f"snapshots/{stem}_forearm.png"),
                  annotate(forearm.rgb, self.sensing.detector.detect(forearm.rgb, forearm.robot_mask)))
        self.snapshots.append(stem)

    def placed_parts(self) -> list[str]:
        placed = []
        for name in self.world.parts:
            position = np.asarray(self.world.part_pose(name)[0])
            target = np.asarray(self.world.scene.place_xyz(name))
            if np.linalg.norm(position[:2] - target[:2]) <= PLACED_TOLERANCE and abs(position[2] - target[2]) <= 0.02:
                placed.append(name)
        return placed

    def keep_answer_audio(self) -> None:
        """Every answer's audio goes into the report; the transcript names
        prompts and answers by their paths inside the finished report."""
        for session in self.manager.sessions:
            for turn in session["turns"]:
                wav = turn.get("answer_wav")
                if wav and not Path(wav).resolve().is_relative_to(self.report.path.resolve()):
                    wav = self.report.keep_audio(wav, "answers")
                turn["answer_wav"] = self.report.relative(wav)
                turn["robot_wavs"] = [self.report.relative(w) for w in turn.get("robot_wavs", [])]

    def summary(self, completed: bool, wall_s: float) -> dict:
        placed = self.placed_parts()
        violations = check_run(self.spec.root, events_from_messages(self.bus.messages), claimed_done=completed)
        violations += world_violations(self.spec.root, self.tree.done_order, placed)
        faults = faults_from(self.bus.messages)
        given_up = [leaf.name for leaf in self.tree.leaves.values() if leaf.given_up]
        return {
            "scenario": self.scenario.name,
            "outcome": self.outcome(completed, given_up),
            "faults": faults,
            "placed": placed,
            "part_positions": {name: [round(float(v), 3) for v in self.world.part_pose(name)[0]] for name in self.world.parts},
            "order": list(self.tree.done_order),
            "given_up": given_up,
            "completed": completed,
            "constraint_violations": len(violations),
            "violation_details": violations,
            "wall_s": round(wall_s, 2),
            "sim_s": round(self.clock.now, 2),
            "not_understood": sum(t["heard"] == "not_understood" for session in self.manager.sessions for t in session["turns"]),
            "snapshots": self.snapshots,
            "warnings": list(self.manager.warnings),
            "failures": list(self.manager.failures),
            "report": "",
        }

    def outcome(self, completed: bool, given_up: list[str]) -> str:
        if self.manager.failures:
            return f"failed: {len(self.manager.failures)} dialogue(s) broke; first {self.manager.failures[0]}"
        if completed:
            return "completed"
        if self.out_of_wall_time:
            return f"stopped: not done after {self.scenario.max_wall_s:g} wall-clock seconds (max_wall_s)"
        if self.tree.stuck:
            return f"stopped: gave up on {', '.join(given_up)} after {self.tree.max_attempts} attempts each; nothing else may run"
        return f"stopped: not done after {self.scenario.max_sim_s:.0f} simulated seconds (max_sim_s)"

    def close(self) -> None:
        for close in reversed(self.closers):
            try:
                close()
            except Exception:
                pass


def faults_from(messages, end_t: float | None = None) -> list[dict]:
    """Each fault as the bus saw it: the issue on ``dialogue`` and the
    resolution that answered it (matched by node and issue).  With
    ``end_t``, faults still unanswered then are listed as ``unanswered``."""
    faults, pending = [], {}
    for m in messages:
        node = m.payload.get("node")
        if m.topic == "dialogue":
            pending[(node, m.payload["issue"])] = m
        elif m.topic.endswith("/resolution"):
            key = (node, m.payload.get("issue"))
            if key not in pending:
                key = next((k for k in pending if k[0] == node), None)
            if key is None:
                continue
            faults.append(_fault(pending.pop(key), m.payload["resolution"], m.sim_t, m.payload.get("turns")))
    if end_t is not None:
        faults += [_fault(issue, "unanswered", end_t, None) for issue in pending.values()]
    return faults


def _fault(issue, resolution: str, resolved_t: float, turns) -> dict:
    return {"node": issue.payload["node"], "object": issue.payload["object"], "issue": issue.payload["issue"],
            "resolution": resolution, "step": issue.payload["step"], "sim_t": round(issue.sim_t, 2),
            "resolved_sim_t": round(resolved_t, 2), "turns": turns}


def compare_with_expectations(summary: dict, expect: dict) -> dict:
    """How the run differs from what its scenario says a correct run shows."""
    differences = []
    if "faults" in expect:
        seen = [[f["object"], f["issue"], f["resolution"]] for f in summary["faults"]]
        if seen != [list(f) for f in expect["faults"]]:
            differences.append(f"faults: expected {expect['faults']}, got {seen}")
    for key in ("placed", "given_up"):
        if key in expect and sorted(expect[key]) != sorted(summary[key]):
            differences.append(f"{key}: expected {sorted(expect[key])}, got {sorted(summary[key])}")
    if "not_understood" in expect and expect["not_understood"] != summary["not_understood"]:
        differences.append(f"not_understood: expected {expect['not_understood']}, got {summary['not_understood']}")
    return {"checked": bool(expect), "met": not differences, "differences": differences}


def world_violations(root: NodeSpec, done_order: list[str], placed: list[str]) -> list[str]:
    """The final world must agree with the tree: every done leaf's part at
    its target, no part of an unfinished leaf there, one OR branch only."""
    found = []
    leaf_objects = {leaf.name: leaf.object for leaf in root.leaves()}
    for leaf, obj in leaf_objects.items():
        if leaf in done_order and obj not in placed:
            found.append(f"{leaf} is done but {obj} is not at its target")
        if leaf not in done_order and obj in placed:
            found.append(f"{obj} is at its target but {leaf} never finished")
    for node in root.walk():
        if node.type == "OR":
            branches = [c.name for c in node.children if any(l.object in placed for l in c.leaves())]
            if len(branches) > 1:
                found.append(f"OR {node.name}: parts of {len(branches)} branches are placed")
    return found


def run_scenario(scenario: Scenario, options: RunOptions | None = None) -> RunResult:
    return ScenarioRun(scenario, options).execute()
