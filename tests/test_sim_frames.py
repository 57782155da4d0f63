"""The PR2 loaded with its fixed links merged: the frames the code names are where they were, cameras see the same.

Each test builds the world twice, merged (the default) and as before (81 links), moves the right arm and head
the same way in both, and compares.
"""

import numpy as np
import pytest

from sim import pr2
from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA
from sim.frames import fixed_frames
from sim.world import RIGHT_ARM_JOINTS, World

pytestmark = pytest.mark.slow

NAMED_FRAMES = ("r_gripper_tool_frame", "wide_stereo_optical_frame", "r_forearm_cam_optical_frame",
                "r_gripper_palm_link", "r_shoulder_pan_link", "base_link", "head_plate_frame")
ARM_POSE = (-0.3, 0.2, -1.2, -1.0, 0.4, -0.8, 0.6)


def _world(merged: bool, monkeypatch) -> World:
    monkeypatch.setattr(pr2, "MERGE_FIXED_LINKS", merged)
    world = World.load()
    for name, q in zip(RIGHT_ARM_JOINTS, ARM_POSE):
        world.reset_joint(name, q)
    world.reset_joint("head_pan_joint", 0.2)
    return world


@pytest.fixture(scope="module")
def worlds():
    with pytest.MonkeyPatch.context() as monkeypatch:
        before, merged = _world(False, monkeypatch), _world(True, monkeypatch)
    yield before, merged
    before.close()
    merged.close()


def test_the_merge_keeps_fewer_links(worlds):
    before, merged = worlds
    assert (before.num_joints, merged.num_joints) == (81, 30)
    frames = fixed_frames(str(pr2.prepared_urdf()))
    assert frames["r_gripper_tool_frame"].carrier == "r_wrist_roll_link"       # via the palm, itself merged
    assert frames["wide_stereo_optical_frame"].carrier == "head_tilt_link"


def test_named_frames_are_where_they_were(worlds):
    """Red if fixed_frames composes a fixed joint's origin wrongly (order, rpy convention) or link_pose ignores it."""
    before, merged = worlds
    for name in NAMED_FRAMES:
        (p0, q0), (p1, q1) = before.link_pose(name), merged.link_pose(name)
        assert np.allclose(p0, p1, atol=1e-6), name
        assert abs(float(np.dot(q0, q1))) == pytest.approx(1.0, abs=1e-6), name


def test_the_cameras_see_the_same_pixels(worlds):
    """Red if a merged frame's camera pose were off (a whole image would move), or a visual were lost in the merge."""
    before, merged = worlds
    for camera in (HEAD_CAMERA, FOREARM_CAMERA):
        a, b = camera.render(before), camera.render(merged)
        differing = (a.rgb != b.rgb).any(axis=2).mean()
        assert differing < 0.001, camera.link              # measured: 11 of 76,800 head pixels, 0 forearm
        assert np.array_equal(a.robot_mask, b.robot_mask), camera.link


def test_a_gripper_link_merged_into_the_wrist_still_counts_as_the_gripper(worlds):
    """The palm's contacts are the wrist link's after the merge; the sense of touch must still call them the gripper's."""
    _, merged = worlds
    carrier = merged.link_index("r_gripper_palm_link")
    assert merged.link_name(carrier) == "r_wrist_roll_link"
    assert "r_gripper_palm_link" in merged.primary.frames_on(carrier)
