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
from typing import Callable


from kit.errors import InputError
from kit.validation import Checker
from kit.yaml_lines import read_yaml
from perception.colours import HSV_BANDS

DEFAULT_SCENE = Path(__file__).with_name("scenes") / "eket.yaml"

#: hue band (OpenCV scale, 0-180) and minimum saturation of each part's colour,
#: from perception's measured bands: a part's colour must fall inside its own band
COLOR_BANDS: dict[str, tuple[int, int, int]] = {part.split("_", 1)[0]: band[:3] for part, band in HSV_BANDS.items()}
KNOWN_PARTS = tuple(HSV_BANDS)
MAX_GRASP_WIDTH = 0.08  # the PR2 gripper opens to 0.09 m
PLACE_CLEARANCE = 0.01  # free space required between two place targets
SECTION_FIELDS = {
    "top level": ("table", "robot", "parts"),
    "table": ("position", "yaw_deg", "size", "top_z"),
    "robot": ("torso_lift", "head_pan", "head_tilt", "reach_radius"),
    "part": ("size", "color", "mass", "start", "place"),
    "pose": ("x", "y", "yaw_deg"),
}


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


def load_scene(path: str | Path | None = None) -> Scene:
    """Read and validate a scene YAML file (the EKET scene by default)."""
    path = Path(path) if path else DEFAULT_SCENE
    data = read_yaml(path, "scene file", SceneError)
    return _SceneReader(path, data).scene()


