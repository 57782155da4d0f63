"""Inverse kinematics for the PR2's right arm, gripper pointing down.

PyBullet's solver moves torso, head and left arm too unless they are damped
hard, and it ignores joint limits.  So (per the measured recipe) the seven
right-arm joints get damping 0.01, every other joint 1e4, and each answer
is checked on a private kinematic copy of the robot: joint limits respected
and the tool frame within tolerance of the goal, else re-seeded with the
shoulder pan aimed at the target and the upper-arm roll at -1.57, 0 or -3.
The copy lives in its own PyBullet client so checking never disturbs the
physics of the real world; it stands where its robot stands, so goals are
world points.  Each :class:`~sim.robot.Robot` builds its own twin and owns it.
The twin keeps every link (it is never stepped, so merging its fixed links
would save nothing, and the tool frame stays a link IK can aim), so its
joints are matched to its robot's by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sim.bullet import pb

from .pr2 import RIGHT_ARM_JOINTS, TOOL_LINK, prepared_urdf

ARM_DAMPING = 0.01
OTHER_DAMPING = 1e4
POSITION_TOLERANCE = 0.002  # m
ANGLE_TOLERANCE = 0.05  # rad between the tool's pointing axis and straight down
UPPER_ARM_ROLL_SEEDS = (-1.57, 0.0, -3.0)
#: where the tool waits, pointing down, between jobs (robot base frame): right of the table, out of the head camera's view of the parts
NEUTRAL_TOOL_POSITION = (0.35, -0.65, 0.80)
LIMIT_MARGIN = 1e-3
RESTARTS = 8


def gripper_down(yaw: float = 0.0) -> tuple[float, float, float, float]:
    """Tool orientation pointing straight down, fingers closing across ``yaw``."""
    return pb.getQuaternionFromEuler((0.0, math.pi / 2, yaw))


@dataclass(frozen=True)
class IKSolution:
    joints: tuple[float, ...]  # the seven right-arm joints, in RIGHT_ARM_JOINTS order
    position_error: float
    angle_error: float


class ArmKinematics:
    """A kinematic twin of one robot's PR2 (same base pose, same posture) for solving and checking IK."""

    def __init__(self, robot) -> None:
        self.robot_of = robot
        self.client = pb.connect(pb.DIRECT)
        base = robot.base
        self.robot = pb.loadURDF(str(prepared_urdf()), basePosition=(base.x, base.y, 0.0),
                                 baseOrientation=pb.getQuaternionFromEuler((0, 0, base.yaw)), useFixedBase=True,
                                 flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.client)
        self.arm_names = RIGHT_ARM_JOINTS
        infos = [pb.getJointInfo(self.robot, j, physicsClientId=self.client)
                 for j in range(pb.getNumJoints(self.robot, physicsClientId=self.client))]
        joints = {info[1].decode(): j for j, info in enumerate(infos)}
        self.arm = [joints[n] for n in RIGHT_ARM_JOINTS]
        self.tool = next(j for j, info in enumerate(infos) if info[12].decode() == TOOL_LINK)
        self.movable = [j for j, info in enumerate(infos) if info[2] != pb.JOINT_FIXED]
        #: each movable joint of the twin, and its name on the robot (which may hold it rigid: sim.posture)
        self._mirrored = [(j, infos[j][1].decode()) for j in self.movable]
        self._torso = (joints["torso_lift_joint"], "torso_lift_joint")
        self.damping = [ARM_DAMPING if j in self.arm else OTHER_DAMPING for j in self.movable]
        self.limits = [robot.joint_limits(n) for n in RIGHT_ARM_JOINTS]
        self.neutral: tuple[float, ...] | None = None
        self.mirror_posture()

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

    def mirror_posture(self) -> None:
        """Copy every joint position from the world's robot (torso, head, left arm)."""
        for mine, name in self._mirrored:
            pb.resetJointState(self.robot, mine, self.robot_of.joint_position(name), physicsClientId=self.client)

    def _mirror_torso(self) -> None:
        """The torso moves the whole arm; keep the twin's where the world's is."""
        mine, name = self._torso
        pb.resetJointState(self.robot, mine, self.robot_of.joint_position(name), physicsClientId=self.client)

    def forward(self, joints) -> tuple[np.ndarray, np.ndarray]:
        for j, q in zip(self.arm, joints):
            pb.resetJointState(self.robot, j, q, physicsClientId=self.client)
        state = pb.getLinkState(self.robot, self.tool, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(state[4]), np.array(state[5])

    def solve(self, position, yaw: float = 0.0, seed=None) -> IKSolution | None:
        """Arm joints putting the tool at ``position`` pointing down, or None if no valid solution."""
        self._mirror_torso()
        position = np.asarray(position, dtype=float)
        orientation = gripper_down(yaw)
        seed = list(seed) if seed is not None else [self.robot_of.joint_position(n) for n in RIGHT_ARM_JOINTS]
        best = None
        for start in self._seeds(seed, position):
            candidate = self._solve_from(start, position, orientation, seed)
            if candidate is None:
                continue
            if candidate.position_error <= POSITION_TOLERANCE and candidate.angle_error <= ANGLE_TOLERANCE:
                return candidate
            if best is None or candidate.position_error < best.position_error:
                best = candidate
        return None

    def neutral_configuration(self) -> tuple[float, ...]:
        """Arm joints holding the tool at the neutral pose (in its robot's base frame); solved once."""
        if self.neutral is None:
            robot = self.robot_of
            seed = [-0.6, 0.3, -1.57, -1.6, 0.0, -1.0, 0.0]
            solution = self.solve(robot.to_world(NEUTRAL_TOOL_POSITION), robot.yaw_to_world(0.0), seed=seed)
            if solution is None:
                raise RuntimeError(f"no IK solution for the neutral tool position {NEUTRAL_TOOL_POSITION}")
            self.neutral = solution.joints
        return self.neutral

    def _seeds(self, seed, position):
        yield seed
        shoulder = np.array(pb.getLinkState(self.robot, self.arm[0], physicsClientId=self.client)[4])
        pan = math.atan2(position[1] - shoulder[1], position[0] - shoulder[0])
        if not self.robot_of.at_origin:  # the pan joint turns in the robot's base frame
            pan = math.remainder(pan - self.robot_of.base.yaw, 2 * math.pi)
        pan = min(max(pan, self.limits[0][0]), self.limits[0][1])
        for roll in UPPER_ARM_ROLL_SEEDS:
            yield [pan, 0.3, roll, -1.2, seed[4], -1.0, seed[6]]

    def _solve_from(self, start, position, orientation, reference) -> IKSolution | None:
        self.forward(start)
        joints = start
        for _ in range(RESTARTS):  # restarting from the clamped answer walks the solution inside the limits
            full = pb.calculateInverseKinematics(self.robot, self.tool, position.tolist(), orientation,
                                                 jointDamping=self.damping, maxNumIterations=100,
                                                 residualThreshold=1e-5, physicsClientId=self.client)
            by_joint = dict(zip(self.movable, full))
            joints = self._unwrap_continuous([by_joint[j] for j in self.arm], reference)
            if self._within_limits(joints):
                break
            joints = self._clamp(joints)
            self.forward(joints)
        if not self._within_limits(joints):
            return None
        reached, orn = self.forward(joints)
        down = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 0]  # tool x axis
        angle = math.acos(max(-1.0, min(1.0, -down[2])))
        return IKSolution(tuple(joints), float(np.linalg.norm(reached - position)), angle)

    def _unwrap_continuous(self, joints, reference):
        out = list(joints)
        for i, (low, high) in enumerate(self.limits):
            if math.isinf(low):  # continuous: take the turn nearest to where the joint is
                out[i] = reference[i] + math.remainder(out[i] - reference[i], 2 * math.pi)
        return out

    def _clamp(self, joints):
        return [min(max(q, low), high) for q, (low, high) in zip(joints, self.limits)]

    def _within_limits(self, joints) -> bool:
        return all(low - LIMIT_MARGIN <= q <= high + LIMIT_MARGIN for q, (low, high) in zip(joints, self.limits))
