"""The world: the real PR2 model loads fixed, holds its posture, keeps simulated time; reach agrees with IK."""

import struct
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as pb
import pytest
import yaml

from sim.pr2 import prepared_urdf, source_urdf
from sim.scene import DEFAULT_SCENE, SceneError
from sim.world import PHYSICS_HZ, RIGHT_ARM_JOINTS, World

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def world():
    with World.load(seed=0) as w:
        yield w


def test_prepared_urdf_is_a_fixed_copy_of_the_packaged_pr2():
    copy = prepared_urdf()
    assert copy != source_urdf()
    text = copy.read_text()
    assert "package://" not in text
    root = ET.parse(copy).getroot()
    assert all(link.find("inertial") is not None for link in root.iter("link"))
    mesh = next(m.get("filename") for m in root.iter("mesh") if "l_finger_tip" in m.get("filename"))
    data = (copy.parent / mesh).read_bytes()
    count = struct.unpack_from("<I", data, 80)[0]
    normals = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", 9), ("a", "<u2")]), count=count, offset=84)["n"]
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-3)  # the shipped STL has zero normals


def test_world_has_the_pr2_table_and_parts(world):
    assert pb.getNumJoints(world.robot, physicsClientId=world.client) == 13  # 81 links: the fixed ones merged, the posture rigid (sim.posture)
    assert set(world.parts) == {"green_leg", "blue_leg", "pink_bar", "yellow_bar", "purple_top", "orange_top"}
    assert world.link_index("r_gripper_tool_frame") != world.link_index("r_forearm_cam_optical_frame")
    with pytest.raises(KeyError):
        world.link_index("no_such_link")
    shoulder = world.link_pose("r_shoulder_pan_link")[0]
    assert np.allclose(shoulder, (-0.05, -0.188, 1.0907), atol=2e-3)  # the scene tests rely on it
    for name in world.parts:
        position, _ = world.part_pose(name)
        assert np.allclose(position, world.scene.start_xyz(name), atol=2e-3)


def test_time_is_simulated_and_the_robot_holds_its_posture(world):
    start_t, start_steps = world.now, world.steps
    tool_before = world.tool_position()
    arm_before = [world.joint_position(n) for n in RIGHT_ARM_JOINTS]
    world.step(PHYSICS_HZ)
    assert world.steps == start_steps + PHYSICS_HZ
    assert world.now == pytest.approx(start_t + 1.0)
    world.advance_to(world.now + 0.5)
    assert world.now == pytest.approx(start_t + 1.5)
    world.advance_to(world.now - 1.0)  # the past: nothing happens
    assert world.now == pytest.approx(start_t + 1.5)
    assert world.joint_position("torso_lift_joint") == pytest.approx(0.30, abs=1e-3)
    assert np.linalg.norm(world.tool_position() - tool_before) < 2e-3
    assert np.allclose([world.joint_position(n) for n in RIGHT_ARM_JOINTS], arm_before, atol=5e-3)
    for name in world.parts:  # parts rest on the table, nothing drifts
        assert np.linalg.norm(world.part_pose(name)[0] - world.scene.start_xyz(name)) < 3e-3


def test_reach_check_agrees_with_ik_on_a_grid(world):
    """Every point called reachable has an IK solution; points far beyond have none."""
    kinematics = world.kinematics
    shoulder = world.link_pose("r_shoulder_pan_link")[0]
    seed = [world.joint_position(n) for n in RIGHT_ARM_JOINTS]
    rng = np.random.default_rng(4)
    reachable = far = 0
    for _ in range(70):
        point = np.array([rng.uniform(0.40, 1.05), rng.uniform(-0.8, 0.5), rng.uniform(0.635, 0.755)])
        solution = kinematics.solve(point, rng.uniform(-1.5, 1.5), seed=seed)
        distance = np.linalg.norm(point - shoulder)
        if world.reachable(point):
            reachable += 1
            assert solution is not None, f"{point.round(3)} at {distance:.3f} m is called reachable but IK fails"
            assert solution.position_error < 2e-3
        elif distance > world.scene.reach_radius + 0.06:
            far += 1
            assert solution is None, f"{point.round(3)} at {distance:.3f} m has an IK solution"
    assert reachable > 20 and far > 10


def test_ik_respects_joint_limits(world):
    kinematics = world.kinematics
    solution = kinematics.solve((0.55, -0.2, 0.70), 0.3)
    assert solution is not None
    for q, (low, high) in zip(solution.joints, kinematics.limits):
        assert low - 1e-3 <= q <= high + 1e-3


def test_an_unreachable_place_target_is_refused_with_one_line(tmp_path):
    data = yaml.safe_load(DEFAULT_SCENE.read_text())
    data["parts"]["orange_top"]["place"] = {"x": 1.2, "y": 0.5}
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as err:
        World.load(path)
    message = str(err.value)
    assert str(path) in message and "parts.orange_top.place" in message and "reach" in message
    assert "\n" not in message


def test_the_same_run_twice_ends_in_exactly_the_same_state():
    from architecture.behavior import Status
    from sim.pick_and_place import PickAndPlace

    finals = []
    for _ in range(2):
        with World.load(seed=3) as w:
            behavior = PickAndPlace(w, "blue_leg")
            behavior.start()
            while behavior.step() is Status.RUNNING:
                pass
            assert behavior.status is Status.SUCCESS
            finals.append((w.steps, *w.part_pose("blue_leg")[0], *w.tool_position()))
    assert finals[0] == finals[1]
