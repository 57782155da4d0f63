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
from typing import Callable, Literal

import numpy as np

from pydantic import Field, field_validator, model_validator

from kit.errors import InputError
from kit.schema import Bounds, Flag, Name, Problem, Schema, Text, load
from architecture.messages import FAILURE_ISSUE, Issue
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
    frames: int | None = None      # frames in a row the check must see; None: the file's confirm / lost frames
    dialogue: str | None = None    # the dialogue that handles it; None: the one named like the fault
    description: str = ""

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

    def names(self) -> list[str]:
        return [fault.name for fault in self.faults]

    def dialogue_of(self, name: str) -> str:
        """The dialogue that talks fault ``name`` through."""
        fault = next((f for f in self.faults if f.name == name), None)
        return (fault.dialogue if fault else None) or name


# -- the checks a fault can name -------------------------------------------

def _beyond_reach(monitor: "FaultMonitor", pnp, fault: FaultSpec) -> bool:
    distance = monitor.perceived_reach_distance()
    return distance is not None and distance > monitor.reach_radius


def _never_held(monitor: "FaultMonitor", pnp, fault: FaultSpec) -> bool:
    return not monitor.grasp.seen_held and monitor.not_held_streak >= (fault.frames or monitor.config.confirm_frames)


def _lost_from_gripper(monitor: "FaultMonitor", pnp, fault: FaultSpec) -> bool:
    return monitor.grasp.seen_held and monitor.lost_streak >= (fault.frames or monitor.config.lost_frames)


def _needs_human(monitor: "FaultMonitor", pnp, fault: FaultSpec) -> bool:
    return monitor.object_name in monitor.needs_human


CHECKS: dict[str, Callable[["FaultMonitor", object, FaultSpec], bool]] = {
    "beyond_reach": _beyond_reach,
    "never_held": _never_held,
    "lost_from_gripper": _lost_from_gripper,
    "needs_human": _needs_human,
}
#: checks that look at the forearm camera
FOREARM_CHECKS = ("never_held", "lost_from_gripper")
#: what each check observes, for the faults file's reference
CHECK_DESCRIPTIONS = {
    "beyond_reach": "(head camera) the part's first clear sighting is farther from r_shoulder_pan_link than the scene's reach_radius",
    "never_held": "(forearm camera) the part has not been at the tool point in any frame since the gripper closed",
    "lost_from_gripper": "(forearm camera) the part was seen held and is no longer at the tool point, or its coverage "
                         "fell under drop_ratio of its level",
    "needs_human": "the part is on the needs_human list",
}


# -- the faults file --------------------------------------------------------

STEP = Bounds(0, MAX_STEP, whole=True)
FRAMES = Bounds(1, 10, whole=True)
FOREARM_PERIOD_S = Bounds(0.0, 1.0, low_open=True)
DROP_RATIO = Bounds(0.0, 1.0, low_open=True, high_open=True)


class FaultFile(Schema):
    """One fault type: what the monitor watches, when, and what it means."""

    name: Name = Field(description="the fault's name: the `issue` of its messages, scenario answers and dialogue")
    description: Text = Field("", description="what happened, for people")
    from_step: STEP.typed(description="first step watched (0 started, 1 above pick, 2 to pick, 3 close "
                                    "gripper, 4 back above pick, 5 above place, 6 to place, 7 open gripper, 8 back up)")
    to_step: STEP.typed(description="last step watched (inclusive)")
    check: Literal[tuple(CHECK_DESCRIPTIONS)] = Field(description="what the monitor observes (see below)")
    gripper_closed: Flag = Field(False, description="watched only once the gripper has closed")
    pauses: Flag = Field(True, description="true: a major fault, the leaf holds until the dialogue resolves it; "
                         "false: minor, talk while the task goes on")
    frames: FRAMES.typed(
        optional=True, description="forearm frames in a row the check must see (default: `confirm_frames` for "
        "`never_held`, `lost_frames` for `lost_from_gripper`)")
    dialogue: Name | None = Field(None, description="the dialogue that handles it (default: the one whose `issue` is "
                                  "the fault's name)")

    @model_validator(mode="after")
    def _steps_in_order(self) -> "FaultFile":
        if self.to_step < self.from_step:
            raise Problem(("to_step",), f"step {self.to_step} comes before from_step {self.from_step}; "
                          "give to_step >= from_step")
        return self


class FaultsFile(Schema):
    """The faults a PickAndPlace's monitor watches for (`sim/faults.yaml`; a scenario's `faults:` or `hrc run --faults`)."""

    faults: list[FaultFile] = Field(min_length=1, max_length=100, description="the fault types")
    needs_human: list[Name] = Field([], max_length=100, description="parts a human aligns while the robot places them "
                                    "(what `needs_human` observes)")
    forearm_period_s: FOREARM_PERIOD_S.typed(
        default=0.02, description="the forearm camera is checked at most this often, simulated s")
    confirm_frames: FRAMES.typed(default=2, description="not-held frames in a row before `never_held` fires")
    lost_frames: FRAMES.typed(default=1, description="lost frames in a row before `lost_from_gripper` fires")
    drop_ratio: DROP_RATIO.typed(
        default=0.8, description="`lost_from_gripper`: coverage under this share of its running level counts as lost")

    @field_validator("faults")
    @classmethod
    def _unique(cls, faults: list[FaultFile]) -> list[FaultFile]:
        names = [fault.name for fault in faults]
        for index, name in enumerate(names):
            if name in names[:index]:
                raise Problem((index, "name"), f"fault {name!r} is declared twice; keep one")
            if name == FAILURE_ISSUE:
                raise Problem((index, "name"), f"{FAILURE_ISSUE!r} is the issue of a failed motion; choose another name")
        return faults


def load_faults(path: str | Path | None = None) -> FaultConfig:
    """Read and validate a faults YAML file (sim/faults.yaml by default)."""
    path = Path(path) if path else DEFAULT_FAULTS
    data = load(FaultsFile, path, "faults file", FaultsFileError)
    faults = tuple(FaultSpec(f.name, f.from_step, f.to_step, f.check, f.pauses, f.gripper_closed, f.frames, f.dialogue,
                             f.description) for f in data.faults)
    return FaultConfig(faults, tuple(data.needs_human), data.forearm_period_s, data.confirm_frames, data.lost_frames,
                       data.drop_ratio, path)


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
            if CHECKS[fault.check](self, pnp, fault):
                self.fired.add(fault.name)
                issue = Issue(issue=fault.name, object=self.object_name, step=step, pauses=fault.pauses,
                              detail=self._evidence(fault.check), dialogue=fault.dialogue or "")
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
