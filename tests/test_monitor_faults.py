"""The fault monitor on the real simulator: each fault induced and seen by the cameras, no false alarms."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pybullet as pb
import pytest

from architecture.behavior import Status
from sim.human import SimulatedHuman
from sim.ik import NEUTRAL_TOOL_POSITION
from sim.monitor import FaultMonitor, FaultsFileError, load_faults
from sim.pick_and_place import PickAndPlace
from sim.sensing import Sensing
from sim.world import World

pytestmark = pytest.mark.slow


class Run:
    """One PickAndPlace with its camera-based monitor, and a human to act at a given step."""

    def __init__(self, part: str, needs_human=(), noise: float = 6.0, seed: int = 0) -> None:
        self.world = World.load(seed=seed)
        self.sensing = Sensing(self.world, noise_sigma=noise, seed=seed)
        self.human = SimulatedHuman(self.world)
        self.issues = []  # what the monitor published itself (in a run: on <node>/issue)
        self.monitor = FaultMonitor(self.world, part, cameras=self.sensing, needs_human=list(needs_human),
                                    report=lambda issue: self.issues.append((self.world.now, issue)))
        self.pnp = PickAndPlace(self.world, part, monitor=self.monitor, locate=self.sensing.locate)
        self.part = part
        self.pnp.start()

    def until(self, done, limit_cycles: int = 600) -> None:
        for _ in range(limit_cycles):
            if done() or self.pnp.step() is not Status.RUNNING:
                return

    def to_step(self, step: int) -> None:
        self.until(lambda: self.pnp.step_index >= step)

    def until_paused_or_done(self, limit_cycles: int = 600) -> None:
        self.until(lambda: self.pnp.paused, limit_cycles)

    def close(self) -> None:
        self.world.close()


@pytest.fixture
def run_of():
    runs = []

    def make(*args, **kwargs) -> Run:
        runs.append(Run(*args, **kwargs))
        return runs[-1]

    yield make
    for run in runs:
        run.close()


def test_the_faults_file_declares_the_papers_four_faults():
    config = load_faults()
    windows = {f.name: (f.from_step, f.to_step, f.pauses) for f in config.faults}
    assert windows == {"unreachable": (0, 0, True), "missed": (1, 4, True), "dropped": (4, 5, True),
                       "positioning": (5, 5, False)}
    assert set(config.needs_human) == {"yellow_bar", "blue_leg"}


@pytest.mark.parametrize("text, field", [
    ("faults:\n  - {name: missed, from_step: 1, to_step: 4, check: telepathy}\n", "faults[0].check"),
    ("faults:\n  - {name: missed, from_step: 4, to_step: 1, check: never_held}\n", "faults[0].to_step"),
    ("faults:\n  - {name: missed, from_step: 1, to_step: 9, check: never_held}\n", "faults[0].to_step"),
    ("faults:\n  - {name: missed, from_step: 1, to_step: 4, check: never_held, colour: red}\n", "faults[0].colour"),
    ("faults: []\n", "faults"),
])
def test_a_bad_faults_file_names_file_and_field(tmp_path, text, field):
    path = tmp_path / "faults.yaml"
    path.write_text(text)
    with pytest.raises(FaultsFileError) as err:
        load_faults(path)
    message = str(err.value)
    assert re.match(rf"{re.escape(str(path))}:\d+: {re.escape(field)}:", message) and "\n" not in message, message


def test_unreachable_before_step_1_agrees_with_the_reach_and_with_ik(run_of):
    run = run_of("purple_top")
    run.until_paused_or_done()
    assert [(i.issue, i.step, i.pauses) for _, i in run.issues] == [("unreachable", 0, True)]
    assert "from the shoulder" in run.issues[0][1].detail
    truth = run.world.part_pose("purple_top")[0]
    assert not run.world.reachable(truth)
    assert run.world.kinematics.solve(truth + (0, 0, 0.1)) is None
    for part in ("green_leg", "orange_top"):  # reachable ones are not flagged
        other = FaultMonitor(run.world, part, cameras=run.sensing)
        assert other.perceived_reach_distance() <= other.reach_radius
        assert run.world.reachable(run.world.part_pose(part)[0])


REACH_GRID = [(0.45, -0.5), (0.55, -0.2), (0.6, 0.1), (0.5, 0.25), (0.65, -0.35),
              (0.75, -0.1), (0.85, -0.3), (0.7, 0.3), (0.95, 0.0), (1.1, -0.2)]


def test_the_perceived_reach_check_agrees_with_ik_over_the_table():
    """Part moved over a grid: the monitor flags it unreachable exactly where IK has no solution."""
    with World.load() as world:
        kinematics = world.kinematics
        shoulder = world.link_pose("r_shoulder_pan_link")[0]
        verdicts = []
        for x, y in REACH_GRID:
            xyz = np.array([x, y, world.scene.part_z("purple_top")])
            pb.resetBasePositionAndOrientation(world.parts["purple_top"], xyz.tolist(), (0, 0, 0, 1),
                                               physicsClientId=world.client)
            monitor = FaultMonitor(world, "purple_top", cameras=Sensing(world))
            issue = monitor.check(FakeLeafState("purple_top", step_index=0))
            solvable = kinematics.solve(xyz) is not None
            assert abs(monitor.perceived_reach_distance() - np.linalg.norm(xyz - shoulder)) < 0.01
            assert (issue is not None and issue.issue == "unreachable") == (not solvable), (x, y)
            verdicts.append(solvable)
        assert 3 <= sum(verdicts) <= len(REACH_GRID) - 3  # the grid straddles the reach


def test_missed_when_the_part_is_slid_away_just_before_the_grasp(run_of):
    run = run_of("blue_leg")
    run.to_step(2)
    run.human.move_part("blue_leg", (0.45, 0.0))
    run.until_paused_or_done()
    assert [(i.issue, i.pauses) for _, i in run.issues] == [("missed", True)]
    assert run.issues[0][1].step in (3, 4)
    assert "forearm frames" in run.issues[0][1].detail
    assert run.world.gripper.held is None
    run.until(lambda: False, limit_cycles=60)  # paused: the arm backs off to neutral and waits
    assert np.linalg.norm(run.world.tool_position() - NEUTRAL_TOOL_POSITION) < 0.05
    assert len(run.issues) == 1


def test_dropped_within_100_ms_when_the_grasp_lets_go_while_carrying(run_of):
    run = run_of("green_leg")
    run.to_step(5)
    run.until(lambda: False, limit_cycles=4)
    released_at = run.world.now
    run.world.gripper.release()
    run.world.gripper.open()
    run.until_paused_or_done(limit_cycles=40)
    assert [(i.issue, i.step) for _, i in run.issues] == [("dropped", 5)]
    assert run.issues[0][0] - released_at <= 0.100 + 1e-9


def test_dropped_when_the_human_takes_the_part_just_after_the_grasp(run_of):
    run = run_of("yellow_bar")
    run.to_step(4)
    run.human.take_from_gripper("yellow_bar")
    run.until_paused_or_done()
    assert [(i.issue, i.pauses) for _, i in run.issues] == [("dropped", True)]
    assert run.issues[0][1].step in (4, 5)
    assert run.world.gripper.held is None
    run.until(lambda: False, limit_cycles=60)
    assert run.world.part_pose("yellow_bar")[0][0] > 1.0  # the human put it down on their side
    assert len(run.issues) == 1


def test_positioning_is_minor_and_the_part_is_still_placed(run_of):
    run = run_of("yellow_bar", needs_human=["yellow_bar"])
    run.until(lambda: False)
    assert [(i.issue, i.step, i.pauses) for _, i in run.issues] == [("positioning", 5, False)]
    assert run.pnp.status is Status.SUCCESS


@pytest.mark.parametrize("parts, seed", [(("green_leg", "blue_leg", "pink_bar", "yellow_bar", "orange_top"), 0),
                                         (("pink_bar", "orange_top"), 7)])
def test_no_false_alarm_over_clean_noisy_runs(run_of, parts, seed):
    for part in parts:
        run = run_of(part, noise=8.0, seed=seed)
        run.until(lambda: False)
        assert run.issues == [], part
        assert run.pnp.status is Status.SUCCESS, (part, run.pnp.failure)
        watched = {o.step for o in run.monitor.observations}
        assert watched and watched <= {3, 4, 5}  # the forearm camera renders only while a fault is watched
        run.close()


@dataclass
class FakeLeafState:
    """What a monitor reads of its leaf, without a running skill (the subject here is the monitor)."""

    object_name: str
    step_index: int = 5
    gripper_closed: bool = False
    activation: int = 1


def test_a_fault_fires_once_per_activation():
    with World.load() as world:
        monitor = FaultMonitor(world, "yellow_bar", cameras=Sensing(world))
        leaf = FakeLeafState("yellow_bar")
        first = monitor.check(leaf)
        assert first is not None and first.issue == "positioning"
        assert monitor.check(leaf) is None
        leaf.activation += 1
        assert monitor.check(leaf).issue == "positioning"
        leaf.step_index = 6
        assert monitor.check(leaf) is None


def test_a_robot_retry_leaves_the_robot_idle_and_the_world_consistent_then_starts_afresh():
    """The tree's robot_retry on the real PR2: at the reset the behaviour is idle (not still running
    or paused), nothing is held, the part lies loose; the next attempt starts from the first step."""
    from transport.bus import InProcessBus
    from architecture.dryrun import FakeDialogue
    from architecture.messages import IssuePublisher
    from architecture.nodes import Leaf, Then
    from architecture.tree import TaskTree

    world = World.load(seed=0)
    try:
        sensing = Sensing(world, noise_sigma=6.0, seed=0)
        bus = InProcessBus()
        monitor = FaultMonitor(world, "green_leg", cameras=sensing, report=IssuePublisher(bus, "green"))
        pnp = PickAndPlace(world, "green_leg", monitor=monitor, locate=sensing.locate)
        tree = TaskTree(Then("t", [Leaf("green", pnp, "PickAndPlace", "green_leg")]), bus)
        FakeDialogue(bus, {"green": "robot_retry"})
        at_reset, restarts = [], []
        bus.subscribe("green/state", lambda m: m.payload["event"] == "reset" and at_reset.append(
            (pnp.status, pnp.paused, pnp.step_index, world.gripper.held, pnp.holding)))
        bus.subscribe("green/state", lambda m: m.payload["event"] == "started" and restarts.append(pnp.step_index))
        carried = 0
        for _ in range(800):
            tree.tick()
            if pnp.step_index == 5 and world.gripper.held == "green_leg" and not at_reset:
                carried += 1
                if carried == 4:  # let go while carrying: dropped
                    world.gripper.release()
                    world.gripper.open()
            if len(restarts) == 2:
                break
        assert at_reset == [(Status.IDLE, False, 0, None, False)], at_reset
        assert [i.issue for i in pnp.issues] == ["dropped"]
        assert restarts == [1, 0]  # each attempt from the start (the second first goes back to look: step 0)
        assert tree.leaves["green"].attempts == 2 and not tree.leaves["green"].paused
    finally:
        world.close()
