"""The three parts of a run, each talking to the others only through a bus.

- :class:`TreePart`: the task tree, the owner of the run's clock; its
  leaves are :class:`~architecture.remote.RemoteBehavior` s.
- :class:`RobotPart`: the PR2 world with its cameras and fault monitors,
  the behaviours the tree drives, and the simulated human.
- :class:`DialoguePart`: the dialogue manager with its recogniser,
  speaker and listener.

In one process they share an :class:`~transport.bus.InProcessBus`; over
Zenoh each has its own bus in its own process.  They run the same code
either way, so the run is the same either way.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from transport.bus import JOINED_TOPIC, LOST_TOPIC, Message
from transport.dialogue_timeline import DialogueTimeline
from kit.errors import InputError
from architecture.levels import node_levels
from architecture.loader import build_tree, load_tree_spec
from transport.lockstep import ClockFollower, ClockOwner
from architecture.messages import DIALOGUE_TOPIC, IssuePublisher, resolution_topic
from architecture.remote import BehaviorHost, RemoteBehavior, RobotLink
from architecture.tree import TaskTree

from .scenario import Scenario
from .topics import (ASK_ROBOT_TOPIC, AUDIO_TOPIC, DIALOGUE, END_TOPIC, LEVELS_TOPIC, RECORD_TOPIC, ROBOT, ROBOT_FINAL_TOPIC,
                     ROBOT_STATUS_TOPIC, RUN_WARNING_TOPIC, SNAPSHOT_TOPIC, TURN_TOPIC)

#: a part counts as placed when its centre is this close to its target (m)
PLACED_TOLERANCE = 0.03
#: wall seconds a part may take to answer before it counts as lost
FOLLOWER_TIMEOUT_S = 60.0


def scene_parts(scenario: Scenario) -> list[str]:
    from sim.scene import load_scene

    return list(load_scene(scenario.scene).parts)


def dialogue_library(scenario: Scenario):
    """The run's dialogues: the shipped ones and the scenario's folder; every fault type must have one."""
    from dialogue.config import DialogueLibrary
    from sim.monitor import load_faults

    library = DialogueLibrary(extra_dirs=[scenario.dialogues] if scenario.dialogues else [])
    faults = load_faults(scenario.faults)
    for fault in faults.faults:
        name = faults.dialogue_of(fault.name)
        if library.get(name) is None:
            raise InputError(f"{faults.path or 'sim/faults.yaml'}: fault {fault.name!r} has no dialogue {name!r}; add a "
                             f"dialogue config with 'issue: {name}' to the --dialogues folder (or the scenario's dialogues:)")
    return library


def replacement_warnings(library) -> list[str]:
    """One line for each dialogue of the user's that replaces a shipped one (the user may not mean to)."""
    return [f"warning: {new.path} replaces the shipped dialogue for {new.issue!r} ({old.path})"
            for new, old in library.replaced]


def tree_spec(scenario: Scenario, parts: list[str]):
    spec = load_tree_spec(scenario.tree, objects=parts)
    unknown = sorted(set(scenario.needs_human or ()) - set(parts))
    if unknown:
        raise InputError(f"{scenario.path}: needs_human: {unknown[0]!r} is not a part of the scene ({', '.join(parts)})")
    return spec


