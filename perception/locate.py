"""A colour blob plus the depth buffer to a part's 3D position.

Why not back-project the blob's centroid: the camera sees a part's top
and one or two of its sides, so the centroid pixel lies 1-2 cm off the
part's centre.  Instead every blob pixel is back-projected; the highest
points are the top face, whose range-weighted mean gives x and y (a pixel
far away covers more table than a near one).  The support under the part
is measured from the pixels in a ring around the blob, and the centre
height is halfway between the two.

The robot's own arm often hides part of a part (it reaches over it).  A
blob that borders robot pixels is *occluded*; given the part's known
footprint (length, width), the visible top face is completed along its
principal axes away from the hidden end, instead of reporting the centre
of the visible half.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .blobs import Blob
from .geometry import Intrinsics, back_project, transform

TOP_FACE_BAND = 0.008    # metres around the top height still counted as top face
RING_PIXELS = 6          # width of the ring around a blob sampled for the support
OCCLUSION_SHARE = 0.04   # share of the blob's outline touching the robot that makes it occluded
COMPLETION_SLACK = 0.008 # metres a visible extent may fall short before it is completed
END_SHARE = 0.15         # share of the visible length that counts as one end


@dataclass(frozen=True)
class PartSighting:
    colour: str
    centre: tuple[float, float, float]     # estimated centre of the part, caller's frame
    top: tuple[float, float, float]        # centre of the visible top face
    support_z: float                       # height of the surface under it
    pixels: int
    occluded: bool = False                 # the robot hides some of it
    completed: bool = False                # the centre was completed from the known footprint

    def to_json(self) -> dict:
        return {"colour": self.colour, "centre": [round(c, 4) for c in self.centre],
                "top": [round(c, 4) for c in self.top], "support_z": round(self.support_z, 4),
                "pixels": self.pixels, "occluded": self.occluded, "completed": self.completed}


def blob_points(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
                exclude: np.ndarray | None = None):
    """The blob's pixels (less any ``exclude`` marks) as Nx3 points, with their rows, columns and ranges.

    Closing the mask can bridge a thin robot link that crosses the part;
    those pixels carry the robot's depth, so the caller excludes them.
    """
    vs, us = blob.pixels()
    if exclude is not None:
        keep = ~exclude[vs, us]
        if keep.any():
            vs, us = vs[keep], us[keep]
    z = depth_m[vs, us]
    return transform(back_project(us, vs, z, intrinsics), pose), vs, us, z


def _window(blob: Blob, shape, margin: int) -> tuple[int, int, int, int]:
    x, y, w, h = blob.bbox
    return max(0, x - margin), max(0, y - margin), min(shape[1], x + w + margin), min(shape[0], y + h + margin)


def _blob_in_window(blob: Blob, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    x, y, w, h = blob.bbox
    inside = np.zeros((y1 - y0, x1 - x0), bool)
    inside[y - y0:y - y0 + h, x - x0:x - x0 + w] = blob.mask
    return inside


def _support_height(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
                    other_pixels: np.ndarray | None) -> float | None:
    """Median height of the pixels just around the blob that belong to nothing else."""
    x0, y0, x1, y1 = _window(blob, depth_m.shape, RING_PIXELS)
    ring = ~_blob_in_window(blob, x0, y0, x1, y1)
    if other_pixels is not None:
        ring &= ~other_pixels[y0:y1, x0:x1]
    rows, cols = np.nonzero(ring)
    if rows.size < 8:
        return None
    rows, cols = rows + y0, cols + x0
    points = transform(back_project(cols, rows, depth_m[rows, cols], intrinsics), pose)
    return float(np.median(points[:, 2]))


def robot_neighbourhood(blob: Blob, robot_mask: np.ndarray) -> tuple[np.ndarray, float, tuple[int, int]]:
    """Robot pixels grown by 2 px around the blob, and the share of the blob's outline they touch."""
    x0, y0, x1, y1 = _window(blob, robot_mask.shape, 3)
    inside = _blob_in_window(blob, x0, y0, x1, y1).astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    outline = cv2.dilate(inside, kernel) & ~inside.astype(bool)
    near_robot = cv2.dilate(robot_mask[y0:y1, x0:x1].astype(np.uint8), kernel, iterations=2).astype(bool)
    n_outline = int(outline.sum())
    share = float((outline & near_robot).sum() / n_outline) if n_outline else 0.0
    return near_robot, share, (x0, y0)


def _complete(top_xy: np.ndarray, weights: np.ndarray, near_robot_end: np.ndarray,
              footprint: tuple[float, float]) -> tuple[np.ndarray | None, bool]:
    """Centre of a footprint whose visible part is ``top_xy``, extended away from the robot.

    Returns (centre or None if it cannot be completed, whether any extent was short).
    """
    mean = np.average(top_xy, axis=0, weights=weights)
    centred = top_xy - mean
    covariance = (centred * weights[:, None]).T @ centred / weights.sum()
    _, vectors = np.linalg.eigh(covariance)
    centre = mean.copy()
    completed = short = False
    for axis, full in zip((vectors[:, 1], vectors[:, 0]), footprint):
        s = centred @ axis
        low, high = float(s.min()), float(s.max())
        visible = high - low
        if visible >= full - COMPLETION_SLACK:
            continue
        short = True
        end = END_SHARE * max(visible, 1e-3)
        hidden_low = near_robot_end[s <= low + end].mean() if np.any(s <= low + end) else 0.0
        hidden_high = near_robot_end[s >= high - end].mean() if np.any(s >= high - end) else 0.0
        if hidden_low == hidden_high:
            continue  # cannot tell which end is hidden
        middle = (high - full / 2) if hidden_low > hidden_high else (low + full / 2)
        centre += axis * middle
        completed = True
    return (centre if completed else None), short


def locate(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
           other_pixels: np.ndarray | None = None, robot_mask: np.ndarray | None = None,
           footprint: tuple[float, float] | None = None) -> PartSighting:
    """Where the part of ``blob`` is, in the frame ``pose`` maps the camera into.

    ``other_pixels`` marks pixels that are not the surface under the part
    (the robot, other parts); ``robot_mask`` the robot's own pixels, which
    may hide the part; ``footprint`` the part's (length, width) for
    completing an occluded sighting.
    """
    points, vs, us, ranges = blob_points(blob, depth_m, intrinsics, pose, exclude=other_pixels)
    z_top = float(np.percentile(points[:, 2], 90))
    on_top = np.abs(points[:, 2] - z_top) <= TOP_FACE_BAND
    weights = ranges[on_top] ** 2
    top = np.average(points[on_top], axis=0, weights=weights)
    support = _support_height(blob, depth_m, intrinsics, pose, other_pixels)
    if support is None or support >= top[2]:
        support = float(points[:, 2].min())
    centre_xy = top[:2]
    occluded = completed = False
    if robot_mask is not None:
        near_robot, share, (x0, y0) = robot_neighbourhood(blob, robot_mask)
        occluded = share >= OCCLUSION_SHARE
        if occluded and footprint is not None:
            near_end = near_robot[vs[on_top] - y0, us[on_top] - x0].astype(float)
            guess, short = _complete(points[on_top][:, :2], weights, near_end, footprint)
            occluded = short  # touching the robot but showing its whole top face is not occluded
            if guess is not None:
                centre_xy, completed = guess, True
    centre = (float(centre_xy[0]), float(centre_xy[1]), (float(top[2]) + support) / 2.0)
    return PartSighting(blob.colour, centre, (float(top[0]), float(top[1]), float(top[2])), support, blob.area,
                        occluded, completed)

