"""Held or not, from the forearm camera, against the simulator's ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from perception.held import GraspWatch, HeldCheck, held_in_gripper
from sim.human import SimulatedHuman
from sim.pick_and_place import PickAndPlace
from sim.sensing import Sensing
from sim.world import TOOL_LINK, World

pytestmark = pytest.mark.slow


def carrying(part: str, noise: float = 6.0):
    """A world in which the robot carries ``part`` towards its place (step 5)."""
    world = World.load()
    sensing = Sensing(world, noise_sigma=noise, seed=1)
    pnp = PickAndPlace(world, part, locate=sensing.locate)
    pnp.start()
    pnp.run_to_step(5)
    for _ in range(3):
        pnp.step()
    assert world.gripper.held == part
    return world, sensing, pnp


@pytest.mark.parametrize("part", ["green_leg", "pink_bar", "orange_top"])
def test_held_while_carried_and_not_held_once_it_has_fallen(part):
    world, sensing, _ = carrying(part)
    try:
        frame = sensing.forearm_frame()
        check = sensing.held(part, frame)
        assert check.held and check.score > 0.6
        # with no kinematics at all, the default tool pixel (gripper pointing down) agrees
        assert held_in_gripper(frame.rgb, part, sensing.model, robot_mask=frame.robot_mask).held
        world.gripper.release()
        world.gripper.open()
        world.step(120)  # half a second: the part is on the table
        truth = np.linalg.norm(world.part_pose(part)[0] - world.link_pose(TOOL_LINK)[0])
        assert truth > 0.08
        after = sensing.held(part)
        assert not after.held and after.score < 0.2
    finally:
        world.close()


def test_a_part_slid_into_the_line_of_sight_is_not_taken_for_held():
    """Slid towards the robot just before the grasp, the leg covers the tool pixel, but reaches far beyond."""
    world = World.load()
    try:
        sensing = Sensing(world, seed=2)
        human = SimulatedHuman(world)
        pnp = PickAndPlace(world, "blue_leg", locate=sensing.locate)
        pnp.start()
        pnp.run_to_step(2)
        human.move_part("blue_leg", (0.45, 0.0))
        pnp.run_to_step(3)
        assert world.gripper.held is None
        check = sensing.held("blue_leg")
        assert check.score > 0.35  # the window alone would say "held"
        assert check.inside_share < 0.9 and not check.held
    finally:
        world.close()


def test_grasp_watch_reports_a_sudden_fall_in_coverage_as_lost():
    watch = GraspWatch(drop_ratio=0.8)
    def check(score):
        return HeldCheck(score >= 0.35, score, 400, (70.0, 60.0))
    assert watch.update(check(0.2)) == GraspWatch.NOT_HELD
    assert [watch.update(check(s)) for s in (0.9, 0.86, 0.92, 0.88)] == [GraspWatch.HELD] * 4
    assert watch.update(check(0.66)) == GraspWatch.LOST       # above the held threshold, but a 25 % fall
    assert watch.update(check(0.1)) == GraspWatch.LOST


def test_the_tool_pixel_follows_the_wrist_flex_so_a_held_part_is_found_where_it_is():
    world, sensing, _ = carrying("green_leg", noise=0.0)
    try:
        world.set_joint_targets({"r_wrist_flex_joint": -0.9})  # the gripper swings towards the image's right
        world.step(120)
        assert world.gripper.held == "green_leg"
        frame = sensing.forearm_frame()
        check = sensing.held("green_leg", frame)
        assert check.held and check.grasp_pixel[0] > 0.55 * frame.intrinsics.width
        assert not held_in_gripper(frame.rgb, "green_leg", sensing.model, robot_mask=frame.robot_mask).held
    finally:
        world.close()
