"""The simulated human: a hand that really moves parts, and a script that says when.

:class:`SimulatedHuman` moves a part with a "hand", a fixed constraint
between the part and the world whose pivot travels along a path in
simulated time (a world step hook), so every action is physical and shows
in the camera images frame by frame; nothing is a flag set behind the
robot's back.  Actions return at once; the hand finishes over the
following physics steps, while the robot runs or while the tree is paused.

:class:`HumanScript` holds rules loaded from data, e.g.::

    - when: {object: yellow_bar, event: step, step: 4}
      do: take_from_gripper
    - when: {object: purple_top, event: resolution, resolution: robot_finish}
      do: hand_over
    - when: {object: blue_leg, event: step, step: 6}
      do: take_away
      part: purple_top          # acts on another part than the one that triggers it

evaluated every control cycle against the running PickAndPlace and on the
bus messages ``*/resolution`` (event ``resolution``) and ``dialogue``
(event ``issue``).  Every rule that fires is told on ``human/action``
({rule, action, part, object, event, its step / resolution / issue, sim_t}), so a
run's summary says what the human really did (a campaign judges a drawn
fault by whether its rule fired).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sim.bullet import pb

from kit.errors import InputError
from architecture.messages import DIALOGUE_TOPIC, HUMAN_ACTION_TOPIC
from kit.schema import validate

from .human_rules import ACTION_ARGS, ACTIONS, EVENTS, HumanRuleFile, HumanRules  # noqa: F401 (the rules' schema)
from .pr2 import TOOL_LINK
from .world import World

HAND_FORCE = 300.0  # N: enough to pull a part out of the squeezing fingers
HAND_SPEED = 0.5  # m/s along the path
QUICK_SPEED = 1.0  # m/s for a quick slide just before the robot grasps
LIFT = 0.12  # m above the table when carrying
SETTLE_S = 0.3  # the hand stays still this long before letting go
STEADY_DAMPING = 2.0  # N s/m: how firmly a steadying hand damps a part's motion
HAND_OVER_APPROACH = 0.15  # m in front of the fingers where a hand-over starts sliding in
SOFT_HAND_FORCE = 8.0  # N: still carries the part's weight, but the closing fingers win
NUDGE_SPEED = 0.03  # m/s sideways until the part touches a fingertip
MAX_NUDGE = 0.05
AWAY_X = 1.25
TAKEN_AWAY_SPOT = (1.2, -1.8)  # on the floor, right of the table and behind the head camera's view  # the human's side of the table, beyond the robot's reach


class ScriptError(InputError):
    """A human script that cannot be used; the message names the rule and field."""


def _smooth(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3 - 2 * s)


class Hand:
    """One part carried along waypoints by a moving fixed constraint, then let go."""

    def __init__(self, world: World, part: str, waypoints, yaw: float, speed: float) -> None:
        self.world = world
        self.part = part
        self.yaw = yaw
        start = world.part_pose(part)[0]
        self.points = [start] + [np.asarray(p, dtype=float) for p in waypoints]
        self.lengths = [float(np.linalg.norm(b - a)) for a, b in zip(self.points, self.points[1:])]
        self.speed = speed
        self.t = 0.0
        self.settle = 0.0
        self.done = False
        self.constraint = pb.createConstraint(world.parts[part], -1, -1, -1, pb.JOINT_FIXED, (0, 0, 0), (0, 0, 0),
                                              start.tolist(), childFrameOrientation=world.part_pose(part)[1].tolist(),
                                              physicsClientId=world.client)
        self.move_to(start, HAND_FORCE)
        world.add_step_hook(self.tick)

    def position_at(self, t: float) -> np.ndarray:
        travelled = t * self.speed
        for a, b, length in zip(self.points, self.points[1:], self.lengths):
            if travelled <= length and length > 0:
                return a + (b - a) * _smooth(travelled / length)
            travelled -= length
        return self.points[-1]

    @property
    def path_time(self) -> float:
        return sum(self.lengths) / self.speed

    def move_to(self, target, force: float) -> None:
        pb.changeConstraint(self.constraint, jointChildPivot=list(target),
                            jointChildFrameOrientation=pb.getQuaternionFromEuler((0, 0, self.yaw)),
                            maxForce=force, physicsClientId=self.world.client)

    def tick(self) -> None:
        self.t += self.world.dt
        if self.t < self.path_time:
            self.move_to(self.position_at(self.t), HAND_FORCE)
            return
        self.arrived()

    def arrived(self) -> None:
        """At the end of the path: hold still a moment, then let go."""
        self.move_to(self.points[-1], HAND_FORCE)
        self.settle += self.world.dt
        if self.settle >= SETTLE_S:
            self.let_go()

    def let_go(self) -> None:
        if self.done:
            return
        self.done = True
        self.world.remove_step_hook(self.tick)
        pb.removeConstraint(self.constraint, physicsClientId=self.world.client)


class OfferingHand(Hand):
    """A hand-over: the part is brought between the open fingers and nudged sideways until it
    touches a fingertip (what the robot feels); when the fingers close the hand goes soft so
    they can centre the part, and it lets go once the grasp holds."""

    def __init__(self, world: World, part: str, waypoints, yaw: float, speed: float) -> None:
        super().__init__(world, part, waypoints, yaw, speed)
        self.nudge = 0.0

    def arrived(self) -> None:
        gripper = self.world.gripper
        if gripper.held == self.part:
            self.let_go()
            return
        rotation = np.array(pb.getMatrixFromQuaternion(self.world.link_pose(TOOL_LINK)[1])).reshape(3, 3)
        finger_axis = rotation[:, 1]
        if gripper.closed:  # the robot is closing on it: yield to the fingers
            self.move_to(self.world.tool_position(), SOFT_HAND_FORCE)
            return
        if not gripper.in_contact(self.part) and self.nudge < MAX_NUDGE:
            self.nudge += NUDGE_SPEED * self.world.dt
        self.move_to(self.world.tool_position() + self.nudge * finger_axis, HAND_FORCE)


class SteadyingHand:
    """A hand resting on a part while the robot positions it: damps its motion, and lets go
    once the robot, having held the part, has released it."""

    def __init__(self, world: World, part: str) -> None:
        self.world = world
        self.part = part
        self.robot_had_it = False
        self.done = False
        world.add_step_hook(self.tick)

    def tick(self) -> None:
        held = self.world.gripper.held == self.part
        self.robot_had_it = self.robot_had_it or held
        if self.robot_had_it and not held:
            self.let_go()
            return
        body = self.world.parts[self.part]
        velocity, _ = pb.getBaseVelocity(body, physicsClientId=self.world.client)
        force = [-STEADY_DAMPING * v for v in velocity]
        pb.applyExternalForce(body, -1, force, self.world.part_pose(self.part)[0].tolist(), pb.WORLD_FRAME,
                              physicsClientId=self.world.client)

    def let_go(self) -> None:
        if not self.done:
            self.done = True
            self.world.remove_step_hook(self.tick)


class SimulatedHuman:
    """Scripted actions on the parts; each really moves the part in the simulation."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.hands: dict[str, Hand | SteadyingHand] = {}
        self.log: list[tuple[float, str, str]] = []

    def busy(self, part: str | None = None) -> bool:
        hands = [self.hands[part]] if part in self.hands else ([] if part else list(self.hands.values()))
        return any(not h.done for h in hands)

    # -- the actions --------------------------------------------------

    def take_from_gripper(self, part: str, xyz=None) -> None:
        """Take the part out of the robot's gripper and put it down on the human's side (beyond reach)."""
        self._release_robot_grasp(part)
        here = self.world.part_pose(part)[0]
        target = self._resting(part, xyz if xyz is not None else (AWAY_X, here[1]))
        self._carry(part, [here + (0, 0, 0.05), target + (0, 0, LIFT), target], "take_from_gripper")

    def take_away(self, part: str, xyz=None) -> None:
        """Take the part off the table altogether and put it on the floor out of the robot's sight."""
        self._release_robot_grasp(part)
        here = self.world.part_pose(part)[0]
        spot = np.array(xyz if xyz is not None else TAKEN_AWAY_SPOT, dtype=float)
        floor = np.array([spot[0], spot[1], self.world.scene.parts[part].size[2] / 2])
        self._carry(part, [here + (0, 0, LIFT), np.array([here[0], spot[1], here[2] + LIFT]), floor + (0, 0, 0.05), floor],
                    "take_away")

    def move_part(self, part: str, xyz) -> None:
        """Slide the part quickly to ``xyz`` (x, y on the table), e.g. just before the robot grasps it."""
        here = self.world.part_pose(part)[0]
        target = self._resting(part, xyz)
        self._carry(part, [here + (0, 0, 0.005), target + (0, 0, 0.005), target], "move_part", speed=QUICK_SPEED)

    def put_back(self, part: str, xyz=None) -> None:
        """Put the part where the robot can reach it (its scene start by default)."""
        self._release_robot_grasp(part)
        here = self.world.part_pose(part)[0]
        target = self._resting(part, xyz if xyz is not None else self.world.scene.start_xyz(part))
        self._carry(part, [here + (0, 0, LIFT), target + (0, 0, LIFT), target], "put_back",
                    yaw=self.world.scene.parts[part].start.yaw)

    def place(self, part: str) -> None:
        """The human puts the part at its place target itself (human_finish)."""
        self._release_robot_grasp(part)
        here = self.world.part_pose(part)[0]
        target = np.array(self.world.scene.place_xyz(part))
        self._carry(part, [here + (0, 0, LIFT), target + (0, 0, LIFT), target], "place",
                    yaw=self.world.scene.parts[part].place.yaw)

    def hand_over(self, part: str) -> None:
        """Slide the part in between the open fingers, aligned with them, and hold it there until the robot grasps.

        It comes in level with the fingertips from the side away from the
        robot, so it never meets the palm or the table (see :class:`OfferingHand`).
        """
        world = self.world
        tool, yaw = world.tool_position(), world.tool_yaw()  # the hand aligns the part with the fingers
        entry = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        if entry[0] < 0:  # approach from the human's side of the gripper
            entry = -entry
        here = world.part_pose(part)[0]
        level = max(tool[2], here[2] + 0.02)
        approach = tool + HAND_OVER_APPROACH * entry
        self._carry(part, [np.array([here[0], here[1], level]), approach, tool], "hand_over", yaw=yaw, hand=OfferingHand)

    def hold(self, part: str) -> None:
        """Steady the part while the robot positions it; let go once the robot has released it."""
        self._log("hold", part)
        self.hands[part] = SteadyingHand(self.world, part)

    # -- helpers ------------------------------------------------------

    def _release_robot_grasp(self, part: str) -> None:
        if self.world.gripper.held == part:
            self.world.gripper.release()

    def _resting(self, part: str, xy) -> np.ndarray:
        return np.array([float(xy[0]), float(xy[1]), self.world.scene.part_z(part)])

    def _carry(self, part: str, waypoints, action: str, yaw: float | None = None, speed: float = HAND_SPEED,
               hand: type[Hand] = Hand) -> None:
        if part not in self.world.parts:
            raise KeyError(f"no part {part!r} in the scene")
        previous = self.hands.get(part)
        if previous is not None:
            previous.let_go()
        yaw = self.world.part_yaw(part) if yaw is None else yaw
        self._log(action, part)
        self.hands[part] = hand(self.world, part, waypoints, yaw, speed)

    def _log(self, action: str, part: str) -> None:
        self.log.append((round(self.world.now, 3), action, part))