class TreePart:
    """The task tree and the run's clock: ticks, then waits for the others to catch up.

    If the dialogue goes (its process died), the tree goes on with the robot
    alone: a paused leaf stays paused and keeps the arm.  A dialogue that
    comes back is asked again about every open issue; an issue nobody has
    answered ``dialogue_timeout_s`` simulated seconds after the dialogue
    went takes its dialogue's declared fallback resolution.
    """

    def __init__(self, scenario: Scenario, bus, clock: ClockOwner, followers=(ROBOT, DIALOGUE),
                 timeout_s: float = FOLLOWER_TIMEOUT_S, dialogue_timeout_s: float = 60.0) -> None:
        self.scenario = scenario
        self.bus = bus
        self.clock = clock
        self.timeout_s = timeout_s
        self.dialogue_timeout_s = dialogue_timeout_s
        #: the follower whose process holds the world (and the simulated human)
        self.world_role = followers[0] if followers else ROBOT
        self.spec = tree_spec(scenario, scene_parts(scenario))
        self.tree = self.build_tree()
        clock.attach(bus, followers)
        clock.announce.append(self.announcement)
        clock.announce.append(self._publish_levels)
        self.levels_period: float | None = None  # set when a recorder asks (run/record)
        self._next_levels = 0.0
        self.library = None
        self.dialogue_lost_at: float | None = None
        self.asked: dict[tuple[str, str], float] = {}
        self.fell_back: set[tuple[str, str, float]] = set()
        self.asked_status = 0
        self.out_of_wall_time = False
        bus.subscribe(DIALOGUE_TOPIC, self._on_asked)
        bus.subscribe(LOST_TOPIC, self._on_lost)
        bus.subscribe(JOINED_TOPIC, self._on_joined)
        bus.subscribe(RECORD_TOPIC, self._on_record)

    def announcement(self) -> dict:
        """What the next ``clock`` message asks the robot to bring: its potentials, if the tree will cycle."""
        return self.link.announce(will_cycle=not self.tree.paused and not self.tree.done)

    def build_tree(self):
        """The tree, its leaves driven over the bus by the robot (:class:`RemoteBehavior`)."""
        self.link = RobotLink(self.bus, self.clock, [leaf.name for leaf in self.spec.root.leaves()], self.timeout_s)
        root = build_tree(self.spec, behavior_of=lambda leaf: RemoteBehavior(self.link, leaf.name, leaf.object))
        return TaskTree(root, self.bus, self.clock, self.scenario.cycle_s)

    def run(self) -> bool:
        tree, clock, limit = self.tree, self.clock, self.scenario.max_sim_s
        deadline = time.perf_counter() + self.scenario.max_wall_s
        while not tree.done and not tree.stuck and clock.now < limit:
            if time.perf_counter() > deadline:
                self.out_of_wall_time = True
                break
            tree.tick()
            clock.wait_for_followers(self.timeout_s)
            self._fall_back_when_due()
        # the last words of a dialogue, and the human's last move (a part placed on human_finish) before the world is judged
        while self.still_going_on() and clock.now < limit:
            clock.advance(self.scenario.cycle_s)
            clock.wait_for_followers(self.timeout_s)
        return tree.done

    def still_going_on(self) -> bool:
        """Words the dialogue still holds (its last ready answer says), or a hand of the human still moving (the robot says now)."""
        held = DIALOGUE in self.clock.waiting_for and self.clock.ready[DIALOGUE].get("held")
        return bool(held) or (self.world_role in self.clock.waiting_for and self.robot_status().get("human_busy", False))

    def robot_status(self) -> dict:
        """Asked, not taken from the last ready answer: the human may have been set going since (a resolution)."""
        self.asked_status += 1
        asked = self.asked_status
        self.bus.publish(ASK_ROBOT_TOPIC, {"seq": asked})
        answer = lambda: next((m.payload for m in reversed(self.bus.messages)  # noqa: E731
                               if m.topic == ROBOT_STATUS_TOPIC and m.payload["seq"] == asked), None)
        self.bus.spin_until(lambda: answer() is not None, self.timeout_s, waiting_for="the robot's status", peer=self.world_role)
        return answer()

    # -- for a recorder ---------------------------------------------------------------

    def _on_record(self, message: Message) -> None:
        self.levels_period = 1.0 / float(message.payload["state_hz"])

    def _publish_levels(self, final: bool = False) -> dict:
        """A ``clock`` announcement hook: the tree's levels on the bus when a recorder wants them and they are due."""
        now = self.clock.now
        if self.levels_period is not None and (final or now + 1e-9 >= self._next_levels):
            self._next_levels = now + self.levels_period
            self.bus.publish(LEVELS_TOPIC, {"nodes": node_levels(self.tree.root)})
        return {}

    # -- a dialogue that goes and comes back -------------------------------------

    def _on_asked(self, message: Message) -> None:
        payload = message.payload
        if not payload.get("asked_again"):  # a fault's wait for an answer starts when it is first raised
            self.asked[(payload["node"], payload["issue"])] = self.clock.now

    def _on_lost(self, message: Message) -> None:
        if message.payload["role"] == DIALOGUE and DIALOGUE in self.clock.waiting_for:
            self.clock.drop(DIALOGUE)
            self.dialogue_lost_at = self.clock.now
            self.bus.publish(RUN_WARNING_TOPIC, {"warning": f"the dialogue went at {self.clock.now:.2f} s; open issues wait"})

    def _on_joined(self, message: Message) -> None:
        if message.payload["role"] != DIALOGUE or self.dialogue_lost_at is None or DIALOGUE in self.clock.waiting_for:
            return
        self.clock.follow(DIALOGUE, caught_up=True)
        self.dialogue_lost_at = None
        for leaf in self.tree.running:  # ask the new dialogue about what the old one left open
            for issue in leaf.open_issues.values():
                self.bus.publish(DIALOGUE_TOPIC, {**issue.to_payload(), "node": leaf.name, "asked_again": True})

    def _fall_back_when_due(self) -> None:
        if self.dialogue_lost_at is None:
            return
        for leaf in self.tree.running:
            for name in list(leaf.open_issues):
                since = max(self.dialogue_lost_at, self.asked.get((leaf.name, name), 0.0))
                key = (leaf.name, name, since)
                if self.clock.now - since >= self.dialogue_timeout_s and key not in self.fell_back:
                    self.fell_back.add(key)
                    self.bus.publish(resolution_topic(leaf.name), {
                        "node": leaf.name, "resolution": self.fallback(leaf.open_issues[name].dialogue_name), "issue": name,
                        "turns": 0,
                        "by": f"fallback: no dialogue for {self.dialogue_timeout_s:.0f} s"})

    def fallback(self, issue: str) -> str:
        if self.library is None:  # read once, when a fallback is first needed
            self.library = dialogue_library(self.scenario)
        return self.library.fallback_for(issue)

    def end(self, outcome: str | None = None, lost: str = "") -> None:
        """Say how the run ended, and wait for the robot's account of the world (unless the robot is what was lost)."""
        completed = self.tree.done and outcome is None
        self._publish_levels(final=True)
        self.bus.publish(END_TOPIC, {"completed": completed, "outcome": outcome or self.outcome()})
        if self.world_role in self.clock.waiting_for and self.world_role not in lost:
            self.bus.spin_until(lambda: any(m.topic == ROBOT_FINAL_TOPIC for m in reversed(self.bus.messages)),
                                self.timeout_s, waiting_for="the robot's final report", peer=self.world_role)
        else:
            self.bus.spin()

    def outcome(self) -> str:
        if self.tree.done:
            return "completed"
        if self.out_of_wall_time:
            return f"stopped: not done after {self.scenario.max_wall_s:g} wall-clock seconds (max_wall_s)"
        if self.tree.stuck:
            given_up = [leaf.name for leaf in self.tree.leaves.values() if leaf.given_up]
            return f"stopped: gave up on {', '.join(given_up)} after {self.tree.max_attempts} attempts each; nothing else may run"
        return f"stopped: not done after {self.scenario.max_sim_s:.0f} simulated seconds (max_sim_s)"


