"""The real PR2 model from ``example-robot-data``, made loadable by PyBullet.

The package's URDF cannot be loaded as shipped: its meshes are named by
``package://`` URLs, its frame links carry no inertia (PyBullet then gives
each 1 kg, about 4 kg of phantom mass on the hand), and several STLs have
all-zero normals that render pure black.  :func:`prepared_urdf` writes a
fixed copy (URDF and meshes) once into a cache directory and returns its
path; the package itself is never modified.

The PR2's own numbers (joint and link names, holding forces, finger
geometry) live here too, so a world, its robots and their kinematics all
read them from one place.

The copy also drops the collision shapes of the links that never touch
anything here (:data:`TOUCHING_LINKS` keeps them for the right arm and
gripper): the base, torso, head and the tucked left arm.  Their masses and
inertias stay, so the dynamics are the same, and collision detection, a
fifth of each physics step, has 21 shapes fewer to update and test.  It
drops the ``high_def_frame`` box too, which can hang the tiny renderer
(it used to be made transparent after loading, which gave the same pixels).

A robot loads the copy with its fixed links merged
(:data:`MERGE_FIXED_LINKS`; the frames they were are in :mod:`sim.frames`).
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import struct
import tempfile
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np

PACKAGE_PREFIX = "package://example-robot-data/"
CACHE_FORMAT = "6"  # bump when the preparation below changes
#: links that can touch the table or a part: the right arm from the upper arm down, and its gripper
TOUCHING_LINKS = ("r_upper_arm", "r_elbow", "r_forearm", "r_wrist", "r_gripper")
#: drop the other links' collision shapes (False: keep them all, as before; the run benchmark's peer)
DROP_UNTOUCHED_COLLISIONS = True
#: load the PR2 with every fixed link merged into its parent: half the cost of a physics step
#: (False: 81 links, as before; the run benchmark's peer)
MERGE_FIXED_LINKS = True
#: links whose visuals the copy drops: the high-def camera's box can hang ER_TINY_RENDERER
RENDERER_HAZARDS = ("high_def_frame",)
TINY_MASS = 0.001
TINY_INERTIA = 1e-7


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


class PR2ModelMissing(RuntimeError):
    """The example-robot-data package is not installed where expected."""


def package_share() -> Path:
    """``.../cmeel.prefix/share`` of the installed example-robot-data."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as err:
        raise PR2ModelMissing("example-robot-data is not installed; run ./scripts/install.sh") from err
    for file in dist.files or []:
        if str(file).endswith("pr2_description/urdf/pr2.urdf"):
            urdf = Path(dist.locate_file(file)).resolve()
            return urdf.parents[4]
    raise PR2ModelMissing("example-robot-data has no pr2_description/urdf/pr2.urdf")


def source_urdf() -> Path:
    return package_share() / "example-robot-data/robots/pr2_description/urdf/pr2.urdf"


def cache_root() -> Path:
    base = os.environ.get("HRC_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "hrc-recovery"


def prepared_urdf() -> Path:
    """Path of the fixed PR2 URDF, building the cached copy on first use."""
    source = source_urdf()
    drop = DROP_UNTOUCHED_COLLISIONS
    key = hashlib.sha1(f"{CACHE_FORMAT}:{drop}:{source}:{source.stat().st_mtime_ns}".encode()).hexdigest()[:12]
    root = cache_root()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only home: fall back to the temporary directory
        root = Path(tempfile.gettempdir()) / "hrc-recovery"
        root.mkdir(parents=True, exist_ok=True)
    target_dir = root / f"pr2-{key}"
    urdf = target_dir / "pr2.urdf"
    if urdf.exists():
        return urdf
    staging = Path(tempfile.mkdtemp(prefix="pr2-", dir=target_dir.parent))
    try:
        _build_copy(source, staging, drop)
        try:
            staging.rename(target_dir)
        except OSError:  # another process built it first
            shutil.rmtree(staging, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return urdf


def _build_copy(source: Path, out_dir: Path, drop_untouched_collisions: bool = True) -> None:
    share = package_share()
    tree = ET.parse(source)
    robot = tree.getroot()
    _drop_simulator_extras(robot)
    _add_tiny_inertials(robot)
    _drop_renderer_hazards(robot)
    if drop_untouched_collisions:
        _drop_untouched_collisions(robot)
    for mesh in robot.iter("mesh"):
        filename = mesh.get("filename", "")
        if filename.startswith(PACKAGE_PREFIX):
            original = share / "example-robot-data" / filename[len(PACKAGE_PREFIX):]
            copy = out_dir / "meshes" / original.relative_to(share / "example-robot-data/robots/pr2_description/meshes")
            if not copy.exists():
                copy.parent.mkdir(parents=True, exist_ok=True)
                write_stl_with_normals(original, copy)
            mesh.set("filename", str(copy.relative_to(out_dir)))  # relative: the staging dir is renamed
    tree.write(out_dir / "pr2.urdf", encoding="utf-8", xml_declaration=True)


def _drop_simulator_extras(robot: ET.Element) -> None:
    """Gazebo plugins and transmissions mean nothing to PyBullet."""
    for child in list(robot):
        if child.tag in ("gazebo", "transmission"):
            robot.remove(child)


def _drop_renderer_hazards(robot: ET.Element) -> None:
    for link in robot.iter("link"):
        if link.get("name") in RENDERER_HAZARDS:
            for visual in link.findall("visual"):
                link.remove(visual)


def _drop_untouched_collisions(robot: ET.Element) -> None:
    for link in robot.iter("link"):
        if not link.get("name", "").startswith(TOUCHING_LINKS):
            for collision in link.findall("collision"):
                link.remove(collision)


def _add_tiny_inertials(robot: ET.Element) -> None:
    for link in robot.iter("link"):
        _repair_inertia(link.find("inertial"))
        if link.find("inertial") is None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value=str(TINY_MASS))
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            t = str(TINY_INERTIA)
            ET.SubElement(inertial, "inertia", ixx=t, iyy=t, izz=t, ixy="0", ixz="0", iyz="0")


def _repair_inertia(inertial: ET.Element | None) -> None:
    """A few sensor links break the triangle inequality, which PyBullet rejects noisily."""
    inertia = inertial.find("inertia") if inertial is not None else None
    if inertia is None:
        return
    ixx, iyy, izz = (float(inertia.get(k, "0")) for k in ("ixx", "iyy", "izz"))
    if ixx + iyy < izz or ixx + izz < iyy or iyy + izz < ixx:
        m = max(ixx, iyy, izz)
        for k in ("ixx", "iyy", "izz"):
            inertia.set(k, str(m))


def write_stl_with_normals(source: Path, target: Path) -> None:
    """Copy a binary STL with every facet normal recomputed from its vertices."""
    data = source.read_bytes()
    count = struct.unpack_from("<I", data, 80)[0]
    if len(data) != 84 + 50 * count:  # ASCII or odd STL: copy as is
        shutil.copyfile(source, target)
        return
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
    facets = np.frombuffer(data, dtype=record, count=count, offset=84).copy()
    v = facets["vertices"].astype(np.float64)
    normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    facets["normal"] = np.where(length > 0, normals / np.where(length > 0, length, 1), 0).astype(np.float32)
    target.write_bytes(data[:84] + facets.tobytes())
