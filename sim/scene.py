"""A scene file: the table, the robot's posture and the parts with their targets.

The scene is data so a scenario can move parts without touching code; it is
validated on load so that a typo becomes one line naming the file and the
field (:class:`SceneError`), not a robot reaching for a part in mid-air.
Reachability needs the loaded robot, so the world calls
:meth:`Scene.check_reach` once it knows where the shoulder is.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Callable, Literal


from pydantic import Field, field_validator, model_validator

from kit.errors import InputError
from kit.schema import Bounds, Name, Problem, Schema, load, number
from perception.colours import HSV_BANDS

DEFAULT_SCENE = Path(__file__).with_name("scenes") / "eket.yaml"

#: hue band (OpenCV scale, 0-180) and minimum saturation of each part's colour,
#: from perception's measured bands: a part's colour must fall inside its own band
COLOR_BANDS: dict[str, tuple[int, int, int]] = {part.split("_", 1)[0]: band[:3] for part, band in HSV_BANDS.items()}
KNOWN_PARTS = tuple(HSV_BANDS)
#: the one robot of a scene without a ``robots`` section, standing at the origin
DEFAULT_ROBOT = "A"
MAX_ROBOTS = 4
MAX_GRASP_WIDTH = 0.08  # the PR2 gripper opens to 0.09 m
PLACE_CLEARANCE = 0.01  # free space required between two place targets


class SceneError(InputError):
    """A scene file that cannot be used; the message names file and field."""


@dataclass(frozen=True)
class Pose2D:
    """A pose on the table top: x, y in the robot's base frame, yaw in radians."""

    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class PartSpec:
    name: str
    size: tuple[float, float, float]  # length (x), width across the fingers (y), height, in the part's frame
    rgb: tuple[float, float, float]
    mass: float
    start: Pose2D
    place: Pose2D

    @property
    def color_name(self) -> str:
        return self.name.split("_", 1)[0]


@dataclass(frozen=True)
class Scene:
    path: Path
    table_position: tuple[float, float, float]
    table_yaw: float
    table_top_z: float
    table_extent: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max of the top
    torso_lift: float
    head_pan: float
    head_tilt: float
    reach_radius: float
    parts: dict[str, PartSpec] = field(default_factory=dict)
    #: where each robot stands (its base on the floor, world frame), in the order they are built
    robots: dict[str, Pose2D] = field(default_factory=lambda: {DEFAULT_ROBOT: Pose2D(0.0, 0.0)})

    def part_z(self, name: str) -> float:
        """Height of a part's centre when it lies on the table."""
        return self.table_top_z + self.parts[name].size[2] / 2

    def start_xyz(self, name: str) -> tuple[float, float, float]:
        p = self.parts[name].start
        return (p.x, p.y, self.part_z(name))

    def place_xyz(self, name: str) -> tuple[float, float, float]:
        p = self.parts[name].place
        return (p.x, p.y, self.part_z(name))

    def check_reach(self, reachable: Callable[[tuple[float, float, float]], bool]) -> None:
        """Every place target must be reachable: the robot has to put parts there."""
        for name in self.parts:
            if not reachable(self.place_xyz(name)):
                raise SceneError(f"{self.path}: parts.{name}.place {list(self.place_xyz(name)[:2])} is beyond the arm's reach; move it closer to the robot")


# -- the schema -------------------------------------------------------------------

POSITION = Bounds(-5.0, 5.0)     # m from the robot
YAW_DEG = Bounds(-360.0, 360.0)
TOP_Z = Bounds(0.1, 2.0)
TABLE_SIZE = Bounds(0.1, 5.0)
TORSO_LIFT = Bounds(0.0, 0.31)
HEAD_PAN = Bounds(-3.0, 3.0)
HEAD_TILT = Bounds(-0.47, 1.39)
REACH_RADIUS = Bounds(0.1, 1.5)
PART_SIZE = Bounds(0.005, 0.5)
COLOUR = Bounds(0.0, 1.0)
MASS = Bounds(0.01, 2.0)
PART_YAW_DEG = Bounds(-180.0, 180.0)
PartName = Literal[KNOWN_PARTS]


def _triple(bounds: Bounds, what: str):
    return Annotated[list[number(bounds)], Field(min_length=3, max_length=3, description=what)]


class TableFile(Schema):
    position: list[number(POSITION)] = Field(min_length=3, max_length=3,
                                             description="x, y, z of the table's centre on the floor, m")
    yaw_deg: YAW_DEG.typed(default=90.0, description="the table's turn about z, degrees")
    size: list[number(TABLE_SIZE)] = Field([1.0, 1.5], min_length=2, max_length=2,
                                           description="length and width of the top, m")
    top_z: TOP_Z.typed(description="height of the table top, m")


class RobotFile(Schema):
    torso_lift: TORSO_LIFT.typed(default=0.30, description="the PR2's torso lift joint, m")
    head_pan: HEAD_PAN.typed(default=0.0, description="head pan joint, rad")
    head_tilt: HEAD_TILT.typed(default=0.75, description="head tilt joint, rad (down is positive)")
    reach_radius: REACH_RADIUS.typed(
        default=0.88, description="how far from r_shoulder_pan_link the arm reaches, m; farther is `unreachable`")


class PoseFile(Schema):
    x: POSITION.typed(description="m forward of the robot")
    y: POSITION.typed(description="m to the robot's left")
    yaw_deg: PART_YAW_DEG.typed(default=0.0, description="the part's turn about z, degrees")


class BaseFile(Schema):
    x: POSITION.typed(description="m forward of the first robot's base")
    y: POSITION.typed(description="m to the first robot's left")
    yaw_deg: YAW_DEG.typed(default=0.0, description="which way the robot faces, degrees (0: as the first)")


