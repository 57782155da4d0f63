"""Render only what a camera can see: robot shapes wholly outside its view are left out of its frame.

ER_TINY_RENDERER transforms and rasterises every visual shape of every
body for every frame, wherever the camera looks; it skips only a shape
that is fully transparent.  The forearm camera sees its own gripper and
the table, and little else of the robot, yet paid for the head, the torso,
the base and the tucked left arm at every frame (8 of its 15-18 ms).  So
before a frame each robot shape whose bounding sphere lies wholly outside
the camera's view (beyond one of the six planes of its frustum) is made
transparent, and given its colour back right after: a shape outside the
view has no pixel in the frame, so the RGB, depth and segmentation are
the same.  Not with shadows on (a shape out of view may cast one into
it); training renders use them.

Bounding spheres are measured once per body from its visual shapes (the
mesh's vertices, a box's corners, a cylinder's rim).  PyBullet gives a
shape's frame relative to its link, and whether that is the link's URDF
frame or its centre of mass is not said, so each sphere is placed to cover
both.
"""

from __future__ import annotations

import math
import struct
import weakref
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sim.bullet import pb

#: metres added to every bounding sphere: a pixel's worth of rounding, and float32 poses
MARGIN_M = 0.01
#: False: render every shape for every frame, as before (the run benchmark's peer)
CULL_OUT_OF_VIEW = True


@dataclass(frozen=True)
class Shapes:
    """One body's visual shapes: which link each is on and its place there, its sphere, its colour."""

    body: int
    links: np.ndarray        # (N,) link index of each shape (-1: the base)
    indices: np.ndarray      # (N,) the shape's index among its link's shapes (changeVisualShape's shapeIndex)
    offsets: np.ndarray      # (N, 3) the sphere's centre in the shape's link frame
    radii: np.ndarray        # (N,)
    colours: tuple           # (N,) RGBA


_SHAPES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def body_shapes(world, body: int) -> Shapes:
    cache = _SHAPES.setdefault(world, {})
    if body not in cache:
        cache[body] = _measure(world.client, body)
    return cache[body]


def _measure(client: int, body: int) -> Shapes:
    links, indices, offsets, radii, colours = [], [], [], [], []
    count: dict[int, int] = {}
    for shape in pb.getVisualShapeData(body, physicsClientId=client):
        link, geometry, dimensions, filename, position, orientation, rgba = shape[1:8]
        index = count.get(link, 0)
        count[link] = index + 1
        extent = _extent(geometry, dimensions, filename)
        if extent is None:
            continue                                    # never culled
        inertial = np.asarray(pb.getDynamicsInfo(body, link, physicsClientId=client)[3], float)
        links.append(link)
        indices.append(index)
        offsets.append(np.asarray(position, float))
        radii.append(extent + float(np.linalg.norm(inertial)) + MARGIN_M)   # frame or centre of mass: covers both
        colours.append(tuple(rgba))
    return Shapes(body, np.array(links, int), np.array(indices, int), np.array(offsets, float).reshape(-1, 3),
                  np.array(radii, float), tuple(colours))


def _extent(geometry: int, dimensions, filename: bytes) -> float | None:
    """The farthest point of the shape from its own frame's origin, or None if not known."""
    if geometry == pb.GEOM_BOX:
        return 0.5 * math.sqrt(sum(d * d for d in dimensions))
    if geometry == pb.GEOM_SPHERE:
        return float(dimensions[0])
    if geometry in (pb.GEOM_CYLINDER, pb.GEOM_CAPSULE):
        length, radius = dimensions[0], dimensions[1]
        return math.hypot(length / 2, radius) + (radius if geometry == pb.GEOM_CAPSULE else 0.0)
    if geometry == pb.GEOM_MESH and filename:
        farthest = _stl_extent(Path(filename.decode()))
        return None if farthest is None else farthest * max(abs(s) for s in dimensions)
    return None


