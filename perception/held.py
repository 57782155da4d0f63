"""Is the part held in the gripper?  Asked of the right forearm camera.

The forearm camera looks along the forearm at the gripper, so a held part
sits at the tool point, between the fingertips, left of the image centre
in the usual gripper-down posture.  The camera is on the forearm roll
link: rolling the forearm rolls the world in the image but not the
gripper, whose pixel only moves with the wrist flex.  So the caller gives
the tool point's pixel (projected from the robot's own kinematics); the
default is where it lies with the gripper pointing down.

Two tests, both needed for "held":

- coverage: the share of a window around the tool pixel, robot pixels
  left out, that has the part's colour (near 1 while held, near 0 once the
  part has gone);
- extent: a held part lies within its bounding sphere around the tool
  point, whose radius in pixels the caller knows (part size, tool depth).
  A part that merely lies on the line of sight, nearer the camera (slid
  towards the robot just before the grasp), covers the window too, but
  its blob reaches far outside that circle.

:class:`GraspWatch` follows the coverage over frames: once a part has
been seen held, a sudden fall of the coverage against its running level
means the part is leaving, well before it has gone from the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .histogram import HsvHistogramModel

#: tool-point pixel as a fraction of (width, height) with the gripper pointing down
DEFAULT_GRASP_PIXEL = (0.45, 0.5)
WINDOW_HALF_WIDTH = 0.07   # of the image width
HELD_THRESHOLD = 0.35      # coverage
INSIDE_SHARE = 0.9         # of the blob within the part's projected sphere (x EXTENT_SLACK)
EXTENT_SLACK = 1.25


@dataclass(frozen=True)
class HeldCheck:
    held: bool
    score: float                   # coverage: share of visible window pixels of the part's colour
    visible_pixels: int            # window pixels not hidden by the robot
    grasp_pixel: tuple[float, float]
    inside_share: float = 1.0      # share of the part's blob within its projected sphere (1 if not tested)

    def to_json(self) -> dict:
        return {"held": self.held, "score": round(self.score, 3), "visible_pixels": self.visible_pixels,
                "grasp_pixel": [round(c, 1) for c in self.grasp_pixel], "inside_share": round(self.inside_share, 3)}


def _window(width: int, height: int, u: int, v: int, half: int) -> tuple[int, int, int, int]:
    return max(0, u - half), max(0, v - half), min(width, u + half + 1), min(height, v + half + 1)


def held_in_gripper(forearm_rgb: np.ndarray, colour: str, model: HsvHistogramModel,
                    grasp_pixel: tuple[float, float] | None = None, robot_mask: np.ndarray | None = None,
                    part_radius_px: float | None = None, window_half_width: float = WINDOW_HALF_WIDTH,
                    threshold: float = HELD_THRESHOLD) -> HeldCheck:
    """Coverage of the window at the tool pixel by ``colour``, and (given a radius) the blob's extent."""
    height, width = forearm_rgb.shape[:2]
    if grasp_pixel is None:
        grasp_pixel = (DEFAULT_GRASP_PIXEL[0] * width, DEFAULT_GRASP_PIXEL[1] * height)
    grasp = (float(grasp_pixel[0]), float(grasp_pixel[1]))
    half = max(2, int(round(window_half_width * width)))
    x0, y0, x1, y1 = _window(width, height, int(round(grasp[0])), int(round(grasp[1])), half)
    if x0 >= x1 or y0 >= y1:
        return HeldCheck(False, 0.0, 0, grasp, 0.0)
    index = model.colours.index(colour) + 1
    robot_window = robot_mask[y0:y1, x0:x1] if robot_mask is not None else np.zeros((y1 - y0, x1 - x0), bool)
    if part_radius_px is None:  # only the window is needed
        mine = None
        window_mine = (model.classify(np.ascontiguousarray(forearm_rgb[y0:y1, x0:x1])) == index) & ~robot_window
    else:
        mine = model.classify(forearm_rgb) == index
        if robot_mask is not None:
            mine &= ~robot_mask
        window_mine = mine[y0:y1, x0:x1]
    visible = int(robot_window.size - robot_window.sum())
    score = float(window_mine.sum() / visible) if visible > 0 else 0.0
    inside = 1.0
    if mine is not None and score > 0:
        inside = _inside_share(mine, (x0, y0, x1, y1), grasp, part_radius_px * EXTENT_SLACK)
    held = score >= threshold and inside >= INSIDE_SHARE
    return HeldCheck(held, score, int(visible), grasp, inside)


def _inside_share(mine: np.ndarray, window, centre, radius: float) -> float:
    """Share of the colour's component under the window that lies within ``radius`` of ``centre``."""
    count, components = cv2.connectedComponents(mine.view(np.uint8), connectivity=8)
    if count <= 1:
        return 0.0
    x0, y0, x1, y1 = window
    under = np.bincount(components[y0:y1, x0:x1].ravel(), minlength=count)
    under[0] = 0
    rows, cols = np.nonzero(components == int(np.argmax(under)))
    within = (cols + 0.5 - centre[0]) ** 2 + (rows + 0.5 - centre[1]) ** 2 <= radius ** 2
    return float(within.mean())


class GraspWatch:
    """Follows the held checks of one grasp and says when the part is leaving.

    ``update`` returns "held", "not_held" (never seen held yet) or "lost"
    (was held; now the coverage is below the threshold, or has fallen
    under ``drop_ratio`` of its running level in one frame).  Clean carries
    change the coverage by under 7 % between frames; a part falling out
    loses 20 % within 50 ms.
    """

    HELD, NOT_HELD, LOST = "held", "not_held", "lost"

    def __init__(self, drop_ratio: float = 0.8, smoothing: float = 0.5) -> None:
        self.drop_ratio = drop_ratio
        self.smoothing = smoothing
        self.level: float | None = None

    @property
    def seen_held(self) -> bool:
        return self.level is not None

    def update(self, check: HeldCheck) -> str:
        if self.level is None:
            if check.held:
                self.level = check.score
                return self.HELD
            return self.NOT_HELD
        if not check.held or check.score < self.drop_ratio * self.level:
            return self.LOST
        self.level = self.smoothing * self.level + (1.0 - self.smoothing) * check.score
        return self.HELD
