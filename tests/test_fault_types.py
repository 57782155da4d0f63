"""Fault types as data: a faults file, its dialogue and a scenario that raises it, no code.

data/extensions/slipped/ declares "slipped" (the part leaves the gripper
during step 6, which "dropped" does not watch) and its dialogue;
data/scenarios/slipped.yaml raises it.  The fast tests guard the loading
and the checks; the slow one runs it on the real PR2 simulation.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from architecture.messages import GIVE_UP, RESOLUTIONS
from hrc.cli import main
from hrc.commands.run import resolve_scenario
from hrc.scenario import load_scenario
from sim.monitor import load_faults

ROOT = Path(__file__).resolve().parents[1]
EXTENSION = ROOT / "data" / "extensions" / "slipped"
SLIPPED = ROOT / "data" / "scenarios" / "slipped.yaml"
TREE = ROOT / "data" / "trees" / "eket.yaml"


def relocated(text: str) -> str:
    """A scenario's text with its relative paths made absolute, to be written elsewhere."""
    return text.replace("../../", str(ROOT) + "/").replace("../", str(ROOT / "data") + "/")


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_the_extension_declares_slipped_with_its_own_window_and_dialogue():
    faults = load_faults(EXTENSION / "faults.yaml")
    slipped = next(f for f in faults.faults if f.name == "slipped")
    assert (slipped.from_step, slipped.to_step, slipped.check, slipped.frames) == (6, 6, "lost_from_gripper", 2)
    assert faults.dialogue_of("slipped") == "slipped" and faults.dialogue_of("dropped") == "dropped"


def test_a_scenario_may_answer_a_fault_its_faults_file_declares():
    """Breaks if the scenario's faults: is not what its answers are checked against (hrc/scenario.py)."""
    scenario = resolve_scenario(str(SLIPPED))
    assert scenario.faults == (EXTENSION / "faults.yaml").resolve()
    assert [(a.object, a.issue) for a in scenario.answers][0] == ("pink_bar", "slipped")


def test_without_the_faults_file_the_same_answers_are_refused(tmp_path, capsys):
    text = SLIPPED.read_text().replace("faults: ../extensions/slipped/faults.yaml\n", "")
    path = tmp_path / "s.yaml"
    path.write_text(relocated(text))
    assert main(["run", str(path), "--out", str(tmp_path / "never")]) == 2
    err = one_line(capsys)
    assert "answers[0].issue: 'slipped' is not a fault the robot can report" in err and "faults:" in err
    assert not (tmp_path / "never").exists()


def test_hrc_run_faults_gives_the_faults_file_from_the_command_line(tmp_path, capsys):
    text = SLIPPED.read_text().replace("faults: ../extensions/slipped/faults.yaml\n", "")
    path = tmp_path / "s.yaml"
    path.write_text(relocated(text))
    scenario = resolve_scenario(str(path), faults=str(EXTENSION / "faults.yaml"))
    assert scenario.faults == EXTENSION / "faults.yaml"


def test_a_fault_type_without_a_dialogue_is_refused_before_the_run(tmp_path, capsys):
    """Breaks if hrc/parts.py dialogue_library stops checking that every fault type has a dialogue."""
    faults = tmp_path / "faults.yaml"
    faults.write_text((EXTENSION / "faults.yaml").read_text().replace("dialogue: slipped", "dialogue: wobbly"))
    assert main(["run", str(SLIPPED), "--faults", str(faults), "--out", str(tmp_path / "never")]) == 2
    err = one_line(capsys)
    assert f"{faults}: fault 'slipped' has no dialogue 'wobbly'" in err and "--dialogues" in err


def test_a_dialogue_that_replaces_a_shipped_one_is_named_in_a_warning(tmp_path, capsys):
    folder = tmp_path / "mine"
    shutil.copytree(EXTENSION / "dialogues", folder)
    (folder / "dropped.yaml").write_text((ROOT / "dialogue/configs/dropped.yaml").read_text().replace("Should I try", "May I try"))
    warnings = []
    resolve_scenario(str(SLIPPED), dialogues=str(folder), warn=warnings.append)
    assert len(warnings) == 1 and "mine/dropped.yaml replaces the shipped dialogue for 'dropped'" in warnings[0]


