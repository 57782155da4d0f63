"""Hostile or broken YAML in every kind of file: one line, exit 2, at once.

Before the shared loader an alias bomb ate the memory of tree, dialogue and
scenario loading, deep nesting raised RecursionError, keys of mixed type
crashed the unknown-field message, an unhashable key crashed the dialogue
loader, and a key given twice was silently the last one.
"""

from pathlib import Path

import pytest

from kit.errors import InputError
from kit.yaml_lines import MAX_DEPTH, parse_yaml
from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "data" / "trees" / "eket.yaml"
SCENE = ROOT / "sim" / "scenes" / "eket.yaml"
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\nc: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n"
DEEP = "[" * 1000 + "]" * 1000 + "\n"


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def command_for(kind: str, path: Path) -> list[str]:
    return {"tree": ["tree", "check", str(path)], "dialogue": ["dialogue", "check", str(path)],
            "scenario": ["run", str(path), "--out", str(path.parent / "never")]}[kind]


@pytest.mark.parametrize("kind", ["tree", "dialogue", "scenario"])
@pytest.mark.parametrize("text, expected", [
    (BOMB, "alias *a is not allowed"),
    (DEEP, f"nested deeper than {MAX_DEPTH} levels"),
])
def test_alias_bombs_and_deep_nesting_are_refused_in_one_line(tmp_path, capsys, kind, text, expected):
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text)
    assert main(command_for(kind, path)) == 2
    err = one_line(capsys)
    assert f"{path}:" in err and expected in err
    assert not (tmp_path / "never").exists()


MIXED_KEYS_TREE = ("root:\n  type: THEN\n  name: r\n  1: one\n  zz: two\n  children:\n"
                   "    - {type: leaf, name: g, behavior: PickAndPlace, object: green_leg}\n")


@pytest.mark.parametrize("kind, text, expected", [
    ("tree", TREE.read_text().replace("name: eket\n", "name: eket\nname: other\n"), ":4: key 'name' is given twice; keep one"),
    ("scenario", f"tree: {TREE}\ncycle_s: 0.05\ncycle_s: 0.02\n", ":3: key 'cycle_s' is given twice"),
    ("tree", MIXED_KEYS_TREE, ":4: root.1: unknown field; allowed: children, name, type"),
    ("scenario", f"tree: {TREE}\n1: one\nzz: two\n", ".yaml:2: 1: unknown field"),
    ("dialogue", "issue: missed\n? [a, b]\n: 1\n", ":2: a key must be a plain word or number"),
])
def test_duplicate_mixed_type_and_unhashable_keys_get_one_line(tmp_path, capsys, kind, text, expected):
    path = tmp_path / f"{kind}.yaml"
    path.write_text(text)
    assert main(command_for(kind, path)) == 2
    err = one_line(capsys)
    assert str(path) in err and expected in err


@pytest.mark.parametrize("name, text, expected", [
    ("scene", SCENE.read_text().replace("table:\n", "table:\n  colour: red\n"), "table.colour: unknown field"),
    ("scene", SCENE.read_text().replace("  top_z: 0.625\n", "  top_z: 0.625\n  top_z: 0.7\n"), "key 'top_z' is given twice"),
    ("faults", (ROOT / "sim/faults.yaml").read_text() + "lost_frame: 3\n", "lost_frame: unknown field"),
    ("faults", (ROOT / "sim/faults.yaml").read_text() + "drop_ratio: 0.5\n", "key 'drop_ratio' is given twice"),
])
def test_scene_and_faults_files_use_the_same_checks(tmp_path, name, text, expected):
    from sim.monitor import load_faults
    from sim.scene import load_scene

    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as caught:
        (load_scene if name == "scene" else load_faults)(path)
    assert expected in str(caught.value) and "\n" not in str(caught.value)


def test_human_rules_refuse_unknown_when_fields_and_absurd_repeats():
    from kit.schema import validate
    from sim.human import HumanRules, ScriptError

    context = {"parts": ["green_leg"]}
    with pytest.raises(ScriptError, match=r"s.yaml: \[0\].when.stepp: unknown field"):
        validate(HumanRules, [{"when": {"object": "green_leg", "stepp": 2}, "do": "hold"}], "s.yaml", error=ScriptError, context=context)
    with pytest.raises(ScriptError, match=r"\[0\].times: 1000000000 is outside 1..20"):
        validate(HumanRules, [{"when": {"object": "green_leg", "step": 2}, "do": "hold", "times": 10**9}], "s.yaml",
                 error=ScriptError, context=context)


def test_the_loader_gives_the_line_of_every_value():
    from kit.yaml_lines import parse_located

    data, lines = parse_located("a:\n  b: [1, 2]\n", "x.yaml")
    assert data == {"a": {"b": [1, 2]}} and lines[("a",)] == 1 and lines[("a", "b", 1)] == 2
