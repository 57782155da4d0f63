"""Bugs the fault campaign found, each replayed as the smallest scenario that shows it.
Real world, recogniser, TTS and human; each runs in ~10-20 s."""

import json
from pathlib import Path

import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "audio_fixtures"
pytestmark = pytest.mark.slow


def one_leaf_scenario(tmp_path, part, human, answers, name="finding"):
    tree = tmp_path / "tree.yaml"
    tree.write_text(f"name: one\nroot: {{type: leaf, name: {part}, behavior: PickAndPlace, object: {part}}}\n")
    scenario = tmp_path / f"{name}.yaml"
    scenario.write_text(f"name: {name}\ntree: {tree}\nscene: {ROOT / 'sim/scenes/eket.yaml'}\n"
                        f"human:\n{human}answers:\n{answers}")
    return scenario


def run_json(scenario, tmp_path, capsys):
    code = main(["run", str(scenario), "--out", str(tmp_path / "report"), "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_a_part_the_human_places_last_is_judged_after_the_human_has_placed_it(tmp_path, capsys):
    # campaign seed 1 run 3: the task ended on human_finish, and the world was judged while the
    # human's hand was still carrying the part: "purple_top is done but purple_top is not at its target"
    scenario = one_leaf_scenario(
        tmp_path, "pink_bar",
        "  - {when: {object: pink_bar, event: step, step: 5}, do: take_from_gripper}\n"
        "  - {when: {object: pink_bar, event: resolution, resolution: human_finish}, do: place}\n",
        f"  - {{object: pink_bar, issue: dropped, wav: [{FIXTURES / 'no_us_150.wav'}, {FIXTURES / 'yes_us_150.wav'}]}}\n")
    code, summary = run_json(scenario, tmp_path, capsys)
    assert [(f["issue"], f["resolution"]) for f in summary["faults"]] == [("dropped", "human_finish")]
    assert summary["constraint_violations"] == 0, summary["violation_details"]
    assert summary["placed"] == ["pink_bar"] and code == 0
