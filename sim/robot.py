"""One PR2 standing in a world: its body, joints, gripper and kinematics.

A :class:`~sim.world.World` holds one robot or more; the scene says where
each stands (its base pose on the floor).  A robot is what its behaviours,
fault monitors, cameras and the simulated human act through: besides its
own body it shows them the world it stands in (:data:`WORLD_VIEW`), so
code written for one robot works unchanged for each of several.  Its
kinematic twin (:class:`~sim.ik.ArmKinematics`) is its own, built with it
and closed with it.

Points are in the world frame unless a name says otherwise; what the robot
perceives is in its base frame (:meth:`Robot.to_world` converts).  The
neutral tool pose is declared in the base frame, so every robot waits the
same way wherever it stands.
"""

from __future__ import annotations

import math

from contextlib import nullcontext

import numpy as np
from sim.bullet import c_output_silenced, pb

from . import posture, pr2
from .frames import fixed_frames, in_world
from .ik import NEUTRAL_TOOL_POSITION, ArmKinematics
from .pr2 import (
    ARM_FORCE, DEFAULT_FORCE, FINGER_FORCE, GRASP_FORCE, GRASP_SQUEEZE, LEFT_ARM_TUCK, MAX_OPENING,
    RIGHT_ARM_JOINTS, RIGHT_FINGER_JOINTS, SHOULDER_LINK, TOOL_LINK, UNCAPPED_VELOCITY, finger_angle, prepared_urdf,
)

#: what a robot's behaviours, monitors and cameras read of the world it stands in
WORLD_VIEW = frozenset({
    "client", "scene", "parts", "part_pose", "part_yaw", "now", "steps", "dt", "cycle_s", "steps_per_cycle",
    "cycle", "step", "advance_to", "add_step_hook", "remove_step_hook", "rng", "robots",
})


class Gripper:
    """The right gripper: fingers plus the fixed constraint that makes a grasp hold.

    Finger friction alone ejects parts unless the squeeze is exact, so a grasp
    is the fingers closing to the part's width minus 2 mm *and* a fixed
    constraint, created only when both fingertips really touch the part.
    """

    FINGER_TIPS = ("r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link")

    def __init__(self, robot: "Robot") -> None:
        self.world = robot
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
        return any(frame.startswith("r_gripper")
                   for c in pb.getContactPoints(w.robot, w.parts[part], physicsClientId=w.client) for frame in w.frames_on(c[3]))

    def attach(self, part: str) -> bool:
        """Make the grasp hold if both fingertips touch ``part``; returns whether it holds."""
        if self.held == part:
            return True
        if self.held is not None or not self.touching(part):
            return False
        w = self.world
        tool = w.link_index(TOOL_LINK)  # or the link it was merged into
        # a constraint's frame is in its link's centre-of-mass frame (the tool frame's own, unmerged)
        tool_pos, tool_orn = pb.getLinkState(w.robot, tool, computeForwardKinematics=True, physicsClientId=w.client)[:2]
        part_pos, part_orn = w.part_pose(part)
        inv_pos, inv_orn = pb.invertTransform(tool_pos, tool_orn)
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


def posture_of(scene) -> dict[str, float]:
    """The joints a robot holds still all run: torso up, head looking at the table, left arm tucked."""
    return {"torso_lift_joint": scene.torso_lift, "head_pan_joint": scene.head_pan,
            "head_tilt_joint": scene.head_tilt, **LEFT_ARM_TUCK}