@pytest.mark.parametrize("text, expected", [
    ("faults:\n  - {name: slipped, from_step: 6, to_step: 6, check: lost_from_gripper, frames: 0}\n",
     ":2: faults[0].frames: 0 is outside 1..10"),
    ("faults:\n  - {name: slipped, from_step: 6, to_step: 6, check: lost_from_gripper, dialogue: 'a b'}\n",
     ":2: faults[0].dialogue: 'a b' is not a name"),
    ("faults:\n  - {name: failure, from_step: 6, to_step: 6, check: lost_from_gripper}\n",
     ":2: faults[0].name: 'failure' is the issue of a failed motion"),
    ("faults:\n  - {name: a, from_step: 6, to_step: 6, check: needs_human}\n  - {name: a, from_step: 1, to_step: 2, check: needs_human}\n",
     ":3: faults[1].name: fault 'a' is declared twice"),
    ("faults:\n  - {name: a, from_step: 6, to_step: 5, check: needs_human}\n", ":2: faults[0].to_step: step 5 comes before"),
    ("faults:\n  - {name: a, from_step: 6, to_step: 6, check: needs_human, pauses: maybe}\n", "pauses: 'maybe' is not true or false"),
])
def test_bad_fault_types_get_one_line(tmp_path, capsys, text, expected):
    faults = tmp_path / "faults.yaml"
    faults.write_text(text)
    assert main(["run", str(SLIPPED), "--faults", str(faults)]) == 2
    assert expected in one_line(capsys)


def test_give_up_lets_an_or_take_its_other_branch(capsys):
    """Breaks if architecture/tree.py stops giving a leaf up on give_up (the OR would wait for purple_top)."""
    assert GIVE_UP in RESOLUTIONS
    assert main(["tree", "run", str(TREE), "--potentials", "purple_top=2,orange_top=1",
                 "--faults", "purple_top:unreachable:give_up", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["order"][-1] == "orange_top" and result["done"]


def test_give_up_on_a_needed_leaf_stops_the_task(capsys):
    assert main(["tree", "run", str(TREE), "--faults", "blue_leg:missed:give_up", "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert "blue_leg" not in result["order"] and not result["done"]


@pytest.mark.slow
def test_the_new_fault_type_is_seen_talked_through_and_recovered_on_the_real_simulation(tmp_path):
    """slipped, its dialogue and the scenario are data only; the PR2 really loses the bar at step 6.

    A two-leaf tree keeps it short: green_leg, then pink_bar, which the
    human takes out of the gripper as it is lowered; the robot asks, the
    human says "yes" (espeak-ng, through the real recogniser) and puts it
    back, and the robot places it on its second try.
    """
    from hrc.run import RunOptions, run_scenario

    tree = tmp_path / "tree.yaml"
    tree.write_text("root:\n  type: THEN\n  name: two\n  children:\n"
                    "    - {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}\n"
                    "    - {type: leaf, name: pink_bar, behavior: PickAndPlace, object: pink_bar}\n")
    text = SLIPPED.read_text().replace("tree: ../trees/eket.yaml", f"tree: {tree}")
    text = relocated(text)
    lines = [line for line in text.splitlines() if "purple_top" not in line]
    path = tmp_path / "slipped.yaml"
    path.write_text("\n".join(lines).replace("placed: [green_leg, pink_bar, yellow_bar, blue_leg]", "placed: [green_leg, pink_bar]")
                    .replace("placed: [green_leg, pink_bar, yellow_bar, blue_leg, purple_top]", "placed: [green_leg, pink_bar]") + "\n")
    summary = run_scenario(load_scenario(path), RunOptions(out=str(tmp_path / "report"), quiet=True)).summary
    assert [(f["object"], f["issue"], f["resolution"]) for f in summary["faults"]] == [("pink_bar", "slipped", "robot_retry")]
    assert summary["completed"] and summary["constraint_violations"] == 0 and summary["expected"]["met"]
    assert sorted(summary["placed"]) == ["green_leg", "pink_bar"]