class _SceneReader:
    """Field-by-field reading with the file and field named in every error."""

    def __init__(self, path: Path, data) -> None:
        self.path = path
        self.data = data
        self.check = Checker(path, SceneError)
        self.fail = self.check.fail

    def section(self, data, where: str, kind: str | None = None) -> dict:
        if not isinstance(data, dict):
            raise self.fail(where, "expected a mapping of fields")
        if kind:
            self.check.known_fields(data, SECTION_FIELDS[kind], "" if where == "top level" else where)
        return data

    def get(self, data: dict, key: str, where: str, default=...):
        if key not in data:
            if default is ...:
                raise self.fail(f"{where}.{key}" if where else key, "missing field")
            return default
        return data[key]

    def number(self, data: dict, key: str, where: str, default=..., low=-math.inf, high=math.inf) -> float:
        value = self.get(data, key, where, default)
        field_name = f"{where}.{key}" if where else key
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(field_name, f"expected a number, got {value!r}")
        if not low <= value <= high:
            raise self.fail(field_name, f"{value} is outside {low}..{high}")
        return float(value)

    def vector(self, data: dict, key: str, where: str, n: int, default=..., low=-math.inf, high=math.inf) -> tuple[float, ...]:
        value = self.get(data, key, where, default)
        field_name = f"{where}.{key}"
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(field_name, f"expected a list of {n} numbers, got {value!r}")
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise self.fail(field_name, f"expected numbers, got {v!r}")
            if not low <= v <= high:
                raise self.fail(field_name, f"{v} is outside {low}..{high}")
        return tuple(float(v) for v in value)

    def scene(self) -> Scene:
        root = self.section(self.data, "top level", "top level")
        table = self.section(self.get(root, "table", ""), "table", "table")
        robot = self.section(self.get(root, "robot", "", {}), "robot", "robot")
        parts_data = self.section(self.get(root, "parts", ""), "parts")
        if not parts_data:
            raise self.fail("parts", "no parts listed")
        position = self.vector(table, "position", "table", 3)
        top_z = self.number(table, "top_z", "table", low=0.1, high=2.0)
        size = self.vector(table, "size", "table", 2, default=[1.0, 1.5], low=0.1, high=5.0)
        extent = (position[0] - size[0] / 2, position[0] + size[0] / 2, position[1] - size[1] / 2, position[1] + size[1] / 2)
        scene = Scene(
            path=self.path,
            table_position=position,
            table_yaw=math.radians(self.number(table, "yaw_deg", "table", default=90.0)),
            table_top_z=top_z,
            table_extent=extent,
            torso_lift=self.number(robot, "torso_lift", "robot", default=0.30, low=0.0, high=0.31),
            head_pan=self.number(robot, "head_pan", "robot", default=0.0, low=-3.0, high=3.0),
            head_tilt=self.number(robot, "head_tilt", "robot", default=0.75, low=-0.47, high=1.39),
            reach_radius=self.number(robot, "reach_radius", "robot", default=0.88, low=0.1, high=1.5),
            parts={name: self.part(name, spec, extent) for name, spec in parts_data.items()},
        )
        self.check_overlaps(scene, "place", "place")
        self.check_overlaps(scene, "start", "start")
        self.check_overlaps(scene, "start", "place")
        return scene

    def part(self, name, spec, extent) -> PartSpec:
        where = f"parts.{name}"
        if name not in KNOWN_PARTS:
            raise self.fail(where, f"unknown part; expected one of {', '.join(KNOWN_PARTS)}")
        spec = self.section(spec, where, "part")
        size = self.vector(spec, "size", where, 3, low=0.005, high=0.5)
        if size[1] > MAX_GRASP_WIDTH:
            raise self.fail(f"{where}.size", f"width {size[1]} m does not fit the gripper (at most {MAX_GRASP_WIDTH} m)")
        part = PartSpec(
            name=name,
            size=size,
            rgb=self.color(spec, name, where),
            mass=self.number(spec, "mass", where, default=0.1, low=0.01, high=2.0),
            start=self.pose(spec, "start", where),
            place=self.pose(spec, "place", where),
        )
        self.check_on_table(part, "start", extent)
        self.check_on_table(part, "place", extent)
        return part

    def color(self, spec: dict, name: str, where: str) -> tuple[float, float, float]:
        rgb = self.vector(spec, "color", where, 3, low=0.0, high=1.0)
        band_name = name.split("_", 1)[0]
        low, high, min_sat = COLOR_BANDS[band_name]
        h, s, _ = colorsys.rgb_to_hsv(*rgb)
        hue, sat = h * 180, s * 255
        if not (low <= hue <= high and sat >= min_sat):
            raise self.fail(f"{where}.color", f"{list(rgb)} is not {band_name} (hue {hue:.0f}, saturation {sat:.0f}; "
                            f"needs hue {low}-{high} and saturation >= {min_sat} on the OpenCV scale)")
        return rgb

    def pose(self, spec: dict, key: str, where: str) -> Pose2D:
        field_name = f"{where}.{key}"
        data = self.section(self.get(spec, key, where), field_name, "pose")
        x = self.number(data, "x", field_name)
        y = self.number(data, "y", field_name)
        yaw = math.radians(self.number(data, "yaw_deg", field_name, default=0.0, low=-180, high=180))
        return Pose2D(x, y, yaw)

    def check_on_table(self, part: PartSpec, which: str, extent) -> None:
        box = footprint(part, getattr(part, which))
        if box[0] < extent[0] or box[1] > extent[1] or box[2] < extent[2] or box[3] > extent[3]:
            raise self.fail(f"parts.{part.name}.{which}", f"the part would not lie wholly on the table top "
                            f"(x {extent[0]:.2f}..{extent[1]:.2f}, y {extent[2]:.2f}..{extent[3]:.2f})")

    def check_overlaps(self, scene: Scene, first: str, second: str) -> None:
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
                    raise self.fail(f"parts.{b}.{second}", f"overlaps parts.{a}.{first}; keep {clearance * 100:.0f} cm between them")


def footprint(part: PartSpec, pose: Pose2D) -> tuple[float, float, float, float]:
    """Axis-aligned bounds (x_min, x_max, y_min, y_max) of a part lying at ``pose``."""
    half_l, half_w = part.size[0] / 2, part.size[1] / 2
    c, s = abs(math.cos(pose.yaw)), abs(math.sin(pose.yaw))
    dx, dy = half_l * c + half_w * s, half_l * s + half_w * c
    return (pose.x - dx, pose.x + dx, pose.y - dy, pose.y + dy)


def _boxes_overlap(a, b, clearance: float) -> bool:
    return a[0] < b[1] + clearance and b[0] < a[1] + clearance and a[2] < b[3] + clearance and b[2] < a[3] + clearance
