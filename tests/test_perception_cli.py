"""``hrc perception train|detect``, ``hrc sim view|check`` and ``hrc bench``: outputs and one-line errors."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from hrc.cli import main
from perception.histogram import HsvHistogramModel
from perception.imageio import write_rgb
from sim.cameras import HEAD_CAMERA
from sim.world import World

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def head_png(tmp_path_factory):
    folder = tmp_path_factory.mktemp("head")
    with World.load() as world:
        frame = HEAD_CAMERA.at(640, 480).render(world)
    write_rgb(folder / "head.png", frame.rgb)
    cv2.imwrite(str(folder / "mask.png"), frame.robot_mask.astype(np.uint8) * 255)
    return folder


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_detect_prints_the_six_parts_as_json_and_writes_the_annotated_image(head_png, capsys):
    out = head_png / "annotated.png"
    assert main(["perception", "detect", str(head_png / "head.png"), "--mask", str(head_png / "mask.png"),
                 "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {b["colour"] for b in report["blobs"]} == {"green_leg", "blue_leg", "pink_bar", "yellow_bar", "purple_top", "orange_top"}
    assert all(b["area"] > 50 for b in report["blobs"])
    annotated = cv2.imread(str(out))
    assert annotated.shape == (480, 640, 3)
    assert not np.array_equal(annotated, cv2.imread(str(head_png / "head.png")))


def text_file(folder):
    path = folder / "text.png"
    path.write_text("not an image")
    return path


@pytest.mark.parametrize("make, expect", [
    (lambda d: d / "missing.png", "no such file"),
    (text_file, "not a readable image"),
])
def test_detect_bad_image_is_one_line_and_exit_2(head_png, capsys, make, expect):
    assert main(["perception", "detect", str(make(head_png))]) == 2
    assert expect in one_line_error(capsys)


def test_detect_bad_model_and_mismatched_mask_are_one_line_and_exit_2(head_png, capsys, tmp_path):
    bogus = tmp_path / "model.npz"
    bogus.write_bytes(b"garbage")
    assert main(["perception", "detect", str(head_png / "head.png"), "--model", str(bogus)]) == 2
    assert "not a usable colour model" in one_line_error(capsys)
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10), np.uint8))
    assert main(["perception", "detect", str(head_png / "head.png"), "--mask", str(small)]) == 2
    assert "does not match" in one_line_error(capsys)


def test_train_writes_a_loadable_model_and_refuses_a_bad_output(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["perception", "train", "--out", str(out), "--samples", "4", "--variations", "1"]) == 0
    model = HsvHistogramModel.load(out)
    assert all(n > 0 for n in model.pixel_counts().values())
    capsys.readouterr()
    assert main(["perception", "train", "--out", str(tmp_path / "nowhere" / "m.npz")]) == 2
    assert "does not exist" in one_line_error(capsys)


def test_sim_view_writes_the_three_pictures(tmp_path, capsys):
    out = tmp_path / "view"
    assert main(["sim", "view", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    for name in ("outside.png", "head.png", "forearm.png"):
        image = cv2.imread(str(out / name))
        assert image is not None and image.std() > 10, name
    assert len(summary["perceived"]) == 6


def test_sim_bad_scene_and_bad_bench_are_one_line_and_exit_2(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text("table: [1, 2\n")
    assert main(["sim", "view", "--scene", str(scene), "--out", str(tmp_path / "v")]) == 2
    assert str(scene) in one_line_error(capsys)
    assert main(["sim", "check", "--scene", str(tmp_path / "none.yaml")]) == 2
    one_line_error(capsys)
    assert main(["bench", "no_such_bench"]) == 2
    assert "no such benchmark" in one_line_error(capsys)
