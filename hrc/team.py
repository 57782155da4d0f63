"""The parts of a team run: one tree, one world with every robot's body, a controller per robot, one dialogue.

A scene with more than one robot (``robots:`` in the scene file) makes a
team run.  The parts talk only through the bus, each robot on topics of its
own (``robot/<name>/...``, :func:`architecture.remote.robot_prefix`):

- :class:`TeamTreePart`: the :class:`~architecture.team.TeamTaskTree`; each
  leaf a :class:`~architecture.team.SharedBehavior` of one
  :class:`~architecture.remote.RemoteBehavior` per robot; the claims are
  granted here.
- :class:`TeamWorldPart` (role ``world``): the one PyBullet world the robots
  share, with one :class:`TeamBody` per robot (its cameras, fault monitors,
  PickAndPlace behaviours, the simulated human's hands near it, its answers
  to a teammate's "can you...?"), and the physics on the run's clock.
- :class:`TeamMind` (role ``robot_<name>``), one per robot: its controller.
  It bids from what its body perceives and what it knows of the claims, and
  every command of the tree to its arm, and every step report back, passes
  through it (``robot/<name>/...`` <-> ``world/<name>/...``); the tree moves
  the clock on only once each has passed on the cycle's commands.  Over Zenoh
  each is a process of its own, so one robot can be lost (killed) while the
  world and the other robot go on.
- :class:`TeamDialoguePart`: :class:`~dialogue.team.TeamDialogueManager` on
  a :class:`~hrc.prompt_queue.PromptQueue`, one voice per robot.
"""

from __future__ import annotations

import math

from architecture.claims import ClaimView, bid_value
from architecture.loader import build_tree
from architecture.messages import IssuePublisher
from architecture.remote import (BehaviorHost, RemoteBehavior, RobotLink, command_topic, potentials_topic, sense_topic,
                                 step_topic)
from architecture.team import SharedBehavior, TeamTaskTree, startable
from dialogue.team import ASK_TOPIC, REPLY_TOPIC, robot_peer, robot_role
from transport.bus import JOINED_TOPIC, LOST_TOPIC
from transport.clock import SimClock
from transport.lockstep import CLOCK_TOPIC, ClockFollower, ready_topic

from .prompt_queue import PromptQueue
from .parts import DialoguePart, KeptAudio, RobotPart, TreePart, tree_spec
from .scenario import Scenario
from .topics import DIALOGUE, ROBOT_STATUS_TOPIC, WORLD

#: robots closer than this count as touching (m)
CONTACT_M = 0.01
#: how near two robots must come for the run to measure how near (m); farther is reported as farther
CLOSEST_WATCH_M = 0.3


def team_robots(scenario: Scenario) -> list[str]:
    """The robots the scenario's scene names; one robot means no team."""
    from sim.scene import load_scene

    return list(load_scene(scenario.scene).robots)


def body_prefix(name: str) -> str:
    """Where a robot's body takes its commands and reports its steps: ``world/<name>/<node>/...``."""
    return f"{WORLD}/{name}"


def relayed_topic(name: str) -> str:
    """A robot's controller has passed a command of the tree on to its body (the seq it had)."""
    return f"{robot_role(name)}/relayed"


def spoken(name: str) -> str:
    return name.replace("_", " ")


