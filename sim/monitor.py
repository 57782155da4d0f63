"""The fault monitor of one PickAndPlace leaf: faults declared as data, seen by the cameras.

``PickAndPlace`` calls :meth:`FaultMonitor.check` every control cycle; the
monitor looks only at the faults whose step window contains the current
step, renders a camera only when a watched fault needs one (the forearm
camera at most every ``forearm_period_s`` simulated seconds), and returns
an :class:`~architecture.messages.Issue` the first time a fault is seen in
this activation, after publishing it itself (``report``, in a run the
leaf's ``<node>/issue`` publisher).  The simulator's ground truth is never read here: the
head camera says where the part is, the forearm camera whether it is in
the gripper, the robot's own joint state where its shoulder and tool are.

The faults (sim/faults.yaml):

- unreachable (step 0): the perceived part is beyond the reach radius of
  ``r_shoulder_pan_link``.
- missed (steps 1-4, once the gripper has closed): the part has not been
  at the tool point in any forearm frame since then.
- dropped (steps 4-5): the part was seen held and no longer is.
- positioning (step 5, minor): the part is on the needs-human list.

missed needs ``confirm_frames`` not-held frames in a row, so a single
noisy frame never raises it; dropped needs ``lost_frames`` frames in which
the part's coverage of the tool window has fallen below the held
threshold or under ``drop_ratio`` of its running level
(:class:`perception.held.GraspWatch`), which sees a falling part within
one control cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from kit.errors import InputError
from kit.validation import Checker
from kit.yaml_lines import read_yaml
from architecture.messages import Issue
from perception.held import GraspWatch, HeldCheck

DEFAULT_FAULTS = Path(__file__).with_name("faults.yaml")
SHOULDER_LINK = "r_shoulder_pan_link"
MAX_STEP = 8


class FaultsFileError(InputError):
    """A faults file that cannot be used; the message names file and field."""


@dataclass(frozen=True)
class FaultSpec:
    name: str
    from_step: int
    to_step: int
    check: str
    pauses: bool = True
    gripper_closed: bool = False

    def watches(self, step: int, gripper_closed: bool) -> bool:
        return self.from_step <= step <= self.to_step and (gripper_closed or not self.gripper_closed)


@dataclass(frozen=True)
class FaultConfig:
    faults: tuple[FaultSpec, ...]
    needs_human: tuple[str, ...] = ()
    forearm_period_s: float = 0.02
    confirm_frames: int = 2
    lost_frames: int = 1
    drop_ratio: float = 0.8
    path: Path | None = None


# -- the checks a fault can name -------------------------------------------

def _beyond_reach(monitor: "FaultMonitor", pnp) -> bool:
    distance = monitor.perceived_reach_distance()
    return distance is not None and distance > monitor.reach_radius


def _never_held(monitor: "FaultMonitor", pnp) -> bool:
    return not monitor.grasp.seen_held and monitor.not_held_streak >= monitor.config.confirm_frames


def _lost_from_gripper(monitor: "FaultMonitor", pnp) -> bool:
    return monitor.grasp.seen_held and monitor.lost_streak >= monitor.config.lost_frames


def _needs_human(monitor: "FaultMonitor", pnp) -> bool:
    return monitor.object_name in monitor.needs_human


CHECKS: dict[str, Callable[["FaultMonitor", object], bool]] = {
    "beyond_reach": _beyond_reach,
    "never_held": _never_held,
    "lost_from_gripper": _lost_from_gripper,
    "needs_human": _needs_human,
}
#: checks that look at the forearm camera
FOREARM_CHECKS = ("never_held", "lost_from_gripper")


# -- the faults file --------------------------------------------------------

def load_faults(path: str | Path | None = None) -> FaultConfig:
    """Read and validate a faults YAML file (sim/faults.yaml by default)."""
    path = Path(path) if path else DEFAULT_FAULTS
    data = read_yaml(path, "faults file", FaultsFileError)
    return _read_config(path, data)


def _read_config(path: Path, data) -> FaultConfig:
    checker = Checker(path, FaultsFileError)
    fail = checker.fail
    if not isinstance(data, dict) or not isinstance(data.get("faults"), list) or not data["faults"]:
        raise fail("faults", "expected a list of faults")
    checker.known_fields(data, ("faults", "needs_human", "forearm_period_s", "confirm_frames", "lost_frames", "drop_ratio"))
    faults = []
    for i, entry in enumerate(data["faults"]):
        where = f"faults[{i}]"
        if not isinstance(entry, dict):
            raise fail(where, "expected a mapping with name, from_step, to_step, check")
        checker.known_fields(entry, ("name", "from_step", "to_step", "check", "pauses", "gripper_closed"), where)
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            raise fail(f"{where}.name", "expected a fault name")
        steps = []
        for key in ("from_step", "to_step"):
            value = entry.get(key)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_STEP:
                raise fail(f"{where}.{key}", f"expected a step 0..{MAX_STEP}, got {value!r}")
            steps.append(value)
        if steps[0] > steps[1]:
            raise fail(f"{where}.to_step", f"step {steps[1]} comes before from_step {steps[0]}")
        check = entry.get("check")
        if check not in CHECKS:
            raise fail(f"{where}.check", f"unknown check {check!r}; expected one of {', '.join(CHECKS)}")
        flags = {}
        for key, default in (("pauses", True), ("gripper_closed", False)):
            value = entry.get(key, default)
            if not isinstance(value, bool):
                raise fail(f"{where}.{key}", f"expected true or false, got {value!r}")
            flags[key] = value
        faults.append(FaultSpec(name, steps[0], steps[1], check, **flags))
    names = [f.name for f in faults]
    if len(set(names)) != len(names):
        raise fail("faults", f"fault {next(n for n in names if names.count(n) > 1)!r} is declared twice")
    needs_human = data.get("needs_human", [])
    if not isinstance(needs_human, list) or not all(isinstance(n, str) for n in needs_human):
        raise fail("needs_human", "expected a list of part names")
    period = data.get("forearm_period_s", 0.02)
    if isinstance(period, bool) or not isinstance(period, (int, float)) or not 0 < period <= 1:
        raise fail("forearm_period_s", f"expected seconds in (0, 1], got {period!r}")
    frames = {}
    for key, default in (("confirm_frames", 2), ("lost_frames", 1)):
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 10:
            raise fail(key, f"expected a whole number 1..10, got {value!r}")
        frames[key] = value
    ratio = data.get("drop_ratio", 0.8)
    if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not 0 < ratio < 1:
        raise fail("drop_ratio", f"expected a fraction in (0, 1), got {ratio!r}")
    return FaultConfig(tuple(faults), tuple(needs_human), float(period), frames["confirm_frames"],
                       frames["lost_frames"], float(ratio), path)


# -- the monitor -------------------------------------------------------------

@dataclass
class Observation:
    """One forearm check, kept for tests, pictures and the benchmark."""

    sim_t: float
    step: int
    check: HeldCheck
    state: str


class FaultMonitor:
    """Watches one leaf's faults while it runs; ``check(pnp)`` every control cycle."""

    def __init__(self, world, object_name: str, faults: FaultConfig | None = None, cameras=None,
                 needs_human: list[str] | tuple[str, ...] | None = None, report=None) -> None:
        self.world = world
        self.report = report
        self.object_name = object_name
        self.config = faults or load_faults()
        if cameras is None:
            from .sensing import Sensing
            cameras = Sensing(world)
        self.cameras = cameras
        self.needs_human = tuple(self.config.needs_human if needs_human is None else needs_human)
        self.reach_radius = float(getattr(getattr(world, "scene", None), "reach_radius", 0.88))
        self.issues: list[tuple[float, Issue]] = []
        self.observations: list[Observation] = []
        self.start()

    def start(self) -> None:
        """A new activation: every fault may fire once again."""
        self.fired: set[str] = set()
        self.grasp = GraspWatch(self.config.drop_ratio)
        self.not_held_streak = 0
        self.lost_streak = 0
        self._last_forearm_t = -math.inf
        self._reach_distance: float | None = None
        self._activation = None


    def check(self, pnp) -> Issue | None:
        """The first fault seen this cycle that has not fired in this activation, or None."""
        self._follow_activation(pnp)
        step = int(pnp.step_index)
        closed = bool(pnp.gripper_closed)
        watched = [f for f in self.config.faults if f.name not in self.fired and f.watches(step, closed)]
        if not watched:
            return None
        if any(f.check in FOREARM_CHECKS for f in watched):
            self._observe_forearm(step)
        for fault in watched:
            if CHECKS[fault.check](self, pnp):
                self.fired.add(fault.name)
                issue = Issue(issue=fault.name, object=self.object_name, step=step, pauses=fault.pauses,
                              detail=self._evidence(fault.check))
                self.issues.append((self.world.now, issue))
                if self.report is not None:
                    self.report(issue)
                return issue
        return None

    def _follow_activation(self, pnp) -> None:
        """Start afresh when the leaf says it is a new activation (if it says)."""
        activation = getattr(pnp, "activation", None)
        if activation is not None and activation != self._activation:
            fresh = self._activation is not None
            if fresh:
                self.start()
            self._activation = activation

    def _evidence(self, check: str) -> str:
        """One line on what the cameras showed, for logs and reports."""
        last = self.observations[-1].check if self.observations else None
        if check == "beyond_reach":
            return f"seen {self._reach_distance:.2f} m from the shoulder; the arm reaches {self.reach_radius:.2f} m"
        if check == "never_held" and last is not None:
            return (f"not at the tool point in {self.not_held_streak} forearm frames since the gripper closed "
                    f"(coverage {last.score:.2f}, inside {last.inside_share:.2f})")
        if check == "lost_from_gripper" and last is not None:
            return f"tool-window coverage fell from {self.grasp.level:.2f} to {last.score:.2f}"
        if check == "needs_human":
            return "on the list of parts a human aligns"
        return ""

    # -- what the cameras say ---------------------------------------------
    def perceived_reach_distance(self) -> float | None:
        """Distance from the shoulder to the part's first clear sighting (head camera), measured once.

        While the arm still hides the part (it is backing off to look), a
        sighting that could not be completed is not trusted; the monitor
        looks again next cycle.
        """
        if self._reach_distance is None:
            position = self._clear_position()
            if position is not None:
                shoulder = self._in_base_frame(self.world.link_pose(SHOULDER_LINK)[0])
                self._reach_distance = float(np.linalg.norm(np.asarray(position) - shoulder))
        return self._reach_distance

    def _clear_position(self):
        sighting_of = getattr(self.cameras, "sighting", None)
        if sighting_of is None:
            return self.cameras.locate(self.object_name)
        sighting = sighting_of(self.object_name)
        if sighting is None or (sighting.occluded and not sighting.completed):
            return None
        return sighting.centre

    def _in_base_frame(self, point) -> np.ndarray:
        from .cameras import base_pose
        return (np.linalg.inv(base_pose(self.world)) @ np.append(point, 1.0))[:3]

    def _observe_forearm(self, step: int) -> None:
        now = self.world.now
        if now - self._last_forearm_t < self.config.forearm_period_s - 1e-9:
            return
        self._last_forearm_t = now
        held = self.cameras.held(self.object_name)
        state = self.grasp.update(held)
        self.observations.append(Observation(now, step, held, state))
        self.not_held_streak = self.not_held_streak + 1 if state == GraspWatch.NOT_HELD else 0
        self.lost_streak = self.lost_streak + 1 if state == GraspWatch.LOST else 0
