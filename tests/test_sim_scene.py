"""The scene file: the shipped EKET scene is valid and honours the paper's scenario; bad files get one line."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from kit.errors import InputError
from sim.scene import COLOR_BANDS, DEFAULT_SCENE, KNOWN_PARTS, SceneError, load_scene

NEUTRAL_TOOL = np.array((0.35, -0.65, 0.80))
SHOULDER = np.array((-0.05, -0.188, 1.0907))  # r_shoulder_pan_link at torso 0.30 (checked in test_sim_world)


def default_data() -> dict:
    return yaml.safe_load(DEFAULT_SCENE.read_text())


def write(tmp_path: Path, data, name="scene.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def test_default_scene_has_the_six_parts_with_sizes_colours_and_targets():
    scene = load_scene()
    assert set(scene.parts) == set(KNOWN_PARTS)
    for part in scene.parts.values():
        assert part.size[1] <= 0.08
        assert part.mass > 0
        assert part.color_name in COLOR_BANDS


def test_default_scene_matches_the_papers_scenario():
    scene = load_scene()

    def from_gripper(name):
        return np.linalg.norm(np.array(scene.start_xyz(name)) - NEUTRAL_TOOL)

    def from_shoulder(xyz):
        return np.linalg.norm(np.array(xyz) - SHOULDER)

    assert from_gripper("pink_bar") < from_gripper("yellow_bar")
    assert from_gripper("purple_top") < from_gripper("orange_top")
    assert from_shoulder(scene.start_xyz("purple_top")) > scene.reach_radius + 0.1
    for name in scene.parts:
        assert from_shoulder(scene.place_xyz(name)) <= scene.reach_radius
        if name != "purple_top":
            assert from_shoulder(scene.start_xyz(name)) <= scene.reach_radius


def assert_one_line(err: pytest.ExceptionInfo, path: Path, *fragments: str):
    message = str(err.value)
    assert isinstance(err.value, InputError)
    assert "\n" not in message
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, message


def test_unknown_part_is_named(tmp_path):
    data = default_data()
    data["parts"]["red_door"] = data["parts"].pop("orange_top")
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "parts.red_door", "is not one of")


def test_overlapping_place_targets_are_refused(tmp_path):
    data = default_data()
    data["parts"]["pink_bar"]["place"] = dict(data["parts"]["yellow_bar"]["place"])
    data["parts"]["pink_bar"]["place"]["y"] += 0.02
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, ".place", "overlaps")


def test_a_part_lying_on_another_parts_target_is_refused(tmp_path):
    data = default_data()
    data["parts"]["orange_top"]["start"] = {"x": 0.52, "y": -0.30, "yaw_deg": 0}
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "overlaps")


def test_off_table_target_is_refused(tmp_path):
    data = default_data()
    data["parts"]["green_leg"]["place"] = {"x": 0.2, "y": 0.0}
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "parts.green_leg.place", "table")


@pytest.mark.parametrize("colour, part", [([0.95, 0.85, 0.05], "pink_bar"), ([0.5, 0.5, 0.5], "blue_leg"), ([1.2, 0, 0], "orange_top")])
def test_bad_colour_is_named(tmp_path, colour, part):
    data = default_data()
    data["parts"][part]["color"] = colour
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, f"parts.{part}.color")


@pytest.mark.parametrize("field", ["size", "color", "start", "place"])
def test_missing_part_field_is_named(tmp_path, field):
    data = default_data()
    del data["parts"]["blue_leg"][field]
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, f"parts.blue_leg.{field}", "missing")


def test_missing_table_and_bad_numbers_are_named(tmp_path):
    data = default_data()
    del data["table"]
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "table", "missing")

    data = default_data()
    data["parts"]["green_leg"]["start"]["x"] = "near"
    path = write(tmp_path, data, "b.yaml")
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "parts.green_leg.start.x", "number")


def test_too_wide_part_is_refused(tmp_path):
    data = default_data()
    data["parts"]["purple_top"]["size"] = [0.3, 0.12, 0.02]
    path = write(tmp_path, data)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert_one_line(err, path, "parts.purple_top.size", "gripper")


def test_unreadable_files_get_one_line(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(SceneError) as err:
        load_scene(missing)
    assert_one_line(err, missing, "no such scene file")
    broken = write(tmp_path, "parts: [unclosed", "broken.yaml")
    with pytest.raises(SceneError) as err:
        load_scene(broken)
    assert_one_line(err, broken, "YAML")
    listed = write(tmp_path, "- 1\n- 2\n", "list.yaml")
    with pytest.raises(SceneError) as err:
        load_scene(listed)
    assert_one_line(err, listed, "mapping")


def test_yaw_is_read_in_degrees():
    scene = load_scene()
    assert math.isclose(scene.parts["purple_top"].place.yaw, math.pi / 2)