class TeamTreePart(TreePart):
    """The tree of a team: claims granted to the best bids; a robot lost gives its leaves back."""

    def __init__(self, scenario: Scenario, bus, clock, robots: list[str], **kwargs) -> None:
        self.robots = list(robots)
        super().__init__(scenario, bus, clock, followers=(WORLD, *map(robot_role, self.robots), DIALOGUE), **kwargs)
        bus.subscribe(LOST_TOPIC, self._on_robot_lost)
        bus.subscribe(JOINED_TOPIC, self._on_robot_joined)
        self.relayed = {name: 0 for name in self.robots}
        for name in self.robots:
            bus.subscribe(relayed_topic(name), lambda message, name=name: self.relayed.__setitem__(name, message.payload["seq"]))

    def build_tree(self):
        nodes = [leaf.name for leaf in self.spec.root.leaves()]
        self.links = {name: RobotLink(self.bus, self.clock, nodes, self.timeout_s, robot=robot_role(name), peer=robot_peer(name))
                      for name in self.robots}
        self.link = self.links[self.robots[0]]  # its announcement asks every robot for its bids

        def shared(leaf):
            return SharedBehavior(leaf.object, {name: RemoteBehavior(link, leaf.name, leaf.object, resource=f"{name}/right_arm")
                                                for name, link in self.links.items()})
        return TeamTaskTree(build_tree(self.spec, behavior_of=shared), self.bus, self.robots, self.clock, self.scenario.cycle_s)

    def announcement(self) -> dict:
        """Before the clock moves on: every command of the cycle has reached its robot's body (its controller
        said so), so the world's physics for the next cycle always comes after them, whatever the network.
        Then ask every robot for its bids on the leaves that may start now (a bid needs a head frame)."""
        def relayed() -> bool:
            return all(self.relayed[n] >= self.links[n].last_command for n in self.robots if n not in self.tree.lost)

        self.bus.spin_until(relayed, self.timeout_s, waiting_for="the robots' controllers to pass on the cycle's commands",
                            peer=lambda: " and ".join(robot_peer(n) for n in self.robots if n not in self.tree.lost))
        return {} if self.tree.done else {"sense": [leaf.name for leaf in startable(self.tree.root)]}

    def _robot_of(self, message) -> str | None:
        return next((n for n in self.robots if robot_peer(n) == message.payload.get("role")), None)

    def _on_robot_lost(self, message) -> None:
        name = self._robot_of(message)
        if name is not None:
            self.clock.drop(robot_role(name))
            self.tree.lose_robot(name)

    def _on_robot_joined(self, message) -> None:
        """A robot's controller that was lost is back (a link that broke and came back, or a restarted process)."""
        name = self._robot_of(message)
        if name is not None and self.tree.readmit_robot(name):
            self.clock.follow(robot_role(name), caught_up=True)


class TeamBody:
    """One robot's body in the team's world: its cameras, fault monitors, behaviours and the human's hands near it.

    It runs the motions its controller (:class:`TeamMind`, maybe another
    process) sends on ``world/<name>/<node>/command``, perceives for its
    bids, and answers a teammate's "can you...?" from its perception and reach.
    """

    def __init__(self, part: "TeamWorldPart", name: str, scenario: Scenario, bus, rules) -> None:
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
        self.host = BehaviorHost(bus, behaviors, body_prefix(name), bid=self.percept_of)
        #: is a part in the human's hands (near any robot)? told by the world, which knows every robot's human
        self.handled_by_human = self.human.busy
        self.parked = True  # a robot starts at its neutral pose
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

    def percept_of(self, node: str, behavior) -> list:
        """What the controller bids from: [the leaf's PickAndPlace potential, whether its part and place are within reach].
        Nothing for a part in the human's hands: where it will lie is not known yet (it may end up beyond this
        robot's reach, as a part put back on the other robot's side does)."""
        if self.handled_by_human(behavior.object_name):
            return [0.0, False]
        potential = behavior.potential()
        return [potential, potential > 0.0 and self.can_take(behavior.object_name)[0]]

    def catch_up(self) -> None:
        for behavior in list(self.host.running.values()):
            self.script.observe(behavior)
        self.park_when_idle()

    def park_when_idle(self) -> None:
        """A robot whose leaf is done waits with its arm at neutral, so its next leaf starts from there
        (it looks at the parts unoccluded without first backing off)."""
        from sim.pick_and_place import back_to_neutral

        idle = not self.host.running
        if idle and not self.parked:
            back_to_neutral(self.robot)
        self.parked = idle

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


class TeamWorldPart(RobotPart):
    """A team's one world: the PyBullet physics, every robot's body, the simulated human; follows the run's clock."""

    def build(self, scenario: Scenario, bus) -> None:
        from sim.human import parse_rules

        rules = parse_rules(scenario.human, self.world, source=f"{scenario.path}: human")  # one human: each rule fires once
        self.bodies = {name: TeamBody(self, name, scenario, bus, rules) for name in self.world.robots}
        for body in self.bodies.values():
            body.handled_by_human = self.handled_by_human
        self.speaking = next(iter(self.bodies.values()))  # whose cameras a fault's snapshot shows
        self.closest_m = math.inf
        self.contacts = 0
        self.clock = ClockFollower(bus, WORLD, on_time=[self._catch_up, self._percepts])

    @property
    def sensing(self):
        return self.speaking.sensing

    def handled_by_human(self, part: str) -> bool:
        return any(body.human.busy(part) for body in self.bodies.values())

    def _catch_up(self, clock_message: dict) -> None:
        if self.world.now < clock_message["t"]:
            self.world.advance_to(clock_message["t"])
            self._watch_robots()
        for body in self.bodies.values():
            body.catch_up()

    def _percepts(self, clock_message: dict) -> dict | None:
        """With the world's ready answer: what each robot perceives of the leaves the tree will want bids for."""
        if "sense" not in clock_message:
            return None
        return {"percepts": {name: body.host.potentials(clock_message["sense"]) for name, body in self.bodies.items()}}

    def _watch_robots(self) -> None:
        closest = self.world.robots_closest_m(CLOSEST_WATCH_M)
        self.closest_m = min(self.closest_m, closest)
        self.contacts += closest <= CONTACT_M

    def _on_ask(self, message) -> None:
        busy = any(body.human.busy() for body in self.bodies.values())
        self.bus.publish(ROBOT_STATUS_TOPIC, {"seq": message.payload["seq"], "human_busy": busy})

    def _snapshot(self, message) -> None:
        self.speaking = self.bodies.get(message.payload.get("robot"), self.speaking)
        super()._snapshot(message)

    def final_report(self) -> dict:
        return {**super().final_report(), "robots_closest_m": None if math.isinf(self.closest_m) else round(self.closest_m, 3),
                "robot_contacts": self.contacts}