class PartFile(Schema):
    size: _triple(PART_SIZE, f"length, width across the fingers (at most {MAX_GRASP_WIDTH} m), height, m")
    color: _triple(COLOUR, "red, green, blue in 0..1; must fall in the part's own colour band (perception)")
    mass: MASS.typed(default=0.1, description="kg")
    start: PoseFile = Field(description="where the part lies at the beginning")
    place: PoseFile = Field(description="where the robot must put it")

    @field_validator("size")
    @classmethod
    def _fits_the_gripper(cls, size: list[float]) -> list[float]:
        if size[1] > MAX_GRASP_WIDTH:
            raise Problem((1,), f"width {size[1]} m does not fit the gripper (at most {MAX_GRASP_WIDTH} m)")
        return size


class SceneFile(Schema):
    """A scene (`sim/scenes/eket.yaml`): the table, the robot's posture and the parts with their targets."""

    table: TableFile = Field(description="the table the parts lie on")
    robot: RobotFile = Field(default_factory=RobotFile, description="the robot's posture")
    parts: dict[PartName, PartFile] = Field(min_length=1, description="each part by name: its box, colour, start and place")
    robots: dict[Name, BaseFile] | None = Field(None, min_length=1, max_length=MAX_ROBOTS, description=(
        "a team: each robot by name (it names the robot's bus topics) and where its base stands, world frame; "
        f"without it one robot, {DEFAULT_ROBOT}, stands at the origin"))

    @model_validator(mode="after")
    def _physically_sound(self) -> "SceneFile":
        for name, part in self.parts.items():
            _check_colour(name, part.color)
        scene = _scene(Path(), self)
        for name, part in scene.parts.items():
            for which in ("start", "place"):
                _check_on_table(part, which, scene.table_extent)
        for first, second in (("place", "place"), ("start", "start"), ("start", "place")):
            _check_overlaps(scene, first, second)
        return self


def load_scene(path: str | Path | None = None) -> Scene:
    """Read and validate a scene YAML file (the EKET scene by default)."""
    path = Path(path) if path else DEFAULT_SCENE
    return _scene(path, load(SceneFile, path, "scene file", SceneError))


def _scene(path: Path, data: SceneFile) -> Scene:
    table, robot = data.table, data.robot
    position, size = tuple(table.position), table.size
    extent = (position[0] - size[0] / 2, position[0] + size[0] / 2, position[1] - size[1] / 2, position[1] + size[1] / 2)
    return Scene(path=path, table_position=position, table_yaw=math.radians(table.yaw_deg), table_top_z=table.top_z,
                 table_extent=extent, torso_lift=robot.torso_lift, head_pan=robot.head_pan, head_tilt=robot.head_tilt,
                 reach_radius=robot.reach_radius,
                 parts={name: PartSpec(name=name, size=tuple(part.size), rgb=tuple(part.color), mass=part.mass,
                                       start=_pose(part.start), place=_pose(part.place))
                        for name, part in data.parts.items()},
                 robots={name: _pose(base) for name, base in data.robots.items()} if data.robots else
                 {DEFAULT_ROBOT: Pose2D(0.0, 0.0)})


def _pose(pose) -> Pose2D:
    return Pose2D(pose.x, pose.y, math.radians(pose.yaw_deg))


def _check_colour(name: str, rgb: list[float]) -> None:
    band_name = name.split("_", 1)[0]
    low, high, min_sat = COLOR_BANDS[band_name]
    h, s, _ = colorsys.rgb_to_hsv(*rgb)
    hue, sat = h * 180, s * 255
    if not (low <= hue <= high and sat >= min_sat):
        raise Problem(("parts", name, "color"), f"{list(rgb)} is not {band_name} (hue {hue:.0f}, saturation {sat:.0f}; "
                      f"needs hue {low}-{high} and saturation >= {min_sat} on the OpenCV scale)")


def _check_on_table(part: PartSpec, which: str, extent) -> None:
    box = footprint(part, getattr(part, which))
    if box[0] < extent[0] or box[1] > extent[1] or box[2] < extent[2] or box[3] > extent[3]:
        raise Problem(("parts", part.name, which), f"the part would not lie wholly on the table top "
                      f"(x {extent[0]:.2f}..{extent[1]:.2f}, y {extent[2]:.2f}..{extent[3]:.2f})")


def _check_overlaps(scene: Scene, first: str, second: str) -> None:
    """No two parts may lie in the same spot, nor a part where another is to be placed."""
    clearance = PLACE_CLEARANCE if "place" in (first, second) else 0.0
    names = list(scene.parts)
    for i, a in enumerate(names):
        for b in names if first != second else names[i + 1:]:
            if a == b:
                continue
            box_a = footprint(scene.parts[a], getattr(scene.parts[a], first))
            box_b = footprint(scene.parts[b], getattr(scene.parts[b], second))
            if _boxes_overlap(box_a, box_b, clearance):
                raise Problem(("parts", b, second), f"overlaps parts.{a}.{first}; keep {clearance * 100:.0f} cm between them")


def footprint(part: PartSpec, pose: Pose2D) -> tuple[float, float, float, float]:
    """Axis-aligned bounds (x_min, x_max, y_min, y_max) of a part lying at ``pose``."""
    half_l, half_w = part.size[0] / 2, part.size[1] / 2
    c, s = abs(math.cos(pose.yaw)), abs(math.sin(pose.yaw))
    dx, dy = half_l * c + half_w * s, half_l * s + half_w * c
    return (pose.x - dx, pose.x + dx, pose.y - dy, pose.y + dy)


def _boxes_overlap(a, b, clearance: float) -> bool:
    return a[0] < b[1] + clearance and b[0] < a[1] + clearance and a[2] < b[3] + clearance and b[2] < a[3] + clearance
