"""The PR2's fixed frames, for a body loaded with its fixed links merged.

PyBullet's ``URDF_MERGE_FIXED_LINKS`` folds every link hung on a fixed
joint into its parent (81 links become 30), which halves the cost of a
physics step: the dynamics of a rigid chain are the same, there are just
fewer bodies to carry through it.  But the frames the code names are
fixed links (the tool frame, the camera optical frames), and after the
merge PyBullet no longer knows them.  :func:`fixed_frames` reads them back
from the URDF: for each merged link, the link it was merged into (the
nearest ancestor on a moving joint, or the root) and its fixed pose in
that link's frame, the product of the fixed joints' origins on the way.
A merged frame's pose in the world is then its carrier's pose times that
offset, the same pose forward kinematics gave before the merge.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

from sim.bullet import pb

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]
IDENTITY: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


@dataclass(frozen=True)
class FixedFrame:
    """A link merged into ``carrier``, at ``offset`` (position, quaternion x y z w) in the carrier's link frame."""

    carrier: str
    offset: Pose


@lru_cache(maxsize=4)
def fixed_frames(urdf: str) -> dict[str, FixedFrame]:
    """Every link on a fixed joint, by name: the kept link that carries it and its pose there (read once per file;
    do not change the dict)."""
    robot = ET.parse(urdf).getroot()
    joints = {joint.find("child").get("link"): joint for joint in robot.iter("joint")}
    frames: dict[str, FixedFrame] = {}

    def resolve(link: str) -> FixedFrame | None:
        joint = joints.get(link)
        if joint is None or joint.get("type") != "fixed":
            return None                                  # the root, or a link on a moving joint: kept
        if link not in frames:
            parent = joint.find("parent").get("link")
            above = resolve(parent)
            carrier, to_parent = (above.carrier, above.offset) if above else (parent, IDENTITY)
            frames[link] = FixedFrame(carrier, pb.multiplyTransforms(*to_parent, *_origin(joint)))
        return frames[link]

    for link in joints:
        resolve(link)
    return frames


def _origin(joint: ET.Element) -> Pose:
    origin = joint.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    return tuple(xyz), pb.getQuaternionFromEuler(rpy)      # URDF's rpy: fixed axes x, y, z, as PyBullet's Euler


def in_world(carrier_pose: Pose, frame: FixedFrame) -> Pose:
    """The merged frame's world pose, from its carrier's world pose."""
    return pb.multiplyTransforms(*carrier_pose, *frame.offset)
