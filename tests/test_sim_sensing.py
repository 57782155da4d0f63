"""When the head camera is rendered again, and that the floor drawn last gives the same pixels.

Cheap: one world for the module, a dozen physics steps and a few renders per test.
"""

import numpy as np
import pytest

from sim import posture
from sim.bullet import pb
from sim.cameras import HEAD_CAMERA, STILL_M
from sim.sensing import Sensing
from sim.world import World

pytestmark = pytest.mark.slow

AGE_S = 0.01  # frames older than this are re-rendered unless nothing has moved


@pytest.fixture(scope="module")
def world():
    with World.load() as world:
        yield world


@pytest.fixture
def sensing(world):
    sensing = Sensing(world)
    sensing.locate("green_leg", max_age_s=AGE_S)
    return sensing


def _later(world) -> None:
    world.step(world.steps_per_cycle)  # one control cycle: older than AGE_S


def _shift(world, part: str, dx: float) -> None:
    position, orientation = world.part_pose(part)
    pb.resetBasePositionAndOrientation(world.parts[part], (position + (dx, 0, 0)).tolist(), orientation.tolist(),
                                       physicsClientId=world.client)


def test_a_still_scene_reuses_the_head_frame_past_its_age(world, sensing):
    """Red if _needs_render stops consulting the scene stamp (the 'frames_reused' branch)."""
    _later(world)
    sensing.locate("green_leg", max_age_s=AGE_S)
    assert sensing.frames_rendered["head"] == 1
    assert sensing.frames_reused == 1


def test_moving_a_part_renders_again_and_sees_it_moved(world, sensing):
    """Red if SceneStamp.moved_since ignores the parts, or _needs_render ignores moved_since."""
    before = sensing.locate("green_leg", max_age_s=AGE_S)
    _shift(world, "green_leg", 0.03)
    try:
        _later(world)
        after = sensing.locate("green_leg", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 2
        assert after[0] - before[0] == pytest.approx(0.03, abs=0.005)
    finally:
        _shift(world, "green_leg", -0.03)


def test_a_part_moved_less_than_the_still_tolerance_keeps_the_frame(world, sensing):
    """Red if the tolerance in _pose_moved is dropped (physics jitter would then re-render every cycle)."""
    _shift(world, "pink_bar", STILL_M / 2)
    try:
        _later(world)
        sensing.locate("pink_bar", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 1
    finally:
        _shift(world, "pink_bar", -STILL_M / 2)


def test_the_part_in_the_gripper_keeps_the_frame_until_it_is_let_go(world, sensing):
    """Red if _stamp stops leaving the held part out (a carried part re-rendered the head camera every 0.2 s),
    or if moved_since stops counting a part the earlier stamp left out (a frame from the carry outliving it)."""
    world.gripper.held = "green_leg"  # as a grasp leaves it; how the grasp is made is not what this is about
    try:
        _shift(world, "green_leg", 0.03)
        _later(world)
        sensing.locate("pink_bar", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 1  # carried: moving with the arm
        _later(world)
        sensing.head_view(0.0)  # a frame rendered while green_leg is held
        world.gripper.held = None
        _later(world)
        sensing.locate("pink_bar", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 3  # let go: that frame is stale
    finally:
        world.gripper.held = None
        _shift(world, "green_leg", -0.03)


def test_a_part_the_frame_did_not_see_clear_is_looked_for_afresh(world, sensing):
    """Red if _needs_render reuses a frame for a part it saw hidden or not at all (a part put down under
    the arm was then answered from its last clear sighting, where it had been picked up)."""
    body = world.parts["orange_top"]
    position, orientation = world.part_pose("orange_top")
    pb.resetBasePositionAndOrientation(body, (-1.0, 0.36, 0.05), orientation.tolist(), physicsClientId=world.client)
    try:
        for _ in range(20):  # behind the robot, out of the camera's view, come to rest on the floor
            _later(world)
        sensing.head_view(0.0)  # a frame without it
        _later(world)
        sensing.locate("green_leg", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 2  # green_leg seen clear, nothing moved: reused
        _later(world)
        sensing.locate("orange_top", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 3
    finally:
        pb.resetBasePositionAndOrientation(body, position.tolist(), orientation.tolist(), physicsClientId=world.client)
        for _ in range(4):
            _later(world)


def test_moving_the_head_renders_again(monkeypatch):
    """Red if SceneStamp leaves out the camera's pose (in a world whose head can turn: a run's is rigid)."""
    monkeypatch.setattr(posture, "RIGID_POSTURE", False)
    with World.load() as world:
        sensing = Sensing(world)
        sensing.locate("green_leg", max_age_s=AGE_S)
        world.reset_joint("head_pan_joint", world.joint_position("head_pan_joint") + 0.05)
        _later(world)
        sensing.locate("green_leg", max_age_s=AGE_S)
        assert sensing.frames_rendered["head"] == 2


def test_a_frame_no_older_than_zero_is_always_rendered_afresh(world, sensing):
    """The reach check and the snapshots look now, even in a still scene."""
    _later(world)
    sensing.head_view(0.0)
    assert sensing.frames_rendered["head"] == 2


def test_without_reuse_every_aged_frame_is_rendered(world):
    """The benchmark's peer (today's behaviour before the reuse) really re-renders."""
    sensing = Sensing(world, reuse_still_frames=False)
    sensing.locate("green_leg", max_age_s=AGE_S)
    _later(world)
    sensing.locate("green_leg", max_age_s=AGE_S)
    assert sensing.frames_rendered["head"] == 2 and sensing.frames_reused == 0


def test_the_floor_drawn_last_gives_the_same_pixels_and_no_collision(world):
    """Red if draw_floor_last leaves the original floor visible too, or makes the copy collide."""
    frame = HEAD_CAMERA.render(world)  # the floor is drawn last from the world's first frame on
    copy = pb.getNumBodies(physicsClientId=world.client) - 1
    assert pb.getBodyInfo(0, physicsClientId=world.client)[1] == b"plane"
    assert pb.getCollisionShapeData(copy, -1, physicsClientId=world.client) == ()
    pb.changeVisualShape(copy, -1, rgbaColor=(0, 0, 0, 0), physicsClientId=world.client)
    pb.changeVisualShape(0, -1, rgbaColor=(1, 1, 1, 1), physicsClientId=world.client)
    try:
        drawn_first = HEAD_CAMERA.render(world)
    finally:
        pb.changeVisualShape(0, -1, rgbaColor=(0, 0, 0, 0), physicsClientId=world.client)
        pb.changeVisualShape(copy, -1, rgbaColor=(1, 1, 1, 1), physicsClientId=world.client)
    assert np.array_equal(frame.rgb, drawn_first.rgb)
    assert np.array_equal(frame.depth_m, drawn_first.depth_m)
    assert not np.array_equal(frame.segmentation == copy, drawn_first.segmentation == copy)  # really the copy drew it
