"""The simulated world: a PR2 at a table with the EKET parts, in PyBullet.

One :class:`World` owns one PyBullet client.  Time is simulated: it only
moves when :meth:`World.step` (or :meth:`World.advance_to`) runs physics,
so a run is deterministic and never depends on wall time.  The physics
step is derived from the control cycle the world is built for
(``cycle_s``): the whole number of steps of at most 1/240 s that fills one
cycle exactly, so the run's clock and the world's time never drift apart.  The
robot holds every movable joint with position control (otherwise its arms
sag); motions change those targets (:meth:`World.set_joint_targets`).
A robot's right gripper (:class:`~sim.robot.Gripper`) is the only way a part gets
attached to it, so "held" means one thing for the robot, the human and tests.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from sim.bullet import pb
import pybullet_data

from .pr2 import (  # noqa: F401  (the PR2's names, where code written for one robot imports them)
    MAX_OPENING, RIGHT_ARM_JOINTS, RIGHT_FINGER_JOINTS, SHOULDER_LINK, TOOL_LINK, finger_angle,
)
from .robot import Gripper, Robot  # noqa: F401
from .scene import Scene, SceneError, load_scene

PHYSICS_HZ = 240  # the slowest physics rate the PR2's contacts stay stable at
DT = 1.0 / PHYSICS_HZ
DEFAULT_CYCLE_S = 0.05  # one control cycle of the task tree
#: m beyond two reach radii that two robots' shoulders must keep apart (the team's workspace rule)
WORKSPACE_MARGIN = 0.1
CLOSEST_QUERY_M = 5.0  # how far apart two robots may be for their closest points to be measured


def physics_steps_per_cycle(cycle_s: float) -> int:
    """Physics steps of at most 1/240 s that make up one control cycle exactly."""
    if not cycle_s > 0:
        raise ValueError(f"a control cycle must be longer than 0 s, not {cycle_s}")
    return max(1, math.ceil(round(cycle_s * PHYSICS_HZ, 6)))


def physics_dt(cycle_s: float) -> float:
    """The physics step for a control cycle: 1/240 s when the cycle is a whole number of those."""
    steps = physics_steps_per_cycle(cycle_s)
    return DT if abs(steps * DT - cycle_s) < 1e-12 else cycle_s / steps

def _frame_the_table(client: int) -> None:
    """PyBullet's window opens 5 m from the origin with three empty camera previews
    (the robot's cameras render offscreen); show the robot at the table instead."""
    for flag in (pb.COV_ENABLE_GUI, pb.COV_ENABLE_RGB_BUFFER_PREVIEW, pb.COV_ENABLE_DEPTH_BUFFER_PREVIEW,
                 pb.COV_ENABLE_SEGMENTATION_MARK_PREVIEW):
        pb.configureDebugVisualizer(flag, 0, physicsClientId=client)
    pb.resetDebugVisualizerCamera(cameraDistance=1.9, cameraYaw=150, cameraPitch=-32,
                                  cameraTargetPosition=(0.55, -0.1, 0.55), physicsClientId=client)


#: what a world answers about its first robot, so code written for one robot needs no names
PRIMARY_ROBOT_API = frozenset({
    "robot", "num_joints", "gripper", "kinematics", "neutral_tool_position", "link_index", "link_name", "joint_index",
    "joint_limits", "joint_position", "link_pose", "link_frames", "tool_position", "tool_yaw", "reachable",
    "reset_joint", "set_joint_targets", "to_world", "yaw_to_world",
})


class World:
    """The table, the parts and the robots (:class:`~sim.robot.Robot`, one or more, as the scene
    says); ground truth is for tests only.  Asked about a robot's body, joints or gripper, the world
    answers for its first robot (:data:`PRIMARY_ROBOT_API`)."""

    def __init__(self, client: int, scene: Scene, seed: int = 0, cycle_s: float = DEFAULT_CYCLE_S) -> None:
        self.client = client
        self.scene = scene
        self.cycle_s = float(cycle_s)
        self.steps_per_cycle = physics_steps_per_cycle(cycle_s)
        self.dt = physics_dt(cycle_s)
        self.rng = np.random.default_rng(seed)
        self._steps = 0
        self._step_hooks: list = []
        self.robots: dict[str, Robot] = {}
        try:
            names = list(scene.robots)
            self.robots[names[0]] = Robot(self, names[0], scene.robots[names[0]])  # bodies in the one-robot order
            self.table = self._load_table()
            for name in names[1:]:
                self.robots[name] = Robot(self, name, scene.robots[name])
            for robot in self.robots.values():
                robot.take_posture(scene)
            self.primary = self.robots[names[0]]
            self.parts = {name: self._load_part(name) for name in scene.parts}
            self.scene.check_reach(lambda xyz: any(robot.reachable(xyz) for robot in self.robots.values()))
            self._check_workspaces_apart()
        except BaseException:
            self.close()
            raise

    def __getattr__(self, name: str):
        if name in PRIMARY_ROBOT_API and "primary" in self.__dict__:
            return getattr(self.primary, name)
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r}")

    def _check_workspaces_apart(self) -> None:
        """The team's workspace rule: no point is within reach of two robots, so no arm can touch
        another robot (every link of an arm lies within its reach of its shoulder)."""
        shoulders = {name: robot.link_pose(SHOULDER_LINK)[0] for name, robot in self.robots.items()}
        names = list(shoulders)
        needed = 2 * self.scene.reach_radius + WORKSPACE_MARGIN
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                apart = float(np.linalg.norm(shoulders[a] - shoulders[b]))
                if apart < needed:
                    raise SceneError(f"{self.scene.path}: robots.{b}: its reach meets robot {a}'s ({apart:.2f} m between "
                                     f"their shoulders, at least {needed:.2f} m needed); stand the robots further apart")

    def robots_closest_m(self, within: float = CLOSEST_QUERY_M) -> float:
        """The smallest distance between two robots' bodies now, if under ``within`` m (else inf)."""
        bodies = [robot.robot for robot in self.robots.values()]
        closest = math.inf
        for i, a in enumerate(bodies):
            for b in bodies[i + 1:]:
                points = pb.getClosestPoints(a, b, within, physicsClientId=self.client)
                closest = min([closest, *(p[8] for p in points)])
        return closest

    # -- construction -------------------------------------------------

    @classmethod
    def load(cls, scene_path: str | Path | None = None, gui: bool = False, seed: int = 0,
             cycle_s: float = DEFAULT_CYCLE_S) -> "World":
        """Read and validate the scene, then build it in a new PyBullet client (headless by default)."""
        scene = load_scene(scene_path)
        dt = physics_dt(cycle_s)
        client = pb.connect(pb.GUI if gui else pb.DIRECT)
        try:
            pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
            pb.setGravity(0, 0, -9.81, physicsClientId=client)
            pb.setTimeStep(dt, physicsClientId=client)
            pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=client)
            pb.loadURDF("plane.urdf", physicsClientId=client)
            if gui:
                _frame_the_table(client)
            return cls(client, scene, seed, cycle_s)
        except BaseException:
            if pb.isConnected(client):
                pb.disconnect(client)
            raise

    def close(self) -> None:
        for robot in self.__dict__.get("robots", {}).values():
            robot.close()
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _load_table(self) -> int:
        s = self.scene
        return pb.loadURDF("table/table.urdf", basePosition=s.table_position,
                           baseOrientation=pb.getQuaternionFromEuler((0, 0, s.table_yaw)),
                           useFixedBase=True, physicsClientId=self.client)

    def _load_part(self, name: str) -> int:
        spec = self.scene.parts[name]
        half = [v / 2 for v in spec.size]
        collision = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=(*spec.rgb, 1.0), physicsClientId=self.client)
        body = pb.createMultiBody(spec.mass, collision, visual, basePosition=self.scene.start_xyz(name),
                                  baseOrientation=pb.getQuaternionFromEuler((0, 0, spec.start.yaw)), physicsClientId=self.client)
        pb.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.001, physicsClientId=self.client)
        return body

    # -- ground truth -------------------------------------------------

    def part_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth position and quaternion of a part (for tests and the simulated human)."""
        position, orientation = pb.getBasePositionAndOrientation(self.parts[name], physicsClientId=self.client)
        return np.array(position), np.array(orientation)

    def part_yaw(self, name: str) -> float:
        return pb.getEulerFromQuaternion(self.part_pose(name)[1])[2]

    # -- the world's own steps ------------------------------------------

    def add_step_hook(self, hook) -> None:
        """Call ``hook()`` before every physics step (the simulated human holding a part uses this)."""
        self._step_hooks.append(hook)

    def remove_step_hook(self, hook) -> None:
        if hook in self._step_hooks:
            self._step_hooks.remove(hook)

    # -- time ---------------------------------------------------------

    @property
    def now(self) -> float:
        """Simulated seconds since the world was built."""
        return self._steps * self.dt

    def cycle(self) -> float:
        """One control cycle of physics, for a behaviour that is its own clock (no run around it)."""
        return self.step(self.steps_per_cycle)

    @property
    def steps(self) -> int:
        return self._steps

    def step(self, n: int = 1) -> float:
        """Run ``n`` physics steps of ``dt``; returns the new simulated time."""
        for _ in range(int(n)):
            for hook in list(self._step_hooks):
                hook()
            pb.stepSimulation(physicsClientId=self.client)
            self._steps += 1
        return self.now

    def advance_to(self, sim_t: float) -> float:
        """Keep physics running until simulated time reaches ``sim_t`` (no-op if already there)."""
        remaining = math.ceil(round((sim_t - self.now) / self.dt, 6))
        if remaining > 0:
            self.step(remaining)
        return self.now
