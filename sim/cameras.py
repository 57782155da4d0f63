"""The robot's cameras, rendered from a :class:`sim.world.World`.

Two cameras matter to the fault monitor: a head camera with a depth
buffer (the real PR2 carries a Kinect there; this URDF has no Kinect link,
so the wide-stereo optical frame with a depth buffer stands in for it) and
the right forearm camera, ``r_forearm_cam_optical_frame``, which looks
along the forearm at the gripper.  Both are optical frames (z forward,
x right, y down); a frame's ``pose`` maps that frame into the robot's base
frame, which is what :mod:`perception` answers in.

Rendering uses ER_TINY_RENDERER (headless, deterministic).  The world makes
the ``high_def_frame`` box invisible, which keeps that renderer from
hanging; :func:`hide_renderer_hazards` does it again for worlds built
otherwise.  Before a world's first frame the floor is moved to the end of
the drawing order (:func:`draw_floor_last`): the same pixels, in 17 % less
time.  PyBullet's EGL renderer was measured as the alternative: on this
headless machine it runs on Mesa's llvmpipe, is no faster than the tiny
renderer and draws other pixels (the colour model is trained on the tiny
renderer's), so it is not used.

A :class:`SceneStamp` says where the parts and a camera were when a frame
was rendered, so a caller can tell whether a new frame could show the
parts anywhere else (:mod:`sim.sensing` reuses its head frame until then).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np
from sim.bullet import pb

from perception.colours import PART_COLOURS
from perception.geometry import Intrinsics, metric_depth, pose_matrix
from perception.histogram import BACKGROUND, IGNORE

from .culling import culled


@dataclass(frozen=True)
class Light:
    """The tiny renderer's light; ``None`` fields keep PyBullet's defaults."""

    direction: tuple[float, float, float] | None = None
    colour: tuple[float, float, float] | None = None
    ambient: float | None = None
    diffuse: float | None = None
    specular: float | None = None
    shadow: bool = False

    def kwargs(self) -> dict:
        out: dict = {"shadow": int(self.shadow)}
        if self.direction is not None:
            out["lightDirection"] = list(self.direction)
        if self.colour is not None:
            out["lightColor"] = list(self.colour)
        if self.ambient is not None:
            out["lightAmbientCoeff"] = self.ambient
        if self.diffuse is not None:
            out["lightDiffuseCoeff"] = self.diffuse
        if self.specular is not None:
            out["lightSpecularCoeff"] = self.specular
        return out


@dataclass
class Frame:
    """One rendered image with what the robot knows about its camera."""

    rgb: np.ndarray                 # HxWx3 uint8
    depth_m: np.ndarray | None      # HxW metres along the optical axis
    segmentation: np.ndarray        # HxW body id per pixel (-1 where nothing)
    intrinsics: Intrinsics
    pose: np.ndarray                # 4x4, optical frame -> robot base frame
    robot_id: int
    part_ids: dict[str, int] = field(default_factory=dict)
    #: a team's other robots: their bodies are masked too (each robot knows where its teammates stand)
    teammate_ids: tuple[int, ...] = ()

    @property
    def robot_mask(self) -> np.ndarray:
        """The robot's own pixels (its self-model), and its teammates', to be masked before detection."""
        if self.teammate_ids:
            return np.isin(self.segmentation, (self.robot_id, *self.teammate_ids))
        return self.segmentation == self.robot_id

    def part_mask(self, name: str) -> np.ndarray:
        """Ground truth: pixels of one part.  For training and tests only."""
        return self.segmentation == self.part_ids[name]

    def training_labels(self) -> np.ndarray:
        """Ground truth class per pixel for training: parts, background, robot ignored."""
        labels = np.full(self.segmentation.shape, BACKGROUND, np.uint8)
        for index, colour in enumerate(PART_COLOURS, start=1):
            if colour in self.part_ids:
                labels[self.segmentation == self.part_ids[colour]] = index
        labels[self.robot_mask] = IGNORE
        return labels


@dataclass(frozen=True)
class Camera:
    """A camera fixed to a robot link (an optical frame)."""

    link: str
    horizontal_fov_deg: float
    width: int = 320
    height: int = 240
    near: float = 0.05
    far: float = 5.0
    with_depth: bool = True

    def at(self, width: int, height: int) -> "Camera":
        return Camera(self.link, self.horizontal_fov_deg, width, height, self.near, self.far, self.with_depth)

    @property
    def intrinsics(self) -> Intrinsics:
        return Intrinsics.from_fov(self.width, self.height, self.horizontal_fov_deg, self.near, self.far)

    def pose(self, world) -> np.ndarray:
        """Optical frame -> robot base frame, from the robot's joint state (forward kinematics)."""
        position, quaternion = world.link_pose(self.link)
        link_in_world = pose_matrix(position, _rotation(quaternion))
        return np.linalg.inv(base_pose(world)) @ link_in_world

    def render(self, world, light: Light | None = None) -> Frame:
        draw_floor_last(world)
        position, quaternion = world.link_pose(self.link)
        rotation = _rotation(quaternion)
        eye = np.asarray(position, float)
        view = pb.computeViewMatrix(eye.tolist(), (eye + rotation[:, 2]).tolist(), (-rotation[:, 1]).tolist())
        intrinsics = self.intrinsics
        projection = pb.computeProjectionMatrixFOV(intrinsics.vertical_fov_deg, self.width / self.height, self.near, self.far)
        light = light or Light()
        with culled(world, eye, rotation, intrinsics, enabled=not light.shadow):
            _, _, rgba, depth, seg = pb.getCameraImage(
                self.width, self.height, view, projection, renderer=pb.ER_TINY_RENDERER,
                physicsClientId=world.client, **light.kwargs())
        rgba = np.asarray(rgba, np.uint8).reshape(self.height, self.width, 4)
        depth_m = metric_depth(np.asarray(depth, np.float32).reshape(self.height, self.width), intrinsics) if self.with_depth else None
        segmentation = np.asarray(seg, np.int32).reshape(self.height, self.width)
        pose = np.linalg.inv(base_pose(world)) @ pose_matrix(eye, rotation)
        teammates = tuple(r.robot for r in getattr(world, "robots", {}).values() if r.robot != world.robot)
        return Frame(np.ascontiguousarray(rgba[..., :3]), depth_m, segmentation, intrinsics, pose,
                     world.robot, dict(world.parts), teammates)


