"""The parts of a team run: one tree, several robots in one world, one dialogue with one human.

A scene with more than one robot (``robots:`` in the scene file) makes a
team run.  The parts still talk only through the bus, each robot on topics
of its own (``robot/<name>/...``, :func:`architecture.remote.robot_prefix`):

- :class:`TeamTreePart`: the :class:`~architecture.team.TeamTaskTree`; each
  leaf a :class:`~architecture.team.SharedBehavior` of one
  :class:`~architecture.remote.RemoteBehavior` per robot; the claims are
  granted here.
- :class:`TeamRobotPart`: the world, and one :class:`TeamMember` per robot
  (its cameras, fault monitors, behaviours, bids, its own clock follower,
  the simulated human's hands near it, and its answers to a teammate's
  "can you...?").  The robots share one PyBullet world, so in one process.
- :class:`TeamDialoguePart`: :class:`~dialogue.team.TeamDialogueManager` on
  a :class:`~dialogue.team.PromptQueue`, one voice per robot.
"""

from __future__ import annotations

import math

from architecture.claims import ClaimView, bid_value
from architecture.loader import build_tree
from architecture.messages import IssuePublisher
from architecture.remote import BehaviorHost, RemoteBehavior, RobotLink
from architecture.team import SharedBehavior, TeamTaskTree, startable
from dialogue.team import ASK_TOPIC, REPLY_TOPIC, robot_role
from transport.bus import LOST_TOPIC
from transport.lockstep import ClockFollower

from .prompt_queue import PromptQueue
from .parts import DialoguePart, KeptAudio, RobotPart, TreePart, dialogue_library, tree_spec
from .scenario import Scenario
from .topics import DIALOGUE, ROBOT_STATUS_TOPIC

#: robots closer than this count as touching (m)
CONTACT_M = 0.01
#: how near two robots must come for the run to measure how near (m); farther is reported as farther
CLOSEST_WATCH_M = 0.3


def team_robots(scenario: Scenario) -> list[str]:
    """The robots the scenario's scene names; one robot means no team."""
    from sim.scene import load_scene

    return list(load_scene(scenario.scene).robots)


def spoken(name: str) -> str:
    return name.replace("_", " ")


class TeamTreePart(TreePart):
    """The tree of a team: claims granted to the best bids; a robot lost gives its leaves back."""

    def __init__(self, scenario: Scenario, bus, clock, robots: list[str], **kwargs) -> None:
        self.robots = list(robots)
        super().__init__(scenario, bus, clock, followers=(*map(robot_role, self.robots), DIALOGUE), **kwargs)
        bus.subscribe(LOST_TOPIC, self._on_robot_lost)

    def build_tree(self):
        nodes = [leaf.name for leaf in self.spec.root.leaves()]
        self.links = {name: RobotLink(self.bus, self.clock, nodes, self.timeout_s, robot=robot_role(name)) for name in self.robots}
        self.link = self.links[self.robots[0]]  # its announcement asks every robot for its bids

        def shared(leaf):
            return SharedBehavior(leaf.object, {name: RemoteBehavior(link, leaf.name, leaf.object, resource=f"{name}/right_arm")
                                                for name, link in self.links.items()})
        return TeamTaskTree(build_tree(self.spec, behavior_of=shared), self.bus, self.robots, self.clock, self.scenario.cycle_s)

    def announcement(self) -> dict:
        """Ask every robot for its bids on the leaves that may start now, and only those (a bid needs a head frame)."""
        return {} if self.tree.done else {"sense": [leaf.name for leaf in startable(self.tree.root)]}

    def _on_robot_lost(self, message) -> None:
        name = next((n for n in self.robots if robot_role(n) == message.payload.get("role")), None)
        if name is not None:
            self.clock.drop(robot_role(name))
            self.tree.lose_robot(name)