def _stl_extent(path: Path) -> float | None:
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if len(data) < 84 or len(data) != 84 + 50 * struct.unpack_from("<I", data, 80)[0]:
        return None                                      # not a binary STL
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
    vertices = np.frombuffer(data, dtype=record, offset=84)["vertices"].reshape(-1, 3)
    return float(np.linalg.norm(vertices, axis=1).max()) if len(vertices) else 0.0


def _link_frames(client: int, body: int, links: np.ndarray):
    """For each shape's link: its URDF frame and its centre-of-mass frame (position, 3x3 rotation) in the world."""
    unique = sorted(set(links.tolist()))
    frames = {}
    for link in unique:
        if link < 0:
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            frames[link] = ((position, orientation), (position, orientation))
    moving = [link for link in unique if link >= 0]
    if moving:
        for link, state in zip(moving, pb.getLinkStates(body, moving, computeForwardKinematics=True, physicsClientId=client)):
            frames[link] = ((state[4], state[5]), (state[0], state[1]))
    return frames


def out_of_view(world, shapes: Shapes, eye: np.ndarray, rotation: np.ndarray, intrinsics) -> list[int]:
    """Which of ``shapes`` lie wholly outside the view of a camera at ``eye`` looking along ``rotation``'s z."""
    if not len(shapes.links):
        return []
    frames = _link_frames(world.client, shapes.body, shapes.links)
    centres = np.empty((len(shapes.links), 3))
    radii = shapes.radii.copy()
    for link, (urdf_frame, com_frame) in frames.items():
        rows = shapes.links == link
        a = _apply(urdf_frame, shapes.offsets[rows])
        b = _apply(com_frame, shapes.offsets[rows])
        centres[rows] = (a + b) / 2
        radii[rows] += np.linalg.norm(a - b, axis=1) / 2
    local = (centres - eye) @ rotation                   # optical frame: x right, y down, z forward
    x, y, z = local[:, 0], local[:, 1], local[:, 2]
    tan_v = math.tan(math.radians(intrinsics.vertical_fov_deg) / 2)
    tan_h = tan_v * intrinsics.width / intrinsics.height
    cos_h, sin_h = 1 / math.sqrt(1 + tan_h * tan_h), tan_h / math.sqrt(1 + tan_h * tan_h)
    cos_v, sin_v = 1 / math.sqrt(1 + tan_v * tan_v), tan_v / math.sqrt(1 + tan_v * tan_v)
    outside = ((z + radii < intrinsics.near) | (z - radii > intrinsics.far)
               | (np.abs(x) * cos_h - z * sin_h > radii) | (np.abs(y) * cos_v - z * sin_v > radii))
    return np.flatnonzero(outside).tolist()


def _apply(frame, points: np.ndarray) -> np.ndarray:
    position, orientation = frame
    rotation = np.array(pb.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    return points @ rotation.T + np.asarray(position)


@contextmanager
def culled(world, eye: np.ndarray, rotation: np.ndarray, intrinsics, enabled: bool = True):
    """Every robot shape outside the camera's view transparent for the block, then its colour back."""
    hidden: list[tuple[Shapes, int]] = []
    if enabled and CULL_OUT_OF_VIEW:
        for body in _robot_bodies(world):
            shapes = body_shapes(world, body)
            hidden += [(shapes, i) for i in out_of_view(world, shapes, eye, rotation, intrinsics)]
    client = world.client
    try:
        for shapes, i in hidden:
            pb.changeVisualShape(shapes.body, int(shapes.links[i]), shapeIndex=int(shapes.indices[i]),
                                 rgbaColor=(0, 0, 0, 0), physicsClientId=client)
        yield len(hidden)
    finally:
        for shapes, i in hidden:
            pb.changeVisualShape(shapes.body, int(shapes.links[i]), shapeIndex=int(shapes.indices[i]),
                                 rgbaColor=shapes.colours[i], physicsClientId=client)


def _robot_bodies(world) -> list[int]:
    robots = getattr(world, "robots", None)
    return [robot.robot for robot in robots.values()] if robots else [world.robot]
