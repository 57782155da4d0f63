"""Shapes out of a camera's view are left out of its frame: the same pixels, in less time.

One world, the right arm in several seeded poses; each camera renders with and without culling.
"""

import numpy as np
import pytest

from sim import culling
from sim.bullet import pb
from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA, Light, _rotation
from sim.world import RIGHT_ARM_JOINTS, World

pytestmark = pytest.mark.slow

NEUTRAL_ISH = np.array([-0.3, 0.2, -1.2, -1.0, 0.4, -0.8, 0.6])


@pytest.fixture(scope="module")
def world():
    with World.load() as world:
        yield world


def _render(world, camera, cull: bool, monkeypatch, light=None):
    monkeypatch.setattr(culling, "CULL_OUT_OF_VIEW", cull)
    return camera.render(world, light)


@pytest.mark.parametrize("seed", range(4))
def test_culling_keeps_every_pixel_and_leaves_out_most_of_the_robot_for_the_forearm(world, monkeypatch, seed):
    """Red if out_of_view's frustum test has a sign or an axis wrong (a visible shape goes missing: pixels differ),
    or if culling stopped culling (nothing hidden)."""
    rng = np.random.default_rng(seed)
    for name, q in zip(RIGHT_ARM_JOINTS, NEUTRAL_ISH + rng.uniform(-0.6, 0.6, 7)):
        world.reset_joint(name, q)
    for camera in (FOREARM_CAMERA, HEAD_CAMERA):
        plain, culled = _render(world, camera, False, monkeypatch), _render(world, camera, True, monkeypatch)
        assert np.array_equal(plain.rgb, culled.rgb) and np.array_equal(plain.segmentation, culled.segmentation), camera.link
        if camera.with_depth:
            assert np.array_equal(plain.depth_m, culled.depth_m)
    position, orientation = world.link_pose(FOREARM_CAMERA.link)
    shapes = culling.body_shapes(world, world.robot)
    hidden = culling.out_of_view(world, shapes, np.asarray(position), _rotation(orientation), FOREARM_CAMERA.intrinsics)
    assert len(hidden) > len(shapes.links) / 2                      # measured: 42-51 of 63


def test_every_colour_comes_back_and_shadows_turn_culling_off(world, monkeypatch):
    before = [shape[7] for shape in pb.getVisualShapeData(world.robot, physicsClientId=world.client)]
    _render(world, FOREARM_CAMERA, True, monkeypatch)
    assert [shape[7] for shape in pb.getVisualShapeData(world.robot, physicsClientId=world.client)] == before
    position, orientation = world.link_pose(FOREARM_CAMERA.link)
    with culling.culled(world, np.asarray(position), _rotation(orientation), FOREARM_CAMERA.intrinsics,
                        enabled=not Light(shadow=True).shadow) as hidden:
        assert hidden == 0                                           # a shape out of view may cast a shadow into it