class TeamMind:
    """One robot's controller: its view of the claims, its bids, and every command to its arm.

    It bids from what its body perceives (the world's ready answer) and
    what it knows of the claims (nothing for a leaf another robot works
    on), and passes the tree's commands on to its body and the body's step
    reports back.  Its own process in a run over Zenoh (``hrc node robot
    --name``): when it goes, its arm gets no more commands and the tree
    gives its leaves back to the pool.
    """

    def __init__(self, bus, name: str, nodes: list[str]) -> None:
        self.bus = bus
        self.name = name
        self.role = robot_role(name)
        self.clock = SimClock()
        self.claims = ClaimView(bus, name)
        bus.subscribe(CLOCK_TOPIC, lambda message: self.clock.advance_to(float(message.payload["t"])))
        bus.subscribe(ready_topic(WORLD), self._on_world_ready)
        bus.subscribe(sense_topic(self.role), lambda message: bus.publish(sense_topic(body_prefix(name)), message.payload))
        bus.subscribe(potentials_topic(body_prefix(name)), self._on_percepts)
        for node in nodes:
            bus.subscribe(command_topic(node, self.role), self._pass_on(step_to=False))
            bus.subscribe(step_topic(node, body_prefix(name)), self._pass_on(step_to=True))

    def close(self) -> None:
        pass  # it holds nothing but subscriptions

    def bid(self, node: str, potential: float, reachable: bool) -> float:
        """Nearer bids higher, out of reach much lower; nothing for a leaf another robot works on."""
        if self.claims.worked_on_by_other(node) or potential <= 0.0:
            return 0.0
        return bid_value(potential, reachable, busy=False)

    def _pass_on(self, step_to: bool):
        def relay(message) -> None:
            payload = message.payload
            node = payload["node"]
            if step_to:
                self.bus.publish(step_topic(node, self.role), payload)
                return
            self.bus.publish(command_topic(node, body_prefix(self.name)), payload)
            self.bus.publish(relayed_topic(self.name), {"seq": payload["seq"]})
        return relay

    def _bids(self, percepts: dict) -> dict[str, float]:
        return {node: self.bid(node, float(potential), bool(reachable)) for node, (potential, reachable) in percepts.items()}

    def _on_world_ready(self, message) -> None:
        payload = message.payload
        ready: dict = {"t": payload["t"]}
        percepts = payload.get("percepts", {}).get(self.name)
        if percepts is not None:
            ready["potentials"] = self._bids(percepts)
        self.bus.publish(ready_topic(self.role), ready)

    def _on_percepts(self, message) -> None:
        """The body's answer to the tree's question between cycles, passed on as bids."""
        payload = message.payload
        self.bus.publish(potentials_topic(self.role), {"seq": payload["seq"], "potentials": self._bids(payload["potentials"])})


class TeamDialoguePart(DialoguePart):
    """The one dialogue of a team: teammates first, then the human; one voice per robot; prompts queued."""

    def __init__(self, scenario: Scenario, bus, report, robots: list[str], recogniser: str | None = None) -> None:
        from dialogue.team import TeamDialogueManager
        from speech.tts import TtsSpeaker

        def manager(talk, listener, library):
            voices = {name: TtsSpeaker(voice=scenario.robot_voices.get(name, scenario.robot_voice), rate=scenario.robot_rate,
                                       out_dir=report.file(f"audio/prompts/{name}")) for name in robots}
            return TeamDialogueManager(KeptAudio(talk, report, bus), library, voices, listener, talk.talk_clock,
                                       robot_bus=bus)

        self._open(scenario, bus, report, recogniser, PromptQueue, manager)
