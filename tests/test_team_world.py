"""Two PR2s in one PyBullet world: each its own base pose, kinematics and reach; workspaces apart."""

import math

import numpy as np
import pytest

from sim.ik import NEUTRAL_TOOL_POSITION
from sim.scene import SceneError
from sim.world import World

TEAM_SCENE = "sim/scenes/eket_team.yaml"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def team():
    with World.load(TEAM_SCENE) as world:
        yield world


def test_the_scene_says_where_each_robot_stands(team):
    assert list(team.robots) == ["A", "B"]
    b = team.robots["B"]
    assert (b.base.x, b.base.y) == (1.80, 0.0) and math.isclose(b.base.yaw, math.pi)
    assert team.robot == team.robots["A"].robot != b.robot  # the world answers for its first robot


def test_each_robot_waits_at_the_neutral_pose_of_its_own_base_frame(team):
    """Breaks if the kinematic twin does not stand where its robot stands, or the neutral pose is not turned with it."""
    for robot in team.robots.values():
        assert np.linalg.norm(robot.tool_position() - robot.neutral_tool_position) < 0.005
    b = team.robots["B"]
    expected = (1.80 - NEUTRAL_TOOL_POSITION[0], -NEUTRAL_TOOL_POSITION[1], NEUTRAL_TOOL_POSITION[2])
    assert np.allclose(b.neutral_tool_position, expected)


def test_each_robot_reaches_its_own_side_of_the_table_only(team):
    a, b = team.robots["A"], team.robots["B"]
    scene = team.scene
    assert a.reachable(scene.start_xyz("pink_bar")) and not b.reachable(scene.start_xyz("pink_bar"))
    assert b.reachable(scene.start_xyz("purple_top")) and not a.reachable(scene.start_xyz("purple_top"))
    solution = b.kinematics.solve(np.array(scene.place_xyz("yellow_bar")) + (0, 0, 0.1), b.yaw_to_world(0.0))
    assert solution is not None and solution.position_error < 0.002


def test_the_robots_are_far_apart(team):
    assert team.robots_closest_m() > 1.0


def test_robots_whose_reach_meets_are_refused_on_load(tmp_path):
    """Breaks if World._check_workspaces_apart is not called or compares the wrong distance."""
    text = open(TEAM_SCENE).read().replace("B: {x: 1.80, y: 0.0, yaw_deg: 180}", "B: {x: 1.55, y: 0.0, yaw_deg: 180}")
    scene = tmp_path / "close.yaml"
    scene.write_text(text)
    with pytest.raises(SceneError, match=r"robots\.B: its reach meets robot A's"):
        World.load(scene)


def test_a_robot_name_that_cannot_name_a_topic_is_refused(tmp_path):
    text = open(TEAM_SCENE).read().replace("  B: {x: 1.80", "  B/2: {x: 1.80")
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    with pytest.raises(SceneError, match=r"robots\.B/2: 'B/2' is not a name"):
        World.load(scene)


def test_a_robot_masks_its_teammate_as_well_as_itself(team):
    """Breaks if Frame.robot_mask leaves the teammate's pixels (its green fingertips, blue shoulders) to the detector."""
    from sim.cameras import HEAD_CAMERA

    frame = HEAD_CAMERA.render(team.robots["B"])
    teammate = frame.segmentation == team.robots["A"].robot
    assert teammate.any() and frame.robot_mask[teammate].all()
