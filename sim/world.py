"""The simulated world: a PR2 at a table with the EKET parts, in PyBullet.

One :class:`World` owns one PyBullet client.  Time is simulated: it only
moves when :meth:`World.step` (or :meth:`World.advance_to`) runs physics,
so a run is deterministic and never depends on wall time.  The physics
step is derived from the control cycle the world is built for
(``cycle_s``): the whole number of steps of at most 1/240 s that fills one
cycle exactly, so the run's clock and the world's time never drift apart.  The
robot holds every movable joint with position control (otherwise its arms
sag); motions change those targets (:meth:`World.set_joint_targets`).
The right gripper (:class:`Gripper`) is the only way a part gets attached
to the robot, so "held" means one thing for the robot, the human and tests.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from sim.bullet import pb
import pybullet_data

from .pr2 import prepared_urdf
from .scene import Scene, load_scene

PHYSICS_HZ = 240  # the slowest physics rate the PR2's contacts stay stable at
DT = 1.0 / PHYSICS_HZ
DEFAULT_CYCLE_S = 0.05  # one control cycle of the task tree


def physics_steps_per_cycle(cycle_s: float) -> int:
    """Physics steps of at most 1/240 s that make up one control cycle exactly."""
    if not cycle_s > 0:
        raise ValueError(f"a control cycle must be longer than 0 s, not {cycle_s}")
    return max(1, math.ceil(round(cycle_s * PHYSICS_HZ, 6)))


def physics_dt(cycle_s: float) -> float:
    """The physics step for a control cycle: 1/240 s when the cycle is a whole number of those."""
    steps = physics_steps_per_cycle(cycle_s)
    return DT if abs(steps * DT - cycle_s) < 1e-12 else cycle_s / steps

RIGHT_ARM_JOINTS = (
    "r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint", "r_elbow_flex_joint",
    "r_forearm_roll_joint", "r_wrist_flex_joint", "r_wrist_roll_joint",
)
RIGHT_FINGER_JOINTS = (
    "r_gripper_l_finger_joint", "r_gripper_r_finger_joint", "r_gripper_l_finger_tip_joint", "r_gripper_r_finger_tip_joint",
)
TOOL_LINK = "r_gripper_tool_frame"
SHOULDER_LINK = "r_shoulder_pan_link"
#: tucked left arm, out of the head camera's view of the table
LEFT_ARM_TUCK = {
    "l_shoulder_pan_joint": 0.06, "l_shoulder_lift_joint": 1.25, "l_upper_arm_roll_joint": 1.79,
    "l_elbow_flex_joint": -1.68, "l_forearm_roll_joint": -1.73, "l_wrist_flex_joint": -0.10, "l_wrist_roll_joint": -0.09,
}
#: the shoulder lift needs 33-45 Nm against gravity (the real PR2 has a counterbalance spring);
#: the torso carries the whole upper body
ARM_FORCE = {"r_shoulder_lift_joint": 150.0, "l_shoulder_lift_joint": 150.0, "torso_lift_joint": 10000.0}
DEFAULT_FORCE = 100.0
UNCAPPED_VELOCITY = 10.0  # rad/s (m/s for the torso): far above what any motion asks
FINGER_FORCE = 20.0


#: finger geometry of the PR2 gripper (URDF): knuckle offset, finger length, tip pad offset
_KNUCKLE_Y, _FINGER_LENGTH, _PAD_OFFSET = 0.01, 0.09137, 0.00495
_FINGER_ANGLE0 = math.asin((0.015 - _KNUCKLE_Y) / _FINGER_LENGTH)
MAX_OPENING = 0.09
GRASP_SQUEEZE = 0.002  # close to the part's width minus this, per the notes
GRASP_FORCE = 200.0


def finger_angle(gap: float) -> float:
    """Finger joint angle that leaves ``gap`` metres between the pads (0 = closed)."""
    gap = min(max(gap, 0.0), MAX_OPENING)
    return max(0.0, math.asin((gap / 2 + 0.015 - _KNUCKLE_Y) / _FINGER_LENGTH) - _FINGER_ANGLE0)


class Gripper:
    """The right gripper: fingers plus the fixed constraint that makes a grasp hold.

    Finger friction alone ejects parts unless the squeeze is exact, so a grasp
    is the fingers closing to the part's width minus 2 mm *and* a fixed
    constraint, created only when both fingertips really touch the part.
    """

    FINGER_TIPS = ("r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link")

    def __init__(self, world: "World") -> None:
        self.world = world
        self.held: str | None = None
        self._constraint: int | None = None
        self.closed = False

    def set_gap(self, gap: float) -> None:
        angle = finger_angle(gap)
        self.world.set_joint_targets({name: angle for name in RIGHT_FINGER_JOINTS})

    def open(self, gap: float = MAX_OPENING) -> None:
        self.release()
        self.set_gap(gap)
        self.closed = False

    def close_on(self, part: str) -> None:
        """Close the fingers to ``part``'s width minus the squeeze (whether or not it is there)."""
        self.set_gap(self.world.scene.parts[part].size[1] - GRASP_SQUEEZE)
        self.closed = True

    def touching(self, part: str) -> bool:
        w = self.world
        return all(pb.getContactPoints(w.robot, w.parts[part], w.link_index(tip), -1, physicsClientId=w.client)
                   for tip in self.FINGER_TIPS)

    def in_contact(self, part: str) -> bool:
        """Does any gripper link (palm, fingers, tips) touch ``part``?  The robot's sense of touch."""
        w = self.world
        return any(w.link_name(c[3]).startswith("r_gripper")
                   for c in pb.getContactPoints(w.robot, w.parts[part], physicsClientId=w.client))

    def attach(self, part: str) -> bool:
        """Make the grasp hold if both fingertips touch ``part``; returns whether it holds."""
        if self.held == part:
            return True
        if self.held is not None or not self.touching(part):
            return False
        w = self.world
        tool = w.link_index(TOOL_LINK)
        tool_pos, tool_orn = w.link_pose(TOOL_LINK)
        part_pos, part_orn = w.part_pose(part)
        inv_pos, inv_orn = pb.invertTransform(tool_pos.tolist(), tool_orn.tolist())
        rel_pos, rel_orn = pb.multiplyTransforms(inv_pos, inv_orn, part_pos.tolist(), part_orn.tolist())
        self._constraint = pb.createConstraint(w.robot, tool, w.parts[part], -1, pb.JOINT_FIXED, (0, 0, 0),
                                               parentFramePosition=rel_pos, childFramePosition=(0, 0, 0),
                                               parentFrameOrientation=rel_orn, physicsClientId=w.client)
        pb.changeConstraint(self._constraint, maxForce=GRASP_FORCE, physicsClientId=w.client)
        self.held = part
        return True

    def release(self) -> str | None:
        """Drop the constraint (the fingers stay where they are); returns the part let go."""
        part, self.held = self.held, None
        if self._constraint is not None:
            pb.removeConstraint(self._constraint, physicsClientId=self.world.client)
            self._constraint = None
        return part


