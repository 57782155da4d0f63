"""Shared pieces for the simulator tests (no tests here): a ground-truth fault monitor (a fake) and a run loop."""

from __future__ import annotations

import numpy as np

from architecture.behavior import Status
from architecture.messages import Issue


class FakeGroundTruthMonitor:
    """Stands in for the camera monitor (not what these tests are about): reads the simulator's truth.

    ``faults`` picks which of unreachable / missed / dropped / positioning it reports.
    """

    def __init__(self, world, name: str, faults=("unreachable", "missed", "dropped"), needs_human=()) -> None:
        self.world = world
        self.name = name
        self.faults = set(faults)
        self.needs_human = set(needs_human)
        self.fired: set[str] = set()
        self.was_held = False

    def _fire(self, kind: str, step: int, pauses: bool = True) -> Issue | None:
        if kind in self.fired or kind not in self.faults:
            return None
        self.fired.add(kind)
        return Issue(kind, self.name, step, pauses)

    def check(self, behavior) -> Issue | None:
        w, step = self.world, behavior.step_index
        position = w.part_pose(self.name)[0]
        if step == 0 and not w.reachable(position):
            return self._fire("unreachable", step)
        at_tool = np.linalg.norm(position - w.tool_position()) < 0.03
        if at_tool and behavior.gripper_closed:
            self.was_held = True
        if step == 4 and behavior.gripper_closed and not self.was_held:
            return self._fire("missed", step)
        if 4 <= step <= 5 and self.was_held and not at_tool:
            return self._fire("dropped", step)
        if step == 5 and self.name in self.needs_human:
            return self._fire("positioning", step, pauses=False)
        return None


def run(behavior, limit_s: float = 40.0, every_cycle=None, until=None):
    """Step until the behaviour ends, ``until(behavior)`` holds or ``limit_s`` simulated seconds pass.

    Returns (status, [(step, sim_t)]).
    """
    world = behavior.world
    t0 = world.now
    trace: list[tuple[int, float]] = []
    status = behavior.status
    while world.now - t0 < limit_s:
        if every_cycle is not None:
            every_cycle(behavior)
        status = behavior.step()
        if not trace or trace[-1][0] != behavior.step_index:
            trace.append((behavior.step_index, world.now - t0))
        if status is not Status.RUNNING or (until is not None and until(behavior)):
            break
    return status, trace


def place_error(world, name: str) -> float:
    return float(np.linalg.norm(world.part_pose(name)[0] - np.array(world.scene.place_xyz(name))))


def step_durations(trace, total: float) -> dict[int, float]:
    times = {}
    for (step, t), nxt in zip(trace, trace[1:] + [(None, total)]):
        times[step] = times.get(step, 0.0) + nxt[1] - t
    return times