class Robot:
    """A PR2 at ``base`` (x, y, yaw on the floor) in ``world``; ``robot`` is its PyBullet body."""

    def __init__(self, world, name: str, base) -> None:
        self.world = world
        self.name = name
        self.base = base
        client = world.client
        #: the joints made rigid at their posture (sim.posture), each answering the value it was fixed at
        self._rigid: dict[str, float] = {}
        urdf, merged = str(prepared_urdf()), pr2.MERGE_FIXED_LINKS
        if posture.RIGID_POSTURE:
            path, self._rigid = posture.posed_urdf(posture_of(world.scene))
            urdf = str(path)
        with c_output_silenced() if merged else nullcontext():        # the merge prints every link it merges
            self.robot = pb.loadURDF(urdf, basePosition=(base.x, base.y, 0.0),
                                     baseOrientation=pb.getQuaternionFromEuler((0, 0, base.yaw)), useFixedBase=True,
                                     flags=pb.URDF_USE_INERTIA_FROM_FILE | (pb.URDF_MERGE_FIXED_LINKS if merged else 0),
                                     physicsClientId=client)
        self.num_joints = pb.getNumJoints(self.robot, physicsClientId=client)
        infos = [pb.getJointInfo(self.robot, j, physicsClientId=client) for j in range(self.num_joints)]
        self._joint_index = {info[1].decode(): j for j, info in enumerate(infos)}
        self._link_index = {info[12].decode(): j for j, info in enumerate(infos)}
        self._link_names = {i: name for name, i in self._link_index.items()}
        #: the fixed frames merged into a link of this body (none when nothing was merged)
        self._merged = {name: frame for name, frame in fixed_frames(urdf).items() if name not in self._link_index} if merged else {}
        self._frames_on = {j: {name} for name, j in self._link_index.items()}
        for name, frame in self._merged.items():
            self._frames_on.setdefault(self._link_index.get(frame.carrier, -1), set()).add(name)
        self._link_parents = [info[16] for info in infos]
        self._targets: dict[int, float] = {}
        self.gripper = Gripper(self)
        self.kinematics: ArmKinematics | None = None
        self.at_origin = base.x == 0 and base.y == 0 and base.yaw == 0
        self.neutral_tool_position = np.asarray(self.to_world(NEUTRAL_TOOL_POSITION), dtype=float)

    def __getattr__(self, name: str):
        if name in WORLD_VIEW:
            return getattr(self.world, name)
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r}")

    def take_posture(self, scene) -> None:
        """Torso up, head looking at the table, left arm tucked, right arm at neutral."""
        for name, q in posture_of(scene).items():
            self.reset_joint(name, q)
        self.kinematics = ArmKinematics(self)  # mirrors the posed torso
        for name, q in zip(RIGHT_ARM_JOINTS, self.kinematics.neutral_configuration()):
            self.reset_joint(name, q)
        for name in RIGHT_FINGER_JOINTS:
            self.reset_joint(name, 0.3)
        self._hold_all_joints()
        # the high-def camera box can hang the tiny renderer; make it invisible
        if "high_def_frame" in self._link_index:
            pb.changeVisualShape(self.robot, self._link_index["high_def_frame"], rgbaColor=(0, 0, 0, 0),
                                 physicsClientId=self.client)

    def close(self) -> None:
        if self.kinematics is not None:
            self.kinematics.close()

    def _hold_all_joints(self) -> None:
        for j in range(self.num_joints):
            info = pb.getJointInfo(self.robot, j, physicsClientId=self.client)
            if info[2] in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                self._targets[j] = pb.getJointState(self.robot, j, physicsClientId=self.client)[0]
        self._apply_targets(self._targets)

    # -- frames ---------------------------------------------------------

    def to_world(self, point):
        """A point of the robot's base frame in the world frame (what it perceives, where it moves)."""
        if point is None or self.at_origin:
            return point
        c, s = math.cos(self.base.yaw), math.sin(self.base.yaw)
        x, y, z = (float(v) for v in point)
        return np.array([self.base.x + c * x - s * y, self.base.y + s * x + c * y, z])

    def yaw_to_world(self, yaw: float) -> float:
        return yaw if self.at_origin else yaw + self.base.yaw

    # -- lookup -------------------------------------------------------

    def link_index(self, name: str) -> int:
        """Index of the body link that is frame ``name``, or that carries it when the fixed links were merged
        (the joint that carries a link has the same index; -1 is the base)."""
        if name in self._merged:
            return self._link_index.get(self._merged[name].carrier, -1)
        try:
            return self._link_index[name]
        except KeyError:
            raise KeyError(f"the PR2 has no link {name!r}") from None

    def link_name(self, index: int) -> str:
        return self._link_names[index] if index >= 0 else "base"

    def frames_on(self, index: int) -> set[str]:
        """The URDF links that body link ``index`` is: itself and the fixed links merged into it."""
        return self._frames_on.get(index, {self.link_name(index)})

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
        if name in self._rigid:
            return self._rigid[name]
        return pb.getJointState(self.robot, self.joint_index(name), physicsClientId=self.client)[0]

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and quaternion (x, y, z, w) of a robot link frame (a merged one's from its carrier)."""
        index = self.link_index(name)
        if index < 0:
            pose = pb.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
        else:
            state = pb.getLinkState(self.robot, index, computeForwardKinematics=True, physicsClientId=self.client)
            pose = state[4], state[5]
        if name in self._merged:
            pose = in_world(pose, self._merged[name])
        return np.array(pose[0]), np.array(pose[1])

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

    def reachable(self, xyz) -> bool:
        """Can the gripper reach ``xyz`` pointing down?  Measured: iff within the reach radius of the shoulder."""
        shoulder = self.link_pose(SHOULDER_LINK)[0]
        return float(np.linalg.norm(np.asarray(xyz, dtype=float) - shoulder)) <= self.scene.reach_radius

    # -- control ------------------------------------------------------

    def reset_joint(self, name: str, q: float) -> None:
        if name in self._rigid:
            if abs(q - self._rigid[name]) > 1e-9:
                raise ValueError(f"{name} is fixed at {self._rigid[name]} in this world (sim.posture.RIGID_POSTURE); "
                                 "load the world with it False to move it")
            return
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