#: a part or camera that moved less than this since a frame cannot show anywhere else in it
#: (1 mm is under half a pixel at the head camera's 0.5 m or more from the table)
STILL_M = 1e-3
STILL_RAD = 5e-3


Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]  # position, quaternion (x y z w)


@dataclass(frozen=True)
class SceneStamp:
    """Where the parts and one camera were when a frame was rendered (simulator state, for caching only)."""

    camera: Pose
    parts: dict[str, Pose]

    @classmethod
    def now(cls, world, camera: "Camera", leave_out: tuple[str, ...] = ()) -> "SceneStamp":
        """The camera's pose and every part's but those in ``leave_out``."""
        parts = {name: pb.getBasePositionAndOrientation(body, physicsClientId=world.client)
                 for name, body in world.parts.items() if name not in leave_out}
        position, quaternion = world.link_pose(camera.link)
        return cls((tuple(position), tuple(quaternion)), parts)

    def moved_since(self, earlier: "SceneStamp") -> bool:
        """Has the camera or any part of this stamp moved by more than STILL_M / STILL_RAD since ``earlier``
        (or was it left out of ``earlier``)?"""
        pairs = [(self.camera, earlier.camera)] + [(pose, earlier.parts.get(name)) for name, pose in self.parts.items()]
        return any(old is None or _pose_moved(new, old) for new, old in pairs)


def _pose_moved(new: Pose, old: Pose) -> bool:
    """Plain floats, not numpy: every leaf asks every cycle, and this runs for each part each time."""
    if math.dist(new[0], old[0]) > STILL_M:
        return True
    cos_half = min(1.0, abs(sum(a * b for a, b in zip(new[1], old[1]))))  # q and -q are the same rotation
    return 2.0 * math.acos(cos_half) > STILL_RAD


#: False: leave the floor first in the drawing order, as before (the run benchmark's peer)
DRAW_FLOOR_LAST = True
_FLOOR_DRAWN_LAST: "weakref.WeakSet" = weakref.WeakSet()


def draw_floor_last(world) -> None:
    """Make the floor the last body the tiny renderer draws (once per world; same pixels, less work).

    ER_TINY_RENDERER draws bodies in the order they were made and shades
    every fragment that passes the depth test.  The floor comes first and
    fills the whole image, so most of its shading used to be painted over
    by the table, the robot and the parts.  The same mesh, made again as a
    visual-only body after them (no collision shape: physics is unchanged),
    with the original made transparent (which the renderer skips), gives
    the same RGB and depth pixels; only the floor's segmentation id is the
    new body's.
    """
    if not DRAW_FLOOR_LAST or world in _FLOOR_DRAWN_LAST:
        return
    _FLOOR_DRAWN_LAST.add(world)
    client = world.client
    for body in range(pb.getNumBodies(physicsClientId=client)):
        if pb.getBodyInfo(body, physicsClientId=client)[1] != b"plane":
            continue
        for shape in pb.getVisualShapeData(body, physicsClientId=client):
            visual = pb.createVisualShape(pb.GEOM_MESH, fileName=shape[4].decode(), meshScale=shape[3],
                                          rgbaColor=shape[7], visualFramePosition=shape[5],
                                          visualFrameOrientation=shape[6], physicsClientId=client)
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            pb.createMultiBody(0, -1, visual, basePosition=position, baseOrientation=orientation, physicsClientId=client)
            pb.changeVisualShape(body, shape[1], rgbaColor=(0, 0, 0, 0), physicsClientId=client)