@dataclass
class Rule:
    """When ``object``'s behaviour reaches ``step`` (or a resolution / issue about it arrives), do
    ``action`` to ``part`` (``object`` itself unless the rule names another part)."""

    object: str
    event: str
    action: str
    part: str = ""
    step: int | None = None
    resolution: str | None = None
    issue: str | None = None
    args: dict = field(default_factory=dict)
    times: int = 1
    fired: int = 0
    fired_in: tuple | None = None    # the attempt a step rule last fired in

    @property
    def spent(self) -> bool:
        return self.fired >= self.times


class HumanScript:
    """Rules for the simulated human, loaded from data and fired by steps and bus messages."""

    def __init__(self, human: SimulatedHuman, rules: list[Rule], bus=None, mine=None) -> None:
        self.human = human
        self.rules = rules
        #: which bus messages are about this human's robot (a team gives each robot a script over shared rules)
        self.mine = mine or (lambda payload: True)
        self.fired: list[tuple[float, str, str]] = []
        self.bus = bus
        if bus is not None:
            bus.subscribe("*/resolution", self._on_resolution)
            bus.subscribe(DIALOGUE_TOPIC, self._on_dialogue)

    @classmethod
    def from_data(cls, human: SimulatedHuman, data, bus=None, source: str = "human script") -> "HumanScript":
        """Rules checked by the schema (a scenario's, already checked, or plain data checked here against the world)."""
        return cls(human, parse_rules(data, human.world, source), bus)

    def observe(self, behavior) -> None:
        """Call once per control cycle with the running PickAndPlace.  A step rule fires once per attempt
        (the behaviour's ``activation``), however many cycles the step lasts: ``times: 2`` is two attempts."""
        attempt = (behavior.object_name, getattr(behavior, "activation", None))
        for rule in self.rules:
            if (rule.event == "step" and not rule.spent and rule.object == behavior.object_name
                    and behavior.step_index == rule.step and rule.fired_in != attempt):
                rule.fired_in = attempt
                self._fire(rule)

    def _on_resolution(self, message) -> None:
        payload = message.payload
        for rule in self.rules:
            if (rule.event == "resolution" and not rule.spent and _about(payload, rule.object)
                    and payload.get("resolution") == rule.resolution and self.mine(payload)):
                self._fire(rule)

    def _on_dialogue(self, message) -> None:
        payload = message.payload
        for rule in self.rules:
            if (rule.event == "issue" and not rule.spent and _about(payload, rule.object)
                    and payload.get("issue") == rule.issue and self.mine(payload)):
                self._fire(rule)

    def _fire(self, rule: Rule) -> None:
        rule.fired += 1
        target = rule.part or rule.object
        now = round(self.human.world.now, 3)
        self.fired.append((now, rule.action, target))
        getattr(self.human, rule.action)(target, **rule.args)
        if self.bus is not None:
            trigger = {"step": rule.step, "resolution": rule.resolution, "issue": rule.issue}[rule.event]
            self.bus.publish(HUMAN_ACTION_TOPIC, {"rule": self.rules.index(rule), "action": rule.action, "part": target,
                                            "object": rule.object, "event": rule.event, rule.event: trigger,
                                            "sim_t": now})


def parse_rules(data, world: World, source: str = "human script") -> list[Rule]:
    """The rules of a human script: a scenario's (already checked), or plain data checked against the world's parts."""
    if not all(isinstance(rule, HumanRuleFile) for rule in data or ()):
        data = validate(HumanRules, data, source, error=ScriptError, context={"parts": list(world.parts)})
    return [_rule(rule) for rule in data]


def _about(payload: dict, part: str) -> bool:
    return payload.get("object") == part


def _rule(rule: HumanRuleFile) -> Rule:
    when = rule.when
    return Rule(object=when.object, event=when.event, action=rule.do, part=rule.part or when.object, step=when.step,
                resolution=when.resolution, issue=when.issue, times=rule.times,
                args={} if rule.xyz is None else {"xyz": list(rule.xyz)})