class TeamMember:
    """One robot of a team world on the bus: cameras, monitors, behaviours, bids, clock, human's hands."""

    def __init__(self, part: "TeamRobotPart", name: str, scenario: Scenario, bus, rules) -> None:
        from sim.human import HumanScript, SimulatedHuman
        from sim.monitor import FaultMonitor, load_faults
        from sim.pick_and_place import PickAndPlace
        from sim.sensing import Sensing

        self.name = name
        self.bus = bus
        self.robot = part.world.robots[name]
        self.sensing = Sensing(self.robot)
        self.claims = ClaimView(bus, name)
        self.human = SimulatedHuman(self.robot)
        self.script = HumanScript(self.human, rules, bus, mine=self.about_me)
        behaviors = {}
        faults = load_faults(scenario.faults)
        for leaf in part.spec.root.leaves():
            monitor = FaultMonitor(self.robot, leaf.object, faults, cameras=self.sensing, needs_human=scenario.needs_human,
                                   report=IssuePublisher(bus, leaf.name))
            behaviors[leaf.name] = PickAndPlace(self.robot, leaf.object, monitor=monitor, locate=self.locate, steps_physics=False)
        self.host = BehaviorHost(bus, behaviors, robot_role(name), bid=self.bid)
        self.clock = ClockFollower(bus, robot_role(name), on_time=[part.catch_up_for(self), self.host.on_clock])
        bus.subscribe(ASK_TOPIC, self._on_asked)

    def locate(self, part: str):
        """Where this robot perceives ``part``, in the world frame (perception answers in its base frame)."""
        return self.robot.to_world(self.sensing.locate(part))

    def about_me(self, payload: dict) -> bool:
        """Is a fault or resolution message about a leaf this robot works on?"""
        return payload.get("robot", self.claims.holders.get(payload.get("node"))) == self.name

    def can_take(self, part: str) -> tuple[bool, str]:
        """Could this robot pick ``part`` and place it now?  From its own perception and reach."""
        seen = self.locate(part)
        if seen is None:
            return False, f"I do not see the {spoken(part)}"
        if not self.robot.reachable(seen):
            return False, f"the {spoken(part)} is beyond my reach"
        if not self.robot.reachable(self.robot.scene.place_xyz(part)):
            return False, f"the place of the {spoken(part)} is beyond my reach"
        return True, f"I can reach the {spoken(part)} and its place"

    def bid(self, node: str, behavior) -> float:
        """This robot's activation potential for a leaf: nearer bids higher, out of reach much lower;
        nothing for a leaf another robot works on."""
        if self.claims.worked_on_by_other(node):
            return 0.0
        potential = behavior.potential()
        if potential <= 0.0:
            return 0.0
        reachable, _ = self.can_take(behavior.object_name)
        return bid_value(potential, reachable, busy=False)

    def _on_asked(self, message) -> None:
        payload = message.payload
        if payload.get("to") != self.name:
            return
        if payload["issue"] == "positioning":
            can, why = False, "I cannot hold a part for another robot"
        else:
            can, why = self.can_take(payload["object"])
            if can and self.host.running:
                can, why = False, f"I can reach it, but my arm is busy with the {spoken(next(iter(self.host.running)))}"
        self.bus.publish(REPLY_TOPIC, {"seq": payload["seq"], "from": self.name, "to": payload["from"], "can": can, "why": why})


class TeamRobotPart(RobotPart):
    """The robots of a team in their one world; the world's physics follows the run's clock once per cycle."""

    def build(self, scenario: Scenario, bus) -> None:
        from sim.human import parse_rules

        rules = parse_rules(scenario.human, self.world, source=f"{scenario.path}: human")  # one human: each rule fires once
        self.members = {name: TeamMember(self, name, scenario, bus, rules) for name in self.world.robots}
        self.speaking = next(iter(self.members.values()))  # whose cameras a fault's snapshot shows
        self.closest_m = math.inf
        self.contacts = 0

    @property
    def sensing(self):
        return self.speaking.sensing

    def followers(self) -> list:
        return [member.clock for member in self.members.values()]

    def catch_up_for(self, member: TeamMember):
        def catch_up(clock_message: dict) -> None:
            if self.world.now < clock_message["t"]:
                self.world.advance_to(clock_message["t"])
                self._watch_robots()
            for behavior in list(member.host.running.values()):
                member.script.observe(behavior)
        return catch_up

    def _watch_robots(self) -> None:
        closest = self.world.robots_closest_m(CLOSEST_WATCH_M)
        self.closest_m = min(self.closest_m, closest)
        self.contacts += closest <= CONTACT_M

    def _on_ask(self, message) -> None:
        busy = any(member.human.busy() for member in self.members.values())
        self.bus.publish(ROBOT_STATUS_TOPIC, {"seq": message.payload["seq"], "human_busy": busy})

    def _snapshot(self, message) -> None:
        self.speaking = self.members.get(message.payload.get("robot"), self.speaking)
        super()._snapshot(message)

    def final_report(self) -> dict:
        return {**super().final_report(), "robots_closest_m": None if math.isinf(self.closest_m) else round(self.closest_m, 3),
                "robot_contacts": self.contacts}


class TeamDialoguePart(DialoguePart):
    """The one dialogue of a team: teammates first, then the human; one voice per robot; prompts queued."""

    def __init__(self, scenario: Scenario, bus, report, robots: list[str], recogniser: str | None = None) -> None:
        from dialogue.team import TeamDialogueManager
        from speech.asr import YesNoRecognizer
        from speech.tts import TtsSpeaker

        self.closers = []
        self.microphone = None
        try:
            self.recognizer = YesNoRecognizer(recogniser=recogniser)
            self.closers.append(self.recognizer.close)
            listener = self._listener(scenario, report, False, None, None)
            voices = {name: TtsSpeaker(voice=scenario.robot_voices.get(name, scenario.robot_voice), rate=scenario.robot_rate,
                                       out_dir=report.file(f"audio/prompts/{name}")) for name in robots}
            library = dialogue_library(scenario)
            self.clock = ClockFollower(bus, DIALOGUE)
            self.talk = PromptQueue(bus, self.clock)
            self.clock.on_time.append(self.talk.release)
            self.manager = TeamDialogueManager(KeptAudio(self.talk, report, bus), library, voices, listener,
                                               self.talk.talk_clock, robot_bus=bus)
        except BaseException:
            self.close()
            raise
