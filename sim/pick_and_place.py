"""``PickAndPlace(object)``: the paper's eight-step skill, as a tree behaviour.

Steps: 1 above pick, 2 to pick, 3 close gripper, 4 back above pick,
5 above place, 6 to place, 7 open gripper, 8 back above place; before
step 1 (step_index 0) the arm first backs off to its neutral pose if it is
elsewhere, so that the head camera sees the part unoccluded.  One call of
:meth:`PickAndPlace.step` is one control cycle (``world.cycle_s``): it asks
the fault monitor and moves the current motion on.  In a run the run's
clock moves the world's physics (``steps_physics=False``); on its own, for
tools and tests, the behaviour runs one cycle of physics per step itself.
Every motion has a deadline, so the skill never hangs, and it reports
SUCCESS only when the part is seen at its place target.

Faults: a pausing issue (missed, dropped) opens the gripper and sends the
arm to its neutral pose to wait; unreachable waits where it is, fingers
open.  ``resolve`` waits for the part the human is handling to come to
rest, then carries on: if it is between the fingers (handed over) from
closing the gripper and carrying it to the place, otherwise from step 1 at
the part's newly perceived position.  A positioning issue is minor: it
only slows steps 5-6, back to normal speed at step 8.  An attempt after a
``robot_retry`` (the robot has asked the human to put the part back)
first waits, fault watching off, for the part to lie still where the
robot can see it, so that it never picks at a place the part is being
carried away from; then it starts as any attempt does, at step 0.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Callable

import numpy as np

from architecture.behavior import Behavior, Status
from architecture.messages import COLLAB_FINISH, ROBOT_FINISH, Issue

from .pr2 import MAX_OPENING, RIGHT_ARM_JOINTS
from .world import World

STEP_NAMES = {
    0: "back to neutral to look", 1: "above pick", 2: "to pick", 3: "close gripper", 4: "back above pick",
    5: "above place", 6: "to place", 7: "open gripper", 8: "back above place",
}
FULL_PLAN = (1, 2, 3, 4, 5, 6, 7, 8)
HANDED_OVER_PLAN = (3, 5, 6, 7, 8)  # the part is already between the fingers
LOOK = 0  # before step 1: back to neutral, out of the head camera's view, so the part is seen whole
LOOK_DISTANCE = 0.05  # m from neutral beyond which the arm backs off before looking
APPROACH_HEIGHT = 0.10  # m above the part's resting height for steps 1, 4, 5, 8
RELEASE_HEIGHT = 0.004  # m above the resting height where the part is let go
SPEED = 0.2  # m/s of the tool, normal
SLOW_FACTOR = 0.3  # collaborative positioning speed, relative
CLOSE_S, OPEN_S = 0.6, 0.4
PLACE_FLIP_MARGIN = math.pi / 4  # rad a flipped place yaw must save before it is used (ties keep the scene's)
OPEN_MARGIN = 0.03  # opened this much wider than the part before grasping
PLACE_TOLERANCE = 0.03  # m, perceived part centre to place target (blob centroids are 1-2 cm off)
NEUTRAL_SPEED = 1.0  # rad/s per joint when the arm backs off to neutral
HUMAN_WAIT_S = 20.0  # after a resolution, how long the robot waits for the human's part to come to rest
STILL_CYCLES = 20  # control cycles a put-down part must keep still (1 s) before the robot picks it again
STILL_DISTANCE = 0.002  # m per cycle that still counts as still
RESTING_TOLERANCE = 0.04  # m between the perceived height and the part lying on the table
TOUCH_CYCLES = 4  # control cycles of contact with the open gripper that mean "handed over"

ARRIVAL_TOLERANCE = 0.005  # m between the tool and its goal
GRACE_S = 2.0  # time allowed beyond the planned duration to settle
MIN_DURATION_S = 0.3

Locate = Callable[[str], "np.ndarray | None"]


class Progress(Enum):
    MOVING = "moving"
    DONE = "done"
    FAILED = "failed"


def _smooth(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3 - 2 * s)


class CartesianMotion:
    """The tool along a straight line, pointing down, its yaw turning smoothly.

    Straight lines keep the gripper (and a held part) above the table and
    the other parts; IK is solved every cycle seeded with the last answer,
    so the arm stays on one continuous branch.
    """

    def __init__(self, world: World, goal, goal_yaw: float, speed: float, reason: str) -> None:
        self.world = world
        self.kinematics = world.kinematics
        self.start = world.tool_position()
        self.goal = np.asarray(goal, dtype=float)
        self.start_yaw = world.tool_yaw()
        self.goal_yaw = self.start_yaw + math.remainder(goal_yaw - self.start_yaw, 2 * math.pi)
        self.speed = speed
        self.elapsed = 0.0
        self.seed = [world.joint_position(n) for n in RIGHT_ARM_JOINTS]
        self.reason = reason
        self.failure = ""
        self._length = float(np.linalg.norm(self.goal - self.start)) + abs(self.goal_yaw - self.start_yaw) * 0.1
        self._progress_s = 0.0  # path parameter advanced in distance units, so speed can change mid-way

    @property
    def duration(self) -> float:
        return max(MIN_DURATION_S, self._length / self.speed)

    def feasible(self) -> bool:
        """Solve the goal once up front so that an impossible motion fails at once."""
        if not self.world.reachable(self.goal):
            self.failure = f"{self.reason}: goal {np.round(self.goal, 3).tolist()} is beyond reach"
            return False
        if self.kinematics.solve(self.goal, self.goal_yaw, seed=self.seed) is None:
            self.failure = f"{self.reason}: no IK solution for {np.round(self.goal, 3).tolist()}"
            return False
        return True

    def advance(self, dt: float) -> Progress:
        self.elapsed += dt
        self._progress_s = min(1.0, self._progress_s + dt / self.duration)
        s = _smooth(self._progress_s)
        point = self.start + (self.goal - self.start) * s
        yaw = self.start_yaw + (self.goal_yaw - self.start_yaw) * s
        solution = self.kinematics.solve(point, yaw, seed=self.seed)
        if solution is None:
            self.failure = f"{self.reason}: no IK solution on the way at {np.round(point, 3).tolist()}"
            return Progress.FAILED
        self.seed = list(solution.joints)
        self.world.set_joint_targets(dict(zip(RIGHT_ARM_JOINTS, solution.joints)))
        return self._arrival()

    def _arrival(self) -> Progress:
        if self._progress_s < 1.0:
            return Progress.MOVING
        error = float(np.linalg.norm(self.world.tool_position() - self.goal))
        if error <= ARRIVAL_TOLERANCE:
            return Progress.DONE
        if self.elapsed > self.duration + GRACE_S:
            self.failure = f"{self.reason}: did not arrive ({error * 1000:.0f} mm short after {self.elapsed:.1f} s)"
            return Progress.FAILED
        return Progress.MOVING


class GripperMotion:
    """Open or close the fingers and give them time to get there.

    Closing tries to make the grasp hold every cycle (it holds only once
    both fingertips touch the part); a close that finds nothing still
    finishes, holding nothing, so that the fault monitor can see the miss.
    """

    def __init__(self, world: World, part: str, close: bool, duration: float) -> None:
        self.world = world
        self.part = part
        self.close = close
        self.duration = duration
        self.elapsed = 0.0
        self.failure = ""
        self.speed = 1.0
        if close:
            world.gripper.close_on(part)
        else:
            world.gripper.open(min(MAX_OPENING, world.scene.parts[part].size[1] + OPEN_MARGIN))

    def feasible(self) -> bool:
        return True

    def advance(self, dt: float) -> Progress:
        self.elapsed += dt
        if self.close and self.world.gripper.held is None:
            self.world.gripper.attach(self.part)
        return Progress.DONE if self.elapsed >= self.duration else Progress.MOVING


class WaitForHuman:
    """After a resolution: wait for the human's turn to end, then say where the part is.

    Handed over: the robot feels the part against its open fingers (contact
    with a gripper link) for a moment.  Put back: the perceived part has
    kept still at resting height on the table for a second.  The robot then
    closes on it or picks it again from step 1; a human who never finishes
    makes this fail at its deadline.
    """

    def __init__(self, behavior: "PickAndPlace", before_attempt: bool = False) -> None:
        self.behavior = behavior
        #: before a new attempt (after a retry) rather than to carry on after a resolution
        self.before_attempt = before_attempt
        self.elapsed = 0.0
        self.still = 0
        self.touching = 0
        self.last: np.ndarray | None = None
        self.in_hand = False
        self.failure = ""
        self.speed = 1.0

    def feasible(self) -> bool:
        return True

    def advance(self, dt: float) -> Progress:
        self.elapsed += dt
        b = self.behavior
        self.touching = self.touching + 1 if b.world.gripper.in_contact(b.object_name) else 0
        if self.touching >= TOUCH_CYCLES:
            self.in_hand = True
            return Progress.DONE
        if self._lying_still(b):
            return Progress.DONE
        if self.elapsed > HUMAN_WAIT_S:
            self.failure = (f"{b.object_name} did not come to rest where it can be seen within {HUMAN_WAIT_S:.0f} s"
                            if self.before_attempt else
                            f"{b.object_name} was neither handed over nor put down within {HUMAN_WAIT_S:.0f} s")
            return Progress.FAILED
        return Progress.MOVING

    def _lying_still(self, b: "PickAndPlace") -> bool:
        seen = b.locate(b.object_name)
        if seen is None:
            self.still = 0
            return False
        seen = np.asarray(seen, dtype=float)
        resting = abs(seen[2] - b.world.scene.part_z(b.object_name)) < RESTING_TOLERANCE
        moved = math.inf if self.last is None else float(np.linalg.norm(seen - self.last))
        self.still = self.still + 1 if (resting and moved <= STILL_DISTANCE) else 0
        self.last = seen
        return self.still >= STILL_CYCLES


def back_to_neutral(world: World) -> None:
    """Send the right arm to its neutral pose, out of the head camera's view (joint targets: the physics moves it)."""
    neutral = world.kinematics.neutral_configuration()
    world.set_joint_targets(dict(zip(RIGHT_ARM_JOINTS, neutral)), max_velocity=NEUTRAL_SPEED)