def _frame_the_table(client: int) -> None:
    """PyBullet's window opens 5 m from the origin with three empty camera previews
    (the robot's cameras render offscreen); show the robot at the table instead."""
    for flag in (pb.COV_ENABLE_GUI, pb.COV_ENABLE_RGB_BUFFER_PREVIEW, pb.COV_ENABLE_DEPTH_BUFFER_PREVIEW,
                 pb.COV_ENABLE_SEGMENTATION_MARK_PREVIEW):
        pb.configureDebugVisualizer(flag, 0, physicsClientId=client)
    pb.resetDebugVisualizerCamera(cameraDistance=1.9, cameraYaw=150, cameraPitch=-32,
                                  cameraTargetPosition=(0.55, -0.1, 0.55), physicsClientId=client)


class World:
    """The PR2, the table and the parts; ground truth is for tests only."""

    def __init__(self, client: int, scene: Scene, seed: int = 0, cycle_s: float = DEFAULT_CYCLE_S) -> None:
        self.client = client
        self.scene = scene
        self.cycle_s = float(cycle_s)
        self.steps_per_cycle = physics_steps_per_cycle(cycle_s)
        self.dt = physics_dt(cycle_s)
        self.rng = np.random.default_rng(seed)
        self._steps = 0
        self._step_hooks: list = []
        self.robot = self._load_robot()
        self.table = self._load_table()
        self._joint_index = self._index_joints()
        self._link_index = {pb.getJointInfo(self.robot, j, physicsClientId=client)[12].decode(): j for j in range(self.num_joints)}
        self._link_names = {i: name for name, i in self._link_index.items()}
        self._link_parents = [pb.getJointInfo(self.robot, j, physicsClientId=client)[16] for j in range(self.num_joints)]
        self._targets: dict[int, float] = {}
        self._pose_robot()
        self.parts = {name: self._load_part(name) for name in scene.parts}
        self.gripper = Gripper(self)
        try:
            self.scene.check_reach(self.reachable)
        except BaseException:
            self.close()
            raise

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
        twin = getattr(self, "_arm_kinematics", None)
        if twin is not None:
            twin.close()
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _load_robot(self) -> int:
        return pb.loadURDF(str(prepared_urdf()), basePosition=(0, 0, 0), useFixedBase=True,
                           flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.client)

    def _load_table(self) -> int:
        s = self.scene
        return pb.loadURDF("table/table.urdf", basePosition=s.table_position,
                           baseOrientation=pb.getQuaternionFromEuler((0, 0, s.table_yaw)),
                           useFixedBase=True, physicsClientId=self.client)

    def _index_joints(self) -> dict[str, int]:
        self.num_joints = pb.getNumJoints(self.robot, physicsClientId=self.client)
        return {pb.getJointInfo(self.robot, j, physicsClientId=self.client)[1].decode(): j for j in range(self.num_joints)}

    def _pose_robot(self) -> None:
        """Torso up, head looking at the table, left arm tucked, right arm at neutral."""
        posture = {"torso_lift_joint": self.scene.torso_lift, "head_pan_joint": self.scene.head_pan,
                   "head_tilt_joint": self.scene.head_tilt, **LEFT_ARM_TUCK}
        for name, q in posture.items():
            self.reset_joint(name, q)
        from .ik import neutral_arm_configuration  # ik needs the posed torso
        for name, q in zip(RIGHT_ARM_JOINTS, neutral_arm_configuration(self)):
            self.reset_joint(name, q)
        for name in RIGHT_FINGER_JOINTS:
            self.reset_joint(name, 0.3)
        self._hold_all_joints()
        # the high-def camera box can hang the tiny renderer; make it invisible
        if "high_def_frame" in self._link_index:
            pb.changeVisualShape(self.robot, self._link_index["high_def_frame"], rgbaColor=(0, 0, 0, 0), physicsClientId=self.client)

    def _hold_all_joints(self) -> None:
        for j in range(self.num_joints):
            info = pb.getJointInfo(self.robot, j, physicsClientId=self.client)
            if info[2] in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                self._targets[j] = pb.getJointState(self.robot, j, physicsClientId=self.client)[0]
        self._apply_targets(self._targets)

    def _load_part(self, name: str) -> int:
        spec = self.scene.parts[name]
        half = [v / 2 for v in spec.size]
        collision = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=(*spec.rgb, 1.0), physicsClientId=self.client)
        body = pb.createMultiBody(spec.mass, collision, visual, basePosition=self.scene.start_xyz(name),
                                  baseOrientation=pb.getQuaternionFromEuler((0, 0, spec.start.yaw)), physicsClientId=self.client)
        pb.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.001, physicsClientId=self.client)
        return body

    # -- lookup -------------------------------------------------------

    def link_index(self, name: str) -> int:
        """Index of a robot link by name (the joint that carries it has the same index)."""
        try:
            return self._link_index[name]
        except KeyError:
            raise KeyError(f"the PR2 has no link {name!r}") from None

    def link_name(self, index: int) -> str:
        return self._link_names[index] if index >= 0 else "base"

    def joint_index(self, name: str) -> int:
        try:
            return self._joint_index[name]
        except KeyError:
            raise KeyError(f"the PR2 has no joint {name!r}") from None

    def joint_limits(self, name: str) -> tuple[float, float]:
        """(lower, upper); continuous joints report (-inf, inf)."""
        info = pb.getJointInfo(self.robot, self.joint_index(name), physicsClientId=self.client)
        low, high = info[8], info[9]
        return (-math.inf, math.inf) if low > high else (low, high)

    def joint_position(self, name: str) -> float:
        return pb.getJointState(self.robot, self.joint_index(name), physicsClientId=self.client)[0]

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and quaternion (x, y, z, w) of a robot link frame."""
        state = pb.getLinkState(self.robot, self.link_index(name), computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(state[4]), np.array(state[5])

    def link_frames(self) -> tuple[list[str], np.ndarray, np.ndarray, list[int]]:
        """Every robot link at once: names, world positions (N x 3), quaternions (N x 4, x y z w)
        and each link's parent (an index into the same lists, -1 for the base)."""
        indices = list(range(self.num_joints))
        states = pb.getLinkStates(self.robot, indices, computeForwardKinematics=True, physicsClientId=self.client)
        return ([self._link_names[j] for j in indices], np.array([s[4] for s in states]),
                np.array([s[5] for s in states]), list(self._link_parents))

    def tool_position(self) -> np.ndarray:
        return self.link_pose(TOOL_LINK)[0]

    def tool_yaw(self) -> float:
        """Yaw of the downward-pointing tool: the direction its fingers close across."""
        rotation = np.array(pb.getMatrixFromQuaternion(self.link_pose(TOOL_LINK)[1])).reshape(3, 3)
        finger_axis = rotation[:, 1]
        return math.atan2(-finger_axis[0], finger_axis[1])

    def part_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth position and quaternion of a part (for tests and the simulated human)."""
        position, orientation = pb.getBasePositionAndOrientation(self.parts[name], physicsClientId=self.client)
        return np.array(position), np.array(orientation)

    def part_yaw(self, name: str) -> float:
        return pb.getEulerFromQuaternion(self.part_pose(name)[1])[2]

    def reachable(self, xyz) -> bool:
        """Can the gripper reach ``xyz`` pointing down?  Measured: iff within the reach radius of the shoulder."""
        shoulder = self.link_pose(SHOULDER_LINK)[0]
        return float(np.linalg.norm(np.asarray(xyz, dtype=float) - shoulder)) <= self.scene.reach_radius

    # -- control ------------------------------------------------------

    def reset_joint(self, name: str, q: float) -> None:
        j = self.joint_index(name)
        pb.resetJointState(self.robot, j, q, 0.0, physicsClientId=self.client)
        if j in self._targets:
            self._targets[j] = q
            self._apply_targets({j: q})

    def set_joint_targets(self, targets: dict[str, float], max_velocity: float | None = None) -> None:
        """New position-control targets for some joints; the others keep theirs."""
        indexed = {self.joint_index(name): q for name, q in targets.items()}
        self._targets.update(indexed)
        self._apply_targets(indexed, max_velocity)

    def _apply_targets(self, targets: dict[int, float], max_velocity: float | None = None) -> None:
        for j, q in targets.items():
            name = pb.getJointInfo(self.robot, j, physicsClientId=self.client)[1].decode()
            force = FINGER_FORCE if "finger" in name else ARM_FORCE.get(name, DEFAULT_FORCE)
            # always given: PyBullet keeps a joint's last velocity cap until it is replaced
            pb.setJointMotorControl2(self.robot, j, pb.POSITION_CONTROL, targetPosition=q, force=force,
                                     maxVelocity=max_velocity or UNCAPPED_VELOCITY, physicsClientId=self.client)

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
