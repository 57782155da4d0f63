"""Pinhole cameras: intrinsics, metric depth and back-projection.

Conventions are the ROS optical frame (z forward, x right, y down) and
pixel centres at ``u + 0.5``.  A camera's pose is a 4x4 matrix taking
points from its optical frame to the frame the caller wants answers in
(the robot's base frame for the head camera).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    focal: float          # pixels; square pixels, so fx == fy
    near: float = 0.05    # depth-buffer clip planes, metres
    far: float = 5.0

    @classmethod
    def from_fov(cls, width: int, height: int, horizontal_fov_deg: float, near: float = 0.05, far: float = 5.0) -> "Intrinsics":
        focal = width / 2.0 / math.tan(math.radians(horizontal_fov_deg) / 2.0)
        return cls(width, height, focal, near, far)

    @property
    def vertical_fov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.height / 2.0 / self.focal))

    @property
    def centre(self) -> tuple[float, float]:
        return self.width / 2.0, self.height / 2.0


def metric_depth(depth_buffer: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """OpenGL depth-buffer values (0..1) to distance along the optical axis, metres."""
    near, far = intrinsics.near, intrinsics.far
    return far * near / (far - (far - near) * depth_buffer.astype(np.float64))


def back_project(us: np.ndarray, vs: np.ndarray, z: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """Pixels (column u, row v) at optical depth z to Nx3 points in the optical frame."""
    cx, cy = intrinsics.centre
    x = (np.asarray(us, np.float64) + 0.5 - cx) / intrinsics.focal * z
    y = (np.asarray(vs, np.float64) + 0.5 - cy) / intrinsics.focal * z
    return np.column_stack([x, y, np.asarray(z, np.float64)])


def transform(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Apply a 4x4 pose to Nx3 points."""
    return points @ pose[:3, :3].T + pose[:3, 3]


def project(point: np.ndarray, pose: np.ndarray, intrinsics: Intrinsics) -> tuple[float, float, float] | None:
    """A point given in the pose's outer frame to pixel (u, v) and depth; None if behind the camera."""
    inverse = np.linalg.inv(pose)
    x, y, z = transform(np.asarray(point, np.float64).reshape(1, 3), inverse)[0]
    if z <= 1e-6:
        return None
    cx, cy = intrinsics.centre
    return float(x / z * intrinsics.focal + cx - 0.5), float(y / z * intrinsics.focal + cy - 0.5), float(z)


def pose_matrix(position, rotation: np.ndarray) -> np.ndarray:
    """4x4 from a position and a 3x3 rotation matrix."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = position
    return pose