class PickAndPlace(Behavior):
    """Pick ``object_name`` where it is perceived and put it at its scene place target."""

    def __init__(self, world: World, object_name: str, monitor=None, locate: Locate | None = None,
                 slow: bool = False, place_tolerance: float = PLACE_TOLERANCE, steps_physics: bool = True) -> None:
        if object_name not in world.parts:
            raise KeyError(f"no part {object_name!r} in the scene {world.scene.path}")
        super().__init__(object_name)
        self.world = world
        self.monitor = monitor
        self.locate: Locate = locate or (lambda name: world.part_pose(name)[0])
        self.slow = slow
        self.place_tolerance = place_tolerance
        self.steps_physics = steps_physics
        self.status = Status.IDLE
        self.step_index = 0
        # changes at every start() and every resumption after a human's turn, so that
        # a monitor watches each attempt afresh
        self.activation = 0
        self.paused = False
        self.failure = ""
        self.issues: list[Issue] = []
        self._plan: list[int] = []
        self._motion = None
        self._slow_positioning = False
        self._closed = False
        self._pick_xyz: np.ndarray | None = None
        self._pick_yaw = 0.0
        self._grasp_yaw_offset = 0.0  # tool yaw minus part yaw while held
        self._place_tool_yaw: float | None = None  # chosen at step 5, kept for steps 6 and 8
        self._retried = False  # the last attempt was abandoned: the human may still be putting the part back

    # -- what the tree and the monitor read ----------------------------

    @property
    def gripper_closed(self) -> bool:
        """True once step 3 has finished closing the fingers, until they open again."""
        return self._closed and self.world.gripper.closed

    @property
    def holding(self) -> bool:
        return self.world.gripper.held == self.object_name

    @property
    def waiting_for_human(self) -> bool:
        """After a resolution, until the part the human handles comes to rest (no fault watching meanwhile)."""
        return isinstance(self._motion, WaitForHuman)

    @property
    def slow_now(self) -> bool:
        return self.step_index in (5, 6) and (self.slow or self._slow_positioning)

    def potential(self) -> float:
        """1 / (1 + d), d the 3D distance from the gripper to the part as perceived; 0 if unseen."""
        seen = self.locate(self.object_name)
        if seen is None:
            return 0.0
        d = float(np.linalg.norm(self.world.tool_position() - np.asarray(seen, dtype=float)))
        return 1.0 / (1.0 + d)

    # -- the behaviour interface ---------------------------------------

    def start(self) -> None:
        self.activation += 1
        self.status = Status.RUNNING
        self.step_index = 0
        self.paused = False
        self.failure = ""
        self._plan = [LOOK, *FULL_PLAN]
        self._motion = WaitForHuman(self, before_attempt=True) if self._retried else None
        self._retried = False
        self._slow_positioning = False
        self._closed = False

    def step(self) -> Status:
        if self.status is not Status.RUNNING:
            return self.status
        if not self.paused and self.monitor is not None and not self.waiting_for_human:
            issue = self.monitor.check(self)
            if issue is not None:
                self._on_issue(issue)
        if not self.paused:
            self._advance_plan()
        if self.steps_physics:
            self.world.cycle()
        return self.status

    def run_to_step(self, index: int) -> Status:
        """Step until the plan reaches step ``index`` or the behaviour stops running.

        For tools and tests that need the robot part-way through a pick
        (holding a part, carrying it) without a task tree around it.
        """
        while self.step_index < index and self.step() is Status.RUNNING:
            pass
        return self.status

    def resolve(self, resolution: str) -> None:
        if resolution not in (ROBOT_FINISH, COLLAB_FINISH):
            raise ValueError(f"resolve() takes robot_finish or collab_finish, not {resolution!r}")
        if resolution == COLLAB_FINISH:
            self._slow_positioning = True
        if not self.paused:
            return  # a minor issue: the run goes on, now slow for steps 5-6
        self.paused = False
        self._plan = []
        self._motion = WaitForHuman(self)

    def reset(self) -> None:
        self.world.gripper.open()
        self._back_to_neutral()
        self.status = Status.IDLE
        self.step_index = 0
        self.paused = False
        self._plan = []
        self._motion = None
        self._slow_positioning = False
        self._closed = False
        self._retried = True

    # -- faults ---------------------------------------------------------

    def _on_issue(self, issue: Issue) -> None:
        self.issues.append(issue)  # the monitor has published it
        if not issue.pauses:
            if issue.issue == "positioning":
                self._slow_positioning = True
            return
        self.paused = True
        self._motion = None
        self.world.gripper.open()  # ready for a hand-over, and a missed or dropped part is let go
        if self.step_index > 0:  # missed or dropped: wait out of the way; unreachable waits where it is
            self._back_to_neutral()

    def _back_to_neutral(self) -> None:
        back_to_neutral(self.world)

    # -- the eight steps ------------------------------------------------

    def _advance_plan(self) -> None:
        if self._motion is None and not self._start_next_step():
            return
        if isinstance(self._motion, CartesianMotion):
            self._motion.speed = SPEED * (SLOW_FACTOR if self.slow_now else 1.0)
        progress = self._motion.advance(self.world.cycle_s)
        if progress is Progress.FAILED:
            self._fail(self._motion.failure)
            return
        if progress is not Progress.DONE:
            return
        finished, self._motion = self._motion, None
        if self.step_index == 3:
            self._closed = True
        if self.step_index == 8:
            self._slow_positioning = False
        if isinstance(finished, WaitForHuman) and finished.before_attempt:
            return  # the part lies still: next cycle the attempt starts at step 0, its faults watched
        if isinstance(finished, WaitForHuman):
            # start the next step at once: the monitor must never see "step 0" again in this run
            self._resume_after_human(finished.in_hand)
            self._start_next_step()

    def _start_next_step(self) -> bool:
        """Pop and plan the next step; False if there is none (the run ends) or it cannot be done."""
        if not self._plan:
            self._finish()
            return False
        self.step_index = self._plan.pop(0)
        if self.step_index == LOOK and np.linalg.norm(self.world.tool_position() - self.world.neutral_tool_position) <= LOOK_DISTANCE:
            return self._start_next_step()
        if self.step_index in (1, 7):
            self._closed = False
        self._motion = self._plan_step(self.step_index)
        if self._motion is None or not self._motion.feasible():
            self._fail(self._motion.failure if self._motion else self.failure)
            return False
        return True

    def _resume_after_human(self, in_hand: bool) -> None:
        self.activation += 1
        if in_hand:
            self._plan = list(HANDED_OVER_PLAN)
            self._grasp_yaw_offset = 0.0  # a handed-over part is aligned with the fingers
        else:
            self._plan = list(FULL_PLAN)

    def _plan_step(self, step: int):
        name = self.object_name
        reason = f"step {step} ({STEP_NAMES[step]}) of {name}"
        if step == LOOK:
            return CartesianMotion(self.world, self.world.neutral_tool_position, self.world.tool_yaw(), SPEED, reason)
        if step == 1:
            seen = self.locate(name)
            if seen is None:
                self.failure = f"{reason}: {name} is not seen"
                return None
            self._pick_xyz = np.array([seen[0], seen[1], self.world.scene.part_z(name)])
            self._pick_yaw = self._choose_grasp_yaw(self.world.scene.parts[name].start.yaw)
            self._grasp_yaw_offset = 0.0  # the parts are symmetric boxes: either grasp places them the same
            self.world.gripper.open(min(MAX_OPENING, self.world.scene.parts[name].size[1] + OPEN_MARGIN))
            return CartesianMotion(self.world, self._above(self._pick_xyz), self._pick_yaw, SPEED, reason)
        if step == 2:
            return CartesianMotion(self.world, self._pick_xyz, self._pick_yaw, SPEED, reason)
        if step == 3:
            return GripperMotion(self.world, name, close=True, duration=CLOSE_S)
        if step == 4:
            return CartesianMotion(self.world, self._above(self._pick_xyz), self._pick_yaw, SPEED, reason)
        place = np.array(self.world.scene.place_xyz(name))
        if step == 5 or self._place_tool_yaw is None:
            self._place_tool_yaw = self._choose_place_yaw(self.world.scene.parts[name].place.yaw + self._grasp_yaw_offset)
        place_tool_yaw = self._place_tool_yaw
        if step == 5:
            return CartesianMotion(self.world, self._above(place), place_tool_yaw, SPEED, reason)
        if step == 6:
            return CartesianMotion(self.world, place + (0, 0, RELEASE_HEIGHT), place_tool_yaw, SPEED, reason)
        if step == 7:
            return GripperMotion(self.world, name, close=False, duration=OPEN_S)
        return CartesianMotion(self.world, self._above(place), place_tool_yaw, SPEED, reason)

    def _choose_grasp_yaw(self, part_yaw: float) -> float:
        """Of the two grasps across the part (yaw and yaw + pi), the one nearer the wrist's current roll."""
        current = self.world.tool_yaw()
        options = (part_yaw, part_yaw + math.pi)
        return min(options, key=lambda y: abs(math.remainder(y - current, 2 * math.pi)))

    def _choose_place_yaw(self, place_yaw: float) -> float:
        """The parts are symmetric boxes, so yaw and yaw + pi place them the same: the one that spares the
        wrist a half-turn (a robot facing the other way grasps at yaw + pi); the scene's unless clearly farther."""
        current = self.world.tool_yaw()
        turn = abs(math.remainder(place_yaw - current, 2 * math.pi))
        flipped = abs(math.remainder(place_yaw + math.pi - current, 2 * math.pi))
        return place_yaw + math.pi if flipped < turn - PLACE_FLIP_MARGIN else place_yaw

    def _above(self, xyz) -> np.ndarray:
        return np.asarray(xyz, dtype=float) + (0, 0, APPROACH_HEIGHT)

    def _finish(self) -> None:
        seen = self.locate(self.object_name)
        target = np.array(self.world.scene.place_xyz(self.object_name))
        if self.holding:
            self._fail(f"{self.object_name} is still in the gripper after step 8")
        elif seen is None:
            self._fail(f"{self.object_name} is not seen after placing it")
        elif np.linalg.norm(np.asarray(seen)[:2] - target[:2]) > self.place_tolerance:
            off = np.linalg.norm(np.asarray(seen)[:2] - target[:2])
            self._fail(f"{self.object_name} is {off * 100:.1f} cm from its place target")
        else:
            self.status = Status.SUCCESS

    def _fail(self, why: str) -> None:
        self.failure = why
        self.status = Status.FAILURE
        self._motion = None
