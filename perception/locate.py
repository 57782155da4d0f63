"""A colour blob plus the depth buffer to a part's 3D position.

Why not back-project the blob's centroid: the camera sees a part's top
and one or two of its sides, so the centroid pixel lies 1-2 cm off the
part's centre.  Instead every blob pixel is back-projected; the highest
points are the top face, whose mean gives x and y within millimetres.
The support under the part is measured from the pixels in a ring around
the blob, and the centre height is halfway between the two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blobs import Blob
from .geometry import Intrinsics, back_project, transform

TOP_FACE_BAND = 0.008   # metres below the highest points still counted as top face
RING_PIXELS = 6         # width of the ring around a blob sampled for the support


@dataclass(frozen=True)
class PartSighting:
    colour: str
    centre: tuple[float, float, float]     # estimated centre of the part, caller's frame
    top: tuple[float, float, float]        # centre of the visible top face
    support_z: float                       # height of the surface under it
    pixels: int

    def to_json(self) -> dict:
        return {"colour": self.colour, "centre": [round(c, 4) for c in self.centre],
                "top": [round(c, 4) for c in self.top], "support_z": round(self.support_z, 4), "pixels": self.pixels}


def blob_points(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
                exclude: np.ndarray | None = None, with_range: bool = False):
    """The blob's pixels (less any ``exclude`` marks) as Nx3 points in the pose's outer frame.

    Closing the mask can bridge a thin robot link that crosses the part;
    those pixels carry the robot's depth, so the caller excludes them.
    """
    vs, us = blob.pixels()
    if exclude is not None:
        keep = ~exclude[vs, us]
        if keep.any():
            vs, us = vs[keep], us[keep]
    z = depth_m[vs, us]
    points = transform(back_project(us, vs, z, intrinsics), pose)
    return (points, z) if with_range else points


def _support_height(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
                    other_pixels: np.ndarray | None) -> float | None:
    """Median height of the pixels just around the blob that belong to nothing else."""
    x, y, w, h = blob.bbox
    height, width = depth_m.shape
    x0, y0 = max(0, x - RING_PIXELS), max(0, y - RING_PIXELS)
    x1, y1 = min(width, x + w + RING_PIXELS), min(height, y + h + RING_PIXELS)
    ring = np.ones((y1 - y0, x1 - x0), bool)
    ring[y - y0:y - y0 + h, x - x0:x - x0 + w] &= ~blob.mask
    if other_pixels is not None:
        ring &= ~other_pixels[y0:y1, x0:x1]
    rows, cols = np.nonzero(ring)
    if rows.size < 8:
        return None
    rows, cols = rows + y0, cols + x0
    points = transform(back_project(cols, rows, depth_m[rows, cols], intrinsics), pose)
    return float(np.median(points[:, 2]))


def locate(blob: Blob, depth_m: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray,
           other_pixels: np.ndarray | None = None) -> PartSighting:
    """Where the part of ``blob`` is, in the frame ``pose`` maps the camera into.

    ``other_pixels`` marks pixels that are not the surface under the part
    (the robot, other parts) so the support estimate skips them.
    """
    points, ranges = blob_points(blob, depth_m, intrinsics, pose, exclude=other_pixels, with_range=True)
    z_top = float(np.percentile(points[:, 2], 90))
    on_top = np.abs(points[:, 2] - z_top) <= TOP_FACE_BAND
    # a pixel covers more of the surface the farther it looks: weight by range squared
    top = np.average(points[on_top], axis=0, weights=ranges[on_top] ** 2)
    support = _support_height(blob, depth_m, intrinsics, pose, other_pixels)
    if support is None or support >= top[2]:
        support = float(points[:, 2].min())
    centre = (float(top[0]), float(top[1]), (float(top[2]) + support) / 2.0)
    return PartSighting(blob.colour, centre, (float(top[0]), float(top[1]), float(top[2])), support, blob.area)
