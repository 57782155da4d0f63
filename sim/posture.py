"""The PR2 with its posture made rigid: only the right arm and gripper keep their joints.

In a run nothing moves the torso, the head, the tucked left arm or the
laser tilt after the robot takes its posture: position motors hold each of
them where the scene put it, at every physics step.  Simulating those 17
held joints is most of the cost of a step once the fixed links are merged
(0.57 ms against 0.16 ms a step measured, the arm alone).  So the robot
loads a copy of the prepared URDF in which each of them is a fixed joint
at its posture value (:func:`posed_urdf`), which PyBullet then merges like
any other fixed link; what the cameras see and the arm does are the same,
the held joints are just exact instead of held by a motor.  The posture's
joints keep answering their positions (:class:`~sim.robot.Robot`), and the
robot's kinematic twin keeps every joint.  :data:`RIGID_POSTURE` False
loads every joint movable, as before (the run benchmark's peer, and a test
that turns the head).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from sim.bullet import pb

from .pr2 import prepared_urdf

#: make the posture's joints fixed (False: every joint movable and held by a motor, as before)
RIGID_POSTURE = True
#: the joints a run moves: the right arm and its gripper
MOVING_PREFIX = "r_"
FORMAT = "1"  # bump when the posed copy below changes


def moves(joint: str) -> bool:
    return joint.startswith(MOVING_PREFIX)


def posed_urdf(posture: dict[str, float]) -> tuple[Path, dict[str, float]]:
    """The prepared URDF with every joint that does not move fixed at its ``posture`` value (0 if not given),
    written once beside the prepared copy; and the value each such joint was fixed at."""
    base = prepared_urdf()
    tree = ET.parse(base)
    rigid = _fix_posture(tree.getroot(), posture)
    key = hashlib.sha1(f"{FORMAT}:{base}:{sorted(rigid.items())}".encode()).hexdigest()[:12]
    path = base.with_name(f"pr2-posed-{key}.urdf")
    if not path.exists():
        handle, temporary = tempfile.mkstemp(prefix=".posed-", suffix=".urdf", dir=base.parent)
        os.close(handle)
        tree.write(temporary, encoding="utf-8", xml_declaration=True)
        os.replace(temporary, path)            # atomic: a process loading it never sees half a file
    return path, rigid


def _fix_posture(robot: ET.Element, posture: dict[str, float]) -> dict[str, float]:
    rigid = {}
    for joint in robot.iter("joint"):
        name, kind = joint.get("name"), joint.get("type")
        if kind in ("fixed", "floating", "planar") or moves(name):
            continue
        q = float(posture.get(name, 0.0))
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        axis_element = joint.find("axis")
        axis = [float(v) for v in (axis_element.get("xyz") if axis_element is not None else "1 0 0").split()]
        if kind == "prismatic":
            motion = ([a * q for a in axis], (0.0, 0.0, 0.0, 1.0))
        else:                                   # revolute or continuous
            motion = ((0.0, 0.0, 0.0), pb.getQuaternionFromAxisAngle(axis, q))
        position, orientation = pb.multiplyTransforms(xyz, pb.getQuaternionFromEuler(rpy), *motion)
        origin.set("xyz", " ".join(repr(float(v)) for v in position))
        origin.set("rpy", " ".join(repr(float(v)) for v in pb.getEulerFromQuaternion(orientation)))
        joint.set("type", "fixed")
        for extra in ("limit", "mimic", "dynamics", "safety_controller", "calibration", "axis"):
            for element in joint.findall(extra):
                joint.remove(element)
        rigid[name] = q
    return rigid
