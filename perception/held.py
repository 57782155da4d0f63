"""Is the part held in the gripper?  Asked of the right forearm camera.

The forearm camera looks along the forearm at the gripper, so a held part
sits at the tool point, between the fingertips, left of the image centre
in the usual gripper-down posture.  The camera is on the forearm roll
link: rolling the forearm rolls the world in the image but not the
gripper, whose pixel only moves with the wrist flex.  So the caller gives
the tool point's pixel (projected from the robot's own kinematics); the
default is where it lies with the gripper pointing down.

The score is the share of the window around that pixel, robot pixels
left out, that has the part's colour: near 1 while held, near 0 once the
part has gone, whatever the rest of the image shows (the same part lying
on the table farther away appears elsewhere and smaller).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .histogram import HsvHistogramModel

#: tool-point pixel as a fraction of (width, height) with the gripper pointing down
DEFAULT_GRASP_PIXEL = (0.43, 0.52)
WINDOW_HALF_WIDTH = 0.07   # of the image width
HELD_THRESHOLD = 0.35


@dataclass(frozen=True)
class HeldCheck:
    held: bool
    score: float                   # share of visible window pixels of the part's colour
    visible_pixels: int            # window pixels not hidden by the robot
    grasp_pixel: tuple[float, float]

    def to_json(self) -> dict:
        return {"held": self.held, "score": round(self.score, 3), "visible_pixels": self.visible_pixels,
                "grasp_pixel": [round(c, 1) for c in self.grasp_pixel]}


def held_in_gripper(forearm_rgb: np.ndarray, colour: str, model: HsvHistogramModel,
                    grasp_pixel: tuple[float, float] | None = None, robot_mask: np.ndarray | None = None,
                    window_half_width: float = WINDOW_HALF_WIDTH, threshold: float = HELD_THRESHOLD) -> HeldCheck:
    """Score how much of the window at the tool point shows ``colour``."""
    height, width = forearm_rgb.shape[:2]
    if grasp_pixel is None:
        grasp_pixel = (DEFAULT_GRASP_PIXEL[0] * width, DEFAULT_GRASP_PIXEL[1] * height)
    half = max(2, int(round(window_half_width * width)))
    u, v = int(round(grasp_pixel[0])), int(round(grasp_pixel[1]))
    x0, x1 = max(0, u - half), min(width, u + half + 1)
    y0, y1 = max(0, v - half), min(height, v + half + 1)
    if x0 >= x1 or y0 >= y1:
        return HeldCheck(False, 0.0, 0, (float(grasp_pixel[0]), float(grasp_pixel[1])))
    window = forearm_rgb[y0:y1, x0:x1]
    labels = model.classify(np.ascontiguousarray(window))
    visible = np.ones(labels.shape, bool) if robot_mask is None else ~robot_mask[y0:y1, x0:x1]
    n_visible = int(visible.sum())
    index = model.colours.index(colour) + 1
    score = float((labels[visible] == index).sum() / n_visible) if n_visible else 0.0
    return HeldCheck(score >= threshold and n_visible > 0, score, n_visible, (float(grasp_pixel[0]), float(grasp_pixel[1])))