class RobotPart:
    """The robot's side: world, cameras, monitors, behaviours, human; its physics follows the run's clock."""

    def __init__(self, scenario: Scenario, bus, gui: bool = False) -> None:
        from sim.world import World

        from .recording.sampler import WorldSampler

        self.bus = bus
        self.world = World.load(scenario.scene, gui=gui, cycle_s=scenario.cycle_s)
        try:
            self.spec = tree_spec(scenario, list(self.world.parts))
            self.snapshots: list[str] = []
            self.build(scenario, bus)
            self.sampler = WorldSampler(bus, self.world, self.sensing)
            for clock in self.followers():
                clock.on_time.insert(1, self.sampler.on_clock)  # after the world has caught up
            bus.subscribe(DIALOGUE_TOPIC, self._snapshot)
            bus.subscribe(END_TOPIC, self._on_end)
            bus.subscribe(ASK_ROBOT_TOPIC, self._on_ask)
        except BaseException:
            self.close()
            raise

    def build(self, scenario: Scenario, bus) -> None:
        """The robot's cameras, human, fault monitors and behaviours, on the bus and on the run's clock."""
        from sim.human import HumanScript, SimulatedHuman
        from sim.monitor import FaultMonitor, load_faults
        from sim.pick_and_place import PickAndPlace
        from sim.sensing import Sensing

        self.sensing = Sensing(self.world)
        self.human = SimulatedHuman(self.world)
        self.script = HumanScript.from_data(self.human, scenario.human, bus, source=f"{scenario.path}: human")
        behaviors = {}
        faults = load_faults(scenario.faults)
        for leaf in self.spec.root.leaves():
            monitor = FaultMonitor(self.world, leaf.object, faults, cameras=self.sensing, needs_human=scenario.needs_human,
                                   report=IssuePublisher(bus, leaf.name))
            behaviors[leaf.name] = PickAndPlace(self.world, leaf.object, monitor=monitor, locate=self.sensing.locate,
                                                steps_physics=False)
        self.host = BehaviorHost(bus, behaviors)
        self.clock = ClockFollower(bus, ROBOT, on_time=[self._catch_up, self.host.on_clock])

    def followers(self) -> list:
        """The clocks this part follows the run's time with (a team's robots each have one)."""
        return [self.clock]

    def _catch_up(self, clock_message: dict) -> None:
        self.world.advance_to(clock_message["t"])
        for behavior in list(self.host.running.values()):
            self.script.observe(behavior)

    def _on_ask(self, message: Message) -> None:
        self.bus.publish(ROBOT_STATUS_TOPIC, {"seq": message.payload["seq"], "human_busy": self.human.busy()})

    def _snapshot(self, message: Message) -> None:
        """Camera images at each fault, blobs drawn, on the media channel for the report."""
        from perception.draw import annotate

        from .recording.sampler import encoded

        payload = message.payload
        stem = f"{len(self.snapshots) + 1:02d}_{payload['object']}_{payload['issue']}"
        head = self.sensing.head_view()
        forearm = self.sensing.forearm_frame()
        for camera, frame in (("head", head.frame), ("forearm", forearm)):
            image = annotate(frame.rgb, self.sensing.detector.detect(frame.rgb, frame.robot_mask))
            self.bus.publish_media(SNAPSHOT_TOPIC, {"name": f"{stem}_{camera}.png"}, encoded(image, ".png"))
        self.snapshots.append(stem)

    def placed_parts(self) -> list[str]:
        placed = []
        for name in self.world.parts:
            position = np.asarray(self.world.part_pose(name)[0])
            target = np.asarray(self.world.scene.place_xyz(name))
            if np.linalg.norm(position[:2] - target[:2]) <= PLACED_TOLERANCE and abs(position[2] - target[2]) <= 0.02:
                placed.append(name)
        return placed

    def final_report(self) -> dict:
        """The world at the end: what is placed, where every part is, the snapshots taken."""
        positions = {name: [round(float(v), 3) for v in self.world.part_pose(name)[0]] for name in self.world.parts}
        return {"placed": self.placed_parts(), "snapshots": self.snapshots, "part_positions": positions}

    def _on_end(self, message: Message) -> None:
        self.bus.publish(ROBOT_FINAL_TOPIC, self.final_report())

    def close(self) -> None:
        self.world.close()


