"""Every bad tree gets one precise line and exit code 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
EKET = ROOT / "data" / "trees" / "eket.yaml"

BAD_TREES = {
    "unknown_type": ("root:\n  type: XOR\n  name: r\n  children: []\n", "root.type: 'XOR' is not one of"),
    "duplicate": ("root:\n  type: AND\n  name: r\n  children:\n    - {type: leaf, name: a, behavior: PickAndPlace, object: a}\n"
                  "    - {type: leaf, name: a, behavior: PickAndPlace, object: b}\n", "root.children[1].name: 'a' is used twice"),
    "no_children": ("root:\n  type: THEN\n  name: r\n  children: []\n", "root.children: [] has too few items; give at least 1"),
    "leaf_children": ("root:\n  type: leaf\n  name: r\n  behavior: PickAndPlace\n  object: a\n  children:\n"
                      "    - {type: leaf, name: b, behavior: PickAndPlace, object: b}\n", "a leaf has no children"),
    "unknown_behavior": ("root:\n  type: THEN\n  name: r\n  children:\n    - {type: leaf, name: a, behavior: Juggle, object: a}\n",
                         "unknown behaviour 'Juggle'"),
    "missing_object": ("root:\n  type: THEN\n  name: r\n  children:\n    - {type: leaf, name: a, behavior: PickAndPlace}\n",
                       "root.children[0].object: missing; add it"),
    "yaml_syntax": ("root:\n  type: THEN\n  name: [r\n", "YAML syntax error"),
    "no_root": ("name: x\n", "root: missing; add it"),
}


@pytest.mark.parametrize("case", sorted(BAD_TREES))
def test_bad_tree_gets_one_line_and_exit_2(case, tmp_path, capsys):
    text, expected = BAD_TREES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    assert main(["tree", "check", str(path), "--any-objects"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and expected in err


def test_error_names_the_line_of_the_bad_node(tmp_path, capsys):
    path = tmp_path / "t.yaml"
    path.write_text(BAD_TREES["unknown_behavior"][0])
    main(["tree", "check", str(path), "--any-objects"])
    assert f"{path}:5:" in capsys.readouterr().err


def test_missing_file(tmp_path, capsys):
    assert main(["tree", "check", str(tmp_path / "nope.yaml")]) == 2
    assert "no such tree file" in capsys.readouterr().err


def test_eket_tree_checks(capsys):
    assert main(["tree", "check", str(EKET)]) == 0


def test_show_prints_and_draws(tmp_path, capsys):
    assert main(["tree", "show", str(EKET)]) == 0
    assert "OR  top" in capsys.readouterr().out
    out = tmp_path / "eket.png"
    assert main(["tree", "show", str(EKET), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = tmp_path / "eket.svg"
    assert main(["tree", "show", str(EKET), "--out", str(svg)]) == 0
    assert b"<svg" in svg.read_bytes()[:500]


def test_paper_scenario_dry_run_through_the_console_script():
    completed = subprocess.run(
        [sys.executable, "-m", "hrc.cli", "tree", "run", str(EKET),
         "--potentials", "pink_bar=2,yellow_bar=1,purple_top=2,orange_top=1",
         "--faults", "pink_bar:dropped:human_finish,yellow_bar:dropped:robot_retry,"
         "blue_leg:missed:robot_retry,purple_top:unreachable:robot_finish", "--json"],
        capture_output=True, text=True, cwd=ROOT, check=True)
    result = json.loads(completed.stdout)
    assert result["order"] == ["green_leg", "pink_bar", "yellow_bar", "blue_leg", "purple_top"]
    assert result["done"] is True and result["violations"] == 0 and result["cycles"] > 0


def test_the_other_top_wins_when_it_is_better(capsys):
    assert main(["tree", "run", str(EKET), "--potentials", "purple_top=1,orange_top=3", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["order"][-1] == "orange_top"


@pytest.mark.parametrize("args, expected", [
    (["--faults", "pink_bar:dropped"], "LEAF:ISSUE:RESOLUTION"),
    (["--faults", "pink_bar:exploded:robot_retry"], "unknown issue"),
    (["--faults", "pink_bar:dropped:explode"], "unknown resolution"),
    (["--potentials", "nobody=1"], "LEAF=VALUE"),
    (["--potentials", "pink_bar=lots"], "not a number"),
])
def test_bad_run_options(args, expected, capsys):
    assert main(["tree", "run", str(EKET), *args]) == 2
    assert expected in capsys.readouterr().err


@pytest.mark.parametrize("text, expected", [
    ("root: {type: [THEN], name: a}\n", "root.type: "),
    ("root: {type: leaf, name: a, behavior: [1], object: o}\n", "root.behavior: expected text"),
    ("root: {type: THEN, name: 5, children: [{type: leaf, name: b, behavior: PickAndPlace, object: b}]}\n", "root.name: 5 is not a name"),
    ("- just\n- a list\n", "expected a mapping of fields (name, description, root), got a list"),
])
def test_wrong_types_get_one_line_not_a_traceback(tmp_path, capsys, text, expected):
    path = tmp_path / "t.yaml"
    path.write_text(text)
    assert main(["tree", "check", str(path), "--any-objects"]) == 2
    assert expected in capsys.readouterr().err


def test_check_names_a_leaf_whose_object_is_not_in_the_scene(tmp_path, capsys):
    path = tmp_path / "t.yaml"
    path.write_text("root:\n  type: THEN\n  name: r\n  children:\n"
                    "    - {type: leaf, name: x, behavior: PickAndPlace, object: green_leg}\n"
                    "    - {type: leaf, name: y, behavior: PickAndPlace, object: red_chair}\n")
    assert main(["tree", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path}:6: root.children[1].object: 'red_chair' is not a part of the scene" in err
    assert main(["tree", "check", str(path), "--any-objects"]) == 0      # shape only: for another world


def test_two_leaves_on_one_object_keep_their_own_faults(tmp_path, capsys):
    path = tmp_path / "t.yaml"
    path.write_text("root:\n  type: THEN\n  name: r\n  children:\n"
                    "    - {type: leaf, name: x, behavior: PickAndPlace, object: o}\n"
                    "    - {type: leaf, name: y, behavior: PickAndPlace, object: o}\n")
    assert main(["tree", "run", str(path), "--faults", "x:unreachable:robot_retry,y:dropped:human_finish", "--json"]) == 0
    faults = json.loads(capsys.readouterr().out)["faults"]
    assert faults == [{"leaf": "x", "issue": "unreachable", "resolution": "robot_retry"},
                      {"leaf": "y", "issue": "dropped", "resolution": "human_finish"}]


def test_a_leaf_given_twice_in_faults_and_a_bad_cycle_limit(capsys):
    assert main(["tree", "run", str(EKET), "--faults", "pink_bar:dropped:human_finish,pink_bar:missed:robot_retry"]) == 2
    assert "given twice" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["tree", "run", str(EKET), "--max-cycles", "-5"])
    assert exit_info.value.code == 2
