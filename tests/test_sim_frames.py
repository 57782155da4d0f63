"""The PR2 as a run loads it (fixed links merged, posture rigid): the frames the code names are where they were,
the cameras see the same, the posture's joints still answer.

The world is built twice, as a run builds it and as before (81 links, every joint held by a motor), with the
right arm moved the same way in both.
"""

import numpy as np
import pytest

from sim import posture, pr2
from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA
from sim.frames import fixed_frames
from sim.robot import posture_of
from sim.world import RIGHT_ARM_JOINTS, World

pytestmark = pytest.mark.slow

NAMED_FRAMES = ("r_gripper_tool_frame", "wide_stereo_optical_frame", "r_forearm_cam_optical_frame",
                "r_gripper_palm_link", "r_shoulder_pan_link", "base_link", "head_plate_frame", "torso_lift_link")
ARM_POSE = (-0.3, 0.2, -1.2, -1.0, 0.4, -0.8, 0.6)


def _world(sped_up: bool, monkeypatch) -> World:
    monkeypatch.setattr(pr2, "MERGE_FIXED_LINKS", sped_up)
    monkeypatch.setattr(posture, "RIGID_POSTURE", sped_up)
    world = World.load()
    for name, q in zip(RIGHT_ARM_JOINTS, ARM_POSE):
        world.reset_joint(name, q)
    return world


@pytest.fixture(scope="module")
def worlds():
    with pytest.MonkeyPatch.context() as monkeypatch:
        before, now = _world(False, monkeypatch), _world(True, monkeypatch)
    yield before, now
    before.close()
    now.close()


def test_only_the_right_arm_and_gripper_keep_links(worlds):
    before, now = worlds
    assert (before.num_joints, now.num_joints) == (81, 13)
    assert {now.link_name(j) for j in range(now.num_joints)} == {
        "r_shoulder_pan_link", "r_shoulder_lift_link", "r_upper_arm_roll_link", "r_elbow_flex_link", "r_forearm_roll_link",
        "r_wrist_flex_link", "r_wrist_roll_link", "r_gripper_l_finger_link", "r_gripper_r_finger_link",
        "r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link", "r_gripper_l_parallel_link", "r_gripper_r_parallel_link"}


def test_merged_frames_name_their_carrier():
    frames = fixed_frames(str(pr2.prepared_urdf()))
    assert frames["r_gripper_tool_frame"].carrier == "r_wrist_roll_link"       # via the palm, itself merged
    assert frames["wide_stereo_optical_frame"].carrier == "head_tilt_link"


def test_named_frames_are_where_they_were(worlds):
    """Red if fixed_frames composes a fixed joint's origin wrongly (order, rpy convention), link_pose ignores it,
    or posed_urdf fixes a joint at another angle than its posture's."""
    before, now = worlds
    for name in NAMED_FRAMES:
        (p0, q0), (p1, q1) = before.link_pose(name), now.link_pose(name)
        assert np.allclose(p0, p1, atol=1e-6), name
        assert abs(float(np.dot(q0, q1))) == pytest.approx(1.0, abs=1e-6), name


def test_the_cameras_see_the_same_pixels(worlds):
    """Red if a merged frame's camera pose were off (a whole image would move), or a visual were lost."""
    before, now = worlds
    for camera in (HEAD_CAMERA, FOREARM_CAMERA):
        a, b = camera.render(before), camera.render(now)
        differing = (a.rgb != b.rgb).any(axis=2).mean()
        assert differing < 0.001, camera.link              # measured: 17 of 76,800 head pixels, 0 forearm
        assert np.array_equal(a.robot_mask, b.robot_mask), camera.link


def test_the_rigid_posture_answers_its_joints_and_refuses_to_move(worlds):
    before, now = worlds
    for name, q in posture_of(now.scene).items():
        assert now.joint_position(name) == q
        assert before.joint_position(name) == pytest.approx(q, abs=1e-3)
    now.reset_joint("head_pan_joint", now.joint_position("head_pan_joint"))   # where it is: nothing to do
    with pytest.raises(ValueError, match="head_pan_joint is fixed"):
        now.reset_joint("head_pan_joint", 0.3)


def test_a_gripper_link_merged_into_the_wrist_still_counts_as_the_gripper(worlds):
    """The palm's contacts are the wrist link's after the merge; the sense of touch must still call them the gripper's."""
    _, now = worlds
    carrier = now.link_index("r_gripper_palm_link")
    assert now.link_name(carrier) == "r_wrist_roll_link"
    assert "r_gripper_palm_link" in now.primary.frames_on(carrier)