def _rotation(quaternion) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(list(quaternion))).reshape(3, 3)


def base_pose(world) -> np.ndarray:
    position, quaternion = pb.getBasePositionAndOrientation(world.robot, physicsClientId=world.client)
    return pose_matrix(position, _rotation(quaternion))


def hide_renderer_hazards(world) -> None:
    """Make the ``high_def_frame`` box transparent: it can hang ER_TINY_RENDERER."""
    try:
        link = world.link_index("high_def_frame")
    except KeyError:
        return
    pb.changeVisualShape(world.robot, link, rgbaColor=(0, 0, 0, 0), physicsClientId=world.client)


#: the head camera with depth (stands in for the PR2's head Kinect)
HEAD_CAMERA = Camera("wide_stereo_optical_frame", horizontal_fov_deg=70.0, width=320, height=240)
#: the right forearm camera, looking along the forearm at the gripper; RGB only
FOREARM_CAMERA = Camera("r_forearm_cam_optical_frame", horizontal_fov_deg=90.0, width=160, height=120, with_depth=False)


def random_light(rng: np.random.Generator) -> Light:
    """A light from somewhere above, of varied strength and tint."""
    azimuth = rng.uniform(0, 2 * np.pi)
    elevation = rng.uniform(0.4, 1.4)
    direction = (np.cos(azimuth) * np.cos(elevation), np.sin(azimuth) * np.cos(elevation), np.sin(elevation))
    tint = tuple(float(c) for c in 1.0 - rng.uniform(0.0, 0.15, size=3))
    return Light(direction=tuple(float(d) * 10 for d in direction), colour=tint,
                 ambient=float(rng.uniform(0.35, 0.75)), diffuse=float(rng.uniform(0.3, 0.7)),
                 specular=float(rng.uniform(0.0, 0.4)), shadow=bool(rng.random() < 0.5))


def scatter_parts(world, rng: np.random.Generator) -> None:
    """Teleport every part to a random pose on the table (training worlds only)."""
    scene = world.scene
    x_min, x_max, y_min, y_max = scene.table_extent
    for name, body in world.parts.items():
        x = rng.uniform(max(x_min + 0.05, 0.40), min(x_max - 0.1, 1.1))
        y = rng.uniform(y_min + 0.1, y_max - 0.1)
        z = scene.part_z(name)
        yaw = rng.uniform(-np.pi, np.pi)
        pb.resetBasePositionAndOrientation(body, (x, y, z), pb.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=world.client)


def parts_before(world, camera: Camera, rng: np.random.Generator) -> None:
    """Teleport the parts into ``camera``'s view, 0.12-0.5 m in front of it (close-ups for training)."""
    cam_world = base_pose(world) @ camera.pose(world)
    for body in world.parts.values():
        depth = rng.uniform(0.12, 0.5)
        local = np.array([rng.uniform(-0.6, 0.6) * depth, rng.uniform(-0.45, 0.45) * depth, depth, 1.0])
        position = (cam_world @ local)[:3]
        orientation = pb.getQuaternionFromEuler(tuple(rng.uniform(-np.pi, np.pi, size=3)))
        pb.resetBasePositionAndOrientation(body, position.tolist(), orientation, physicsClientId=world.client)


def training_frames(world, count: int, seed: int = 0, cameras: tuple[Camera, ...] | None = None):
    """``count`` labelled frames: parts scattered on the table or held close to a camera, varied light.

    The world's parts are moved: use a world built for training only.
    """
    rng = np.random.default_rng(seed)
    cameras = cameras or (HEAD_CAMERA, FOREARM_CAMERA.at(320, 240))
    for i in range(count):
        camera = cameras[i % len(cameras)]
        if camera.link == HEAD_CAMERA.link or rng.random() < 0.3:
            scatter_parts(world, rng)
        else:
            parts_before(world, camera, rng)
        yield camera.render(world, random_light(rng))
