"""What only the process that holds the world and the tree can see, sampled on simulated time.

The sampler rides on the world's physics steps (a step hook), so it needs
no place in the run's loop and samples at the same simulated moments
whatever the loop does.  It never changes what the robot perceives: a
camera frame the robot has just rendered is reused, otherwise one is
rendered straight from the camera, past :class:`sim.sensing.Sensing` and
its memory of sightings, so a recorded run behaves as an unrecorded one.

Rendering is the recording's main cost (a head frame takes as long as
about 40 physics steps), so while the robot is not looking through a
camera (a dialogue's pause, the arm parked) that camera is recorded at
``IDLE_CAMERA_HZ`` only.
"""

from __future__ import annotations

import numpy as np
from sim.bullet import pb

from sim.cameras import base_pose

from .recorder import BoxPose, NodeStatus, RunRecorder

#: the PR2 gripper's rough extent (m), drawn as a box at the tool frame
GRIPPER_SIZE = (0.06, 0.09, 0.03)
#: frames per simulated second of a camera the robot is not using, rendered for the recording alone
IDLE_CAMERA_HZ = 0.5


class WorldSampler:
    """Hands the recorder the world's state, the tree's levels and the cameras' frames on simulated time."""

    def __init__(self, recorder: RunRecorder, world, sensing, tree, bus, camera_hz: float = 2.0, state_hz: float = 5.0) -> None:
        self.recorder = recorder
        self.world = world
        self.sensing = sensing
        self.tree = tree
        self.bus = bus
        self.camera_period = 1.0 / camera_hz
        self.state_period = 1.0 / state_hz
        self._next_camera = 0.0
        self._next_state = 0.0
        self._logged_frames: dict[str, float] = {}
        #: frames rendered for the recording alone (the robot rendered none recently): its main cost
        self.rendered = {"head_camera": 0, "forearm_camera": 0}
        self.colours = {name: spec.rgb for name, spec in world.scene.parts.items()}
        self._log_static_scene()
        world.add_step_hook(self.on_step)

    def detach(self) -> None:
        self.world.remove_step_hook(self.on_step)

    def on_step(self) -> None:
        now = self.world.now
        if now + 1e-9 >= self._next_state:
            self._next_state = now + self.state_period
            self.recorder.log_tree(now, tree_status(self.tree.root))
            self._log_poses(now)
        if now + 1e-9 >= self._next_camera:
            self._next_camera = now + self.camera_period
            self._log_cameras(now)
        self.recorder.catch_up(self.bus.messages)

    def finish(self) -> None:
        """The last state and every message still unlogged."""
        self.detach()
        self.recorder.log_tree(self.world.now, tree_status(self.tree.root))
        self._log_poses(self.world.now)
        self.recorder.catch_up(self.bus.messages)

    # -- cameras -------------------------------------------------------------
    def _log_cameras(self, now: float) -> None:
        sensing = self.sensing
        head = sensing.latest_head_view
        if head is not None and self._fresh("head_camera", head.sim_t, now):
            self._log_frame("head_camera", head.sim_t, head.frame, head.blobs)
        elif self._idle_frame_due("head_camera", now):
            self._log_frame("head_camera", now, *self._render("head_camera", sensing.head_camera))
        forearm = sensing.last_forearm
        if forearm is not None and self._fresh("forearm_camera", forearm[0], now):
            frame = forearm[1]
            self._log_frame("forearm_camera", forearm[0], frame, sensing.detector.detect(frame.rgb, frame.robot_mask))
        elif self._idle_frame_due("forearm_camera", now):
            self._log_frame("forearm_camera", now, *self._render("forearm_camera", sensing.forearm_camera))

    def _fresh(self, camera: str, frame_t: float, now: float) -> bool:
        """Rendered by the robot within the last period, and not logged yet."""
        return now - frame_t < self.camera_period and frame_t > self._logged_frames.get(camera, -1.0)

    def _idle_frame_due(self, camera: str, now: float) -> bool:
        return now - self._logged_frames.get(camera, -1e9) >= 1.0 / IDLE_CAMERA_HZ - 1e-9

    def _render(self, name: str, camera):
        self.rendered[name] += 1
        frame = camera.render(self.world)
        return frame, self.sensing.detector.detect(frame.rgb, frame.robot_mask)

    def _log_frame(self, camera: str, sim_t: float, frame, blobs: dict) -> None:
        self._logged_frames[camera] = sim_t
        self.recorder.log_camera(camera, sim_t, frame.rgb, blobs, frame.intrinsics.focal,
                                 base_pose(self.world) @ frame.pose, self.colours)

    # -- poses -----------------------------------------------------------------
    def _log_static_scene(self) -> None:
        scene = self.world.scene
        targets = {name: BoxPose(scene.place_xyz(name), tuple(pb.getQuaternionFromEuler((0, 0, spec.place.yaw))),
                                 spec.size, spec.rgb) for name, spec in scene.parts.items()}
        self.recorder.log_boxes("world/targets", targets, static=True, solid=False)
        x0, x1, y0, y1 = scene.table_extent
        table = BoxPose(((x0 + x1) / 2, (y0 + y1) / 2, scene.table_top_z - 0.01), (0, 0, 0, 1),
                        (x1 - x0, y1 - y0, 0.02), (0.75, 0.62, 0.45))
        self.recorder.log_boxes("world/table", {"table": table}, static=True)

    def _log_poses(self, now: float) -> None:
        world = self.world
        parts = {}
        for name, spec in world.scene.parts.items():
            position, quaternion = world.part_pose(name)
            parts[name] = BoxPose(tuple(position), tuple(quaternion), spec.size, spec.rgb)
        self.recorder.log_boxes("world/parts", parts, sim_t=now)
        for index, robot in enumerate(getattr(world, "robots", {"": world}).values()):
            _, positions, quaternions, parents = robot.link_frames()
            rotations = rotation_matrices(quaternions)
            tool_position, tool_quaternion = robot.link_pose("r_gripper_tool_frame")
            held = robot.gripper.held
            gripper = BoxPose(tuple(tool_position), tuple(tool_quaternion), GRIPPER_SIZE, (0.55, 0.55, 0.6),
                              f"gripper holding {held}" if held else "gripper")
            self.recorder.log_robot(now, positions, rotations, parents, gripper, "robot" if index == 0 else f"robot_{robot.name}")


def tree_status(root) -> list[NodeStatus]:
    """Every node, depth first, with its level, potential and state."""
    found = []

    def visit(node, depth: int) -> None:
        found.append(NodeStatus(node.name, node.kind, depth, float(node.activation_level),
                                float(node.activation_potential), _state(node)))
        for child in node.children:
            visit(child, depth + 1)

    visit(root, 0)
    return found


def _state(node) -> str:
    if getattr(node, "given_up", False) and not node.done:
        return "given up"
    if node.done:
        return "done"
    if node.kind == "leaf":
        return "paused" if node.paused else "running" if node.active else "waiting"
    running = node.running_leaf()
    return "waiting" if running is None else "paused" if running.paused else "running"


def rotation_matrices(quaternions: np.ndarray) -> np.ndarray:
    """N x 3 x 3 rotations from N quaternions (x, y, z, w), all at once."""
    x, y, z, w = np.asarray(quaternions, float).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)
