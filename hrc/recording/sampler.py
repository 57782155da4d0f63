"""The robot's side of the recording: what only the robot's process sees, put on the bus when asked.

Nothing is published until a recorder asks (``run/record``, with its
rates).  Then, at each ``clock`` message the robot has caught up with, the
robot publishes the parts', the gripper's and every PR2 link's pose on
``robot/poses`` (at ``state_hz``) and each camera's frame as a JPEG on the
media channel (at ``camera_hz``), all at the bus's simulated time.

It never changes what the robot perceives: a camera frame the robot has
just rendered is reused, otherwise one is rendered straight from the
camera, past :class:`sim.sensing.Sensing` and its memory of sightings, so
a recorded run behaves as an unrecorded one.  Rendering is the
recording's main cost (a head frame takes as long as about 40 physics
steps), so while the robot is not looking through a camera (a dialogue's
pause, the arm parked) that camera is recorded at ``IDLE_CAMERA_HZ`` only.
"""

from __future__ import annotations

import cv2
import numpy as np

from sim.bullet import pb
from sim.cameras import base_pose

from ..topics import POSES_TOPIC, RECORD_TOPIC, SCENE_TOPIC, camera_topic

#: frames per simulated second of a camera the robot is not using, rendered for the recording alone
IDLE_CAMERA_HZ = 0.5
JPEG_QUALITY = 80
CAMERAS = ("head_camera", "forearm_camera")


class WorldSampler:
    """Publishes the world's poses and the cameras' frames on simulated time, once a recorder asks."""

    def __init__(self, bus, world, sensing) -> None:
        self.bus = bus
        self.world = world
        self.sensing = sensing
        self.camera_period: float | None = None
        self.state_period: float | None = None
        self._next_camera = 0.0
        self._next_state = 0.0
        self._logged_frames: dict[str, float] = {}
        bus.subscribe(RECORD_TOPIC, self._on_record)

    @property
    def asked(self) -> bool:
        return self.state_period is not None

    def _on_record(self, message) -> None:
        self.camera_period = 1.0 / float(message.payload["camera_hz"])
        self.state_period = 1.0 / float(message.payload["state_hz"])
        self.bus.publish(SCENE_TOPIC, scene_payload(self.world.scene))

    def on_clock(self, clock_message: dict | None = None) -> None:
        """A ``clock`` hook, after the world has caught up: whatever is due."""
        if not self.asked:
            return
        now = self.bus.clock.now
        if now + 1e-9 >= self._next_state:
            self._next_state = now + self.state_period
            self.bus.publish(POSES_TOPIC, poses_payload(self.world))
        if now + 1e-9 >= self._next_camera:
            self._next_camera = now + self.camera_period
            self._publish_cameras(now)

    # -- cameras -------------------------------------------------------------
    def _publish_cameras(self, now: float) -> None:
        sensing = self.sensing
        head = sensing.latest_head_view
        if head is not None and self._fresh("head_camera", head.sim_t, now):
            self._publish_frame("head_camera", head.sim_t, head.frame, head.blobs)
        elif self._idle_frame_due("head_camera", now):
            self._publish_frame("head_camera", now, *self._render(sensing.head_camera), rendered=True)
        forearm = sensing.last_forearm
        if forearm is not None and self._fresh("forearm_camera", forearm[0], now):
            frame = forearm[1]
            self._publish_frame("forearm_camera", forearm[0], frame, sensing.detector.detect(frame.rgb, frame.robot_mask))
        elif self._idle_frame_due("forearm_camera", now):
            self._publish_frame("forearm_camera", now, *self._render(sensing.forearm_camera), rendered=True)

    def _fresh(self, camera: str, frame_t: float, now: float) -> bool:
        """Rendered by the robot within the last period, and not published yet."""
        return now - frame_t < self.camera_period and frame_t > self._logged_frames.get(camera, -1.0)

    def _idle_frame_due(self, camera: str, now: float) -> bool:
        return now - self._logged_frames.get(camera, -1e9) >= 1.0 / IDLE_CAMERA_HZ - 1e-9

    def _render(self, camera):
        frame = camera.render(self.world)
        return frame, self.sensing.detector.detect(frame.rgb, frame.robot_mask)

    def _publish_frame(self, camera: str, frame_t: float, frame, blobs: dict, rendered: bool = False) -> None:
        self._logged_frames[camera] = frame_t
        height, width = frame.rgb.shape[:2]
        header = {"camera": camera, "frame_t": round(frame_t, 4), "width": width, "height": height,
                  "focal_px": float(frame.intrinsics.focal),
                  "pose": [round(float(v), 5) for v in (base_pose(self.world) @ frame.pose).ravel()],
                  "blobs": {name: [float(v) for v in blob.bbox] for name, blob in blobs.items()},
                  "rendered_for_recording": rendered}
        self.bus.publish_media(camera_topic(camera), header, encoded(frame.rgb, ".jpg"))


def encoded(rgb: np.ndarray, suffix: str) -> bytes:
    """An RGB image as the bytes of a JPEG (``.jpg``) or PNG (``.png``) file."""
    quality = [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY] if suffix == ".jpg" else []
    ok, data = cv2.imencode(suffix, np.ascontiguousarray(rgb[..., ::-1]), quality)
    if not ok:
        raise RuntimeError(f"OpenCV could not encode a camera frame as {suffix}")
    return data.tobytes()


def _pose(position, quaternion) -> list[float]:
    return [round(float(v), 4) for v in (*position, *quaternion)]


def poses_payload(world) -> dict:
    """Every part, and each robot's gripper and links, as [x, y, z, qx, qy, qz, qw]; the first robot is
    ``robot``, a team's others ``robot_<name>``."""
    robots = {}
    for index, robot in enumerate(getattr(world, "robots", {"": world}).values()):
        _, positions, quaternions, parents = robot.link_frames()
        robots["robot" if index == 0 else f"robot_{robot.name}"] = {
            "gripper": _pose(*robot.link_pose("r_gripper_tool_frame")), "held": robot.gripper.held,
            "links": [_pose(p, q) for p, q in zip(positions, quaternions)], "parents": list(parents)}
    return {"parts": {name: _pose(*world.part_pose(name)) for name in world.scene.parts}, "robots": robots}


def scene_payload(scene) -> dict:
    """What does not move: each part's size, colour and target, and the table."""
    parts = {name: {"size": list(spec.size), "rgb": list(spec.rgb),
                    "target": _pose(scene.place_xyz(name), pb.getQuaternionFromEuler((0, 0, spec.place.yaw)))}
             for name, spec in scene.parts.items()}
    x0, x1, y0, y1 = scene.table_extent
    table = {"centre": [(x0 + x1) / 2, (y0 + y1) / 2, scene.table_top_z - 0.01], "size": [x1 - x0, y1 - y0, 0.02]}
    return {"parts": parts, "table": table}