class KeptAudio:
    """Between the dialogue manager and its timeline: every turn's audio goes into the
    report, and the turn names it by its path inside the finished report; the audio
    itself also goes on the media channel, for a report written by another node."""

    def __init__(self, timeline: DialogueTimeline, report, bus) -> None:
        self.timeline = timeline
        self.report = report
        self.bus = bus

    def subscribe(self, pattern: str, handler) -> None:
        self.timeline.subscribe(pattern, handler)

    def publish(self, topic: str, payload: dict) -> None:
        if topic == TURN_TOPIC:
            wav = payload.get("answer_wav")
            if wav and not Path(wav).resolve().is_relative_to(self.report.path.resolve()):
                wav = self.report.keep_audio(wav, "answers")
            payload = {**payload, "answer_wav": self.report.relative(wav),
                       "robot_wavs": [self.report.relative(w) for w in payload.get("robot_wavs", [])]}
            for inside in [*payload["robot_wavs"], payload["answer_wav"]]:
                if inside and self.report.file(inside).is_file():
                    self.bus.publish_media(AUDIO_TOPIC, {"path": inside}, self.report.file(inside).read_bytes())
        self.timeline.publish(topic, payload)


class DialoguePart:
    """The dialogue manager, its recogniser, its voice and its ears; talks on the run's clock."""

    def __init__(self, scenario: Scenario, bus, report, mic: bool = False, device=None, human_at_mic=None,
                 recogniser: str | None = None) -> None:
        from dialogue.manager import DialogueManager
        from speech.tts import TtsSpeaker

        def manager(talk, listener, library):
            speaker = TtsSpeaker(voice=scenario.robot_voice, rate=scenario.robot_rate, out_dir=report.file("audio/prompts"),
                                 live=mic, device=device, mute=self.microphone.muted if mic else None)
            return DialogueManager(KeptAudio(talk, report, bus), library, speaker, listener, talk.talk_clock)

        self._open(scenario, bus, report, recogniser, DialogueTimeline, manager, mic, device, human_at_mic)

    def _open(self, scenario: Scenario, bus, report, recogniser: str | None, timeline, manager, mic: bool = False,
              device=None, human_at_mic=None) -> None:
        """What every dialogue part opens, in order, and closes again if a step fails: the recogniser, the
        listener, the clock follower and its ``timeline`` of what is said, then ``manager(talk, listener, library)``."""
        from speech.asr import YesNoRecognizer

        self.closers = []
        self.microphone = None
        try:
            self.recognizer = YesNoRecognizer(recogniser=recogniser)
            self.closers.append(self.recognizer.close)
            listener = self._listener(scenario, report, mic, device, human_at_mic)
            self.clock = ClockFollower(bus, DIALOGUE)
            self.talk = timeline(bus, self.clock)
            self.clock.on_time.append(self.talk.release)
            self.manager = manager(self.talk, listener, dialogue_library(scenario))
        except BaseException:
            self.close()
            raise

    def _listener(self, scenario, report, mic, device, human_at_mic):
        if mic:
            from speech.listener import MicrophoneListener

            listener = MicrophoneListener(device, recognizer=self.recognizer, record_dir=report.file("audio/answers"),
                                          cue=sys.stdout).open()
            self.closers.append(listener.close)
            self.microphone = listener
            return human_at_mic(listener, scenario) if human_at_mic else listener
        from .answers import ScriptedAnswers

        return ScriptedAnswers(scenario.answers, self.recognizer, report.file("audio/answers"))

    def close(self) -> None:
        for close in reversed(self.closers):
            try:
                close()
            except Exception:
                pass
