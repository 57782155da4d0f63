"""What the robot perceives of the parts, from its cameras.

This is the only place the simulator and :mod:`perception` meet: render a
camera frame, hand its arrays to the detector, and answer in the robot's
base frame.  Everything the robot "knows" here comes from images, its own
joint state (camera poses, the tool point) and its self-model (which
pixels are its own body); the parts' true poses are never read.

``noise_sigma`` adds sensor noise to every frame, so the fault monitor can
be shown not to raise false alarms on a noisy camera.

Rendering is most of a run's cost, and every leaf asks for its potential
every cycle, so a head frame is reused: for ``locate_max_age_s`` simulated
seconds, and after that for as long as no part and not the head camera
has moved since it was rendered (:class:`~sim.cameras.SceneStamp`; the
simulator decides that, the robot is told nothing of the parts' poses).
The arm's own motion does not count, nor that of the part in its gripper,
for a part the frame saw clear: the arm can only hide it; the part it
carries is where the gripper is, and no decision looks for it in the head
camera until it is let go (then it counts again, and a frame rendered
while it was held is stale).  A part the frame saw hidden or cut off (or
not at all) is looked for afresh at the old age, as the arm may have moved
off it, or it may have moved while hidden (a part just put down).  A
caller that asks for a frame no older than 0 s (the reach check, a fault's
snapshot) always gets a new one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.augment import sensor_noise
from perception.blobs import BlobDetector
from perception.geometry import project
from perception.held import HeldCheck, held_in_gripper
from perception.histogram import HsvHistogramModel
from perception.imageio import read_model
from perception.locate import PartSighting, locate

from .cameras import FOREARM_CAMERA, HEAD_CAMERA, Camera, Frame, SceneStamp, base_pose

TOOL_LINK = "r_gripper_tool_frame"


def _clear(sighting: PartSighting) -> bool:
    """Seen whole, or completed from its known footprint."""
    return not sighting.occluded or sighting.completed


@dataclass
class HeadView:
    """One head-camera frame and the parts seen in it."""

    frame: Frame
    sightings: dict[str, PartSighting]
    sim_t: float
    blobs: dict = field(default_factory=dict)
    stamp: SceneStamp | None = None


class Sensing:
    """Perceived part positions (head camera) and held checks (forearm camera)."""

    #: reuse a head frame past its age while nothing it shows of the parts can have changed
    #: (False: re-render at every age, as before; the run benchmark's peer)
    REUSE_STILL_FRAMES = True

    def __init__(self, world, model: HsvHistogramModel | None = None, head_camera: Camera = HEAD_CAMERA,
                 forearm_camera: Camera = FOREARM_CAMERA, noise_sigma: float = 0.0, seed: int = 0,
                 locate_max_age_s: float = 0.2, reuse_still_frames: bool | None = None) -> None:
        self.world = world
        self.model = model or read_model()
        self.detector = BlobDetector(self.model)
        self.head_camera = head_camera
        self.forearm_camera = forearm_camera
        self.noise_sigma = noise_sigma
        self.locate_max_age_s = locate_max_age_s
        self.reuse_still_frames = self.REUSE_STILL_FRAMES if reuse_still_frames is None else reuse_still_frames
        self.rng = np.random.default_rng(seed)
        self._head: HeadView | None = None
        self._still_at: float | None = None  # the last instant the scene was found unchanged since _head
        self.last_seen: dict[str, PartSighting] = {}  # last clear sighting of each part
        self.frames_rendered = {"head": 0, "forearm": 0}
        #: head frames reused past their age because nothing had moved
        self.frames_reused = 0
        #: the last forearm frame rendered and its simulated time (a recorder shows it; nothing else reads it)
        self.last_forearm: tuple[float, Frame] | None = None

    def _noisy(self, frame: Frame) -> Frame:
        if self.noise_sigma > 0:
            frame.rgb = sensor_noise(frame.rgb, self.rng, self.noise_sigma)
        return frame

    # -- head camera ----------------------------------------------------
    def head_view(self, max_age_s: float = 0.0, part: str | None = None) -> HeadView:
        """The parts seen by the head camera, re-rendered when older than ``max_age_s``
        unless nothing has moved since (with ``max_age_s`` 0: re-rendered unless rendered at this instant)."""
        now = self.world.now
        if self._needs_render(now, max_age_s, part):
            stamp = self._stamp() if self.reuse_still_frames else None
            frame = self._noisy(self.head_camera.render(self.world))
            self.frames_rendered["head"] += 1
            robot = frame.robot_mask
            blobs = self.detector.detect(frame.rgb, robot)
            sightings = {colour: locate(blob, frame.depth_m, frame.intrinsics, frame.pose,
                                        self._others(robot, blobs, colour), robot, self._footprint(colour))
                         for colour, blob in blobs.items()}
            self._head = HeadView(frame, sightings, now, blobs, stamp)
            self._still_at = None
            self.last_seen.update({c: s for c, s in sightings.items() if _clear(s)})
        return self._head

    def _needs_render(self, now: float, max_age_s: float, part: str | None = None) -> bool:
        head = self._head
        if head is None or now < head.sim_t:
            return True
        if now - head.sim_t <= max_age_s:
            return False
        if max_age_s <= 0 or head.stamp is None or part is None:
            return True
        if part != self._held() and not (part in head.sightings and _clear(head.sightings[part])):
            return True  # hidden or cut off in that frame: the arm may have moved off it since (or it moved while hidden)
        if self._still_at != now:  # every leaf asks in the same cycle: look at the scene once per instant
            if self._stamp().moved_since(head.stamp):
                return True
            self._still_at = now
        self.frames_reused += 1
        return False

    def _held(self) -> str | None:
        return getattr(getattr(self.world, "gripper", None), "held", None)

    def _stamp(self) -> SceneStamp:
        held = self._held()
        return SceneStamp.now(self.world, self.head_camera, leave_out=(held,) if held else ())

    @property
    def latest_head_view(self) -> HeadView | None:
        """The last head frame rendered, without rendering one (for a recorder)."""
        return self._head

    def _footprint(self, name: str) -> tuple[float, float] | None:
        """The part's known (length, width): the robot knows the parts it assembles."""
        spec = getattr(self.world, "scene", None) and self.world.scene.parts.get(name)
        return (spec.size[0], spec.size[1]) if spec else None

    @staticmethod
    def _others(robot: np.ndarray, blobs: dict, colour: str) -> np.ndarray:
        """Pixels that are neither this part nor the surface under it: the robot and the other parts."""
        others = robot.copy()
        for other, blob in blobs.items():
            if other != colour:
                vs, us = blob.pixels()
                others[vs, us] = True
        return others

    def sighting(self, name: str, max_age_s: float = 0.0) -> PartSighting | None:
        """Part ``name`` in the current head frame, or None if it is not in view."""
        return self.head_view(max_age_s).sightings.get(name)

    def locate(self, name: str, max_age_s: float | None = None) -> np.ndarray | None:
        """Perceived centre of part ``name`` in the robot's base frame.

        When the arm hides the part (wholly, or so much that its footprint
        cannot be completed), its last clear sighting stands in; a partial
        sighting is used only when there is none (None if never seen).  Frames are reused for ``max_age_s`` simulated
        seconds (``locate_max_age_s`` by default), since every leaf asks every
        cycle for its potential.
        """
        age = self.locate_max_age_s if max_age_s is None else max_age_s
        current = self.head_view(age, name).sightings.get(name)
        if current is None or not _clear(current):
            current = self.last_seen.get(name, current)
        return None if current is None else np.array(current.centre)

    # -- forearm camera -------------------------------------------------
    def forearm_frame(self) -> Frame:
        self.frames_rendered["forearm"] += 1
        frame = self._noisy(self.forearm_camera.render(self.world))
        self.last_forearm = (self.world.now, frame)
        return frame

    def tool_projection(self, frame: Frame) -> tuple[float, float, float] | None:
        """Pixel (u, v) and depth of the tool point in a forearm frame (from the arm's forward kinematics)."""
        tool_world = np.append(self.world.link_pose(TOOL_LINK)[0], 1.0)
        tool_in_base = (np.linalg.inv(base_pose(self.world)) @ tool_world)[:3]
        return project(tool_in_base, frame.pose, frame.intrinsics)

    def held(self, name: str, frame: Frame | None = None) -> HeldCheck:
        """Does the forearm camera see part ``name`` in the gripper?"""
        frame = frame or self.forearm_frame()
        tool = self.tool_projection(frame)
        radius_px = None
        spec = self.world.scene.parts.get(name) if hasattr(self.world, "scene") else None
        if tool is not None and spec is not None:
            radius = 0.5 * float(np.linalg.norm(spec.size))
            radius_px = frame.intrinsics.focal * radius / max(tool[2] - radius, 0.02)
        return held_in_gripper(frame.rgb, name, self.model, None if tool is None else tool[:2], frame.robot_mask, radius_px)
