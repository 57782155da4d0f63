"""Numbers with documented ranges, and inputs that used to be accepted without a word.

Each case was seen: a dialogue with max_turns 1e8 ran forever, a scenario's times of 1e9 ate the memory,
cycle_s 1e-9 and 1e6 hung hrc run, answers for a part that is not in the tree were ignored, an unknown
answer voice failed 9 s into a run, --object '' was taken for a part, a NaN colour model was used, and
--device 99 was a name in two commands and an index in the third.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "data" / "trees" / "eket.yaml"
MISSED = (ROOT / "dialogue" / "configs" / "missed.yaml").read_text()
YES = ROOT / "audio_fixtures" / "yes_us_150.wav"


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


@pytest.mark.parametrize("old, new, expected", [
    ("max_turns: 12", "max_turns: 100000000", "max_turns: 100000000 is outside 1..100"),
    ("max_turns: 12", "max_turns: 0", "max_turns: 0 is outside 1..100"),
    ("max_tries: 3", "max_tries: 100000000", "retry.max_tries: 100000000 is outside 1..10"),
])
def test_dialogue_turns_and_tries_have_a_range(tmp_path, capsys, old, new, expected):
    assert old in MISSED
    path = tmp_path / "missed.yaml"
    path.write_text(MISSED.replace(old, new))
    assert main(["dialogue", "check", str(path)]) == 2
    assert expected in one_line(capsys)


@pytest.mark.parametrize("line, expected", [
    ("cycle_s: 1.0e-9", "cycle_s: 1e-09 is outside 0.01..0.1"),
    ("cycle_s: 1.0e6", "cycle_s: 1000000.0 is outside 0.01..0.1"),
    ("max_sim_s: 1.0e12", "max_sim_s: 1000000000000.0 is outside 1..3600"),
    ("max_wall_s: 0.001", "max_wall_s: 0.001 is outside 1..7200"),
    ("answers: [{object: pink_bar, issue: dropped, say: [yes], times: 1000000000}]",
     "answers[0].times: 1000000000 is outside 1..20"),
    ("robot_rate: 5", "robot_rate: 5 is outside 80..450"),
    # answers that could never be used
    ("answers: [{object: red_chair, issue: dropped, say: [yes]}]", "answers[0].object: 'red_chair' is no leaf's object in the tree"),
    ("answers: [{object: pink_bar, issue: exploded, say: [yes]}]", "answers[0].issue: 'exploded' is not a fault the robot can report"),
    ("answers: [{object: pink_bar, issue: dropped, say: [yes], voice: xx-nowhere}]",
     "answers[0].voice: espeak-ng has no voice 'xx-nowhere'"),
])
def test_scenario_numbers_have_a_range_and_answers_must_be_usable(tmp_path, capsys, line, expected):
    path = tmp_path / "s.yaml"
    path.write_text(f"tree: {TREE}\n{line}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert expected in one_line(capsys)
    assert not list(tmp_path.glob(".r*")) and not (tmp_path / "r").exists()   # no report, not even a .partial one


@pytest.mark.slow
def test_hrc_run_stops_at_its_wall_clock_bound_and_says_so(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(f"tree: {TREE}\nmax_wall_s: 1\n")   # the whole cabinet cannot be built in one second
    assert main(["run", str(path), "--json", "--out", str(tmp_path / "r")]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert not summary["completed"]
    assert summary["outcome"] == "stopped: not done after 1 wall-clock seconds (max_wall_s)"


def test_an_empty_object_is_not_a_part(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["dialogue", "run", "missed", "--object", "", "--answers", str(YES)])
    assert stop.value.code == 2
    assert "argument --object: '' is not a part name" in capsys.readouterr().err


def test_a_colour_model_with_nan_counts_is_refused(tmp_path, capsys):
    from perception.imageio import DEFAULT_MODEL

    with np.load(DEFAULT_MODEL, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    arrays["counts"] = arrays["counts"].astype(np.float64)
    arrays["counts"][0, 0, 0, 0] = np.nan
    model = tmp_path / "nan.npz"
    np.savez(model, **arrays)
    assert main(["perception", "detect", str(ROOT / "docs" / "head_camera.png"), "--model", str(model)]) == 2
    assert "must be finite and not negative" in one_line(capsys)


@pytest.mark.parametrize("command", [
    ["talk", "--text-only", "--device", "99"],
    ["dialogue", "run", "missed", "--object", "blue_leg", "--mic", "--text-only", "--device", "99"],
    ["run", "--mic", "--device", "99", "--out", "REPORT"],
])
def test_device_99_is_the_index_99_in_every_command(tmp_path, capsys, command):
    assert main([str(tmp_path / "r") if word == "REPORT" else word for word in command]) == 2
    err = one_line(capsys)
    assert "input device 99 cannot be opened" in err, err   # the index, not the name '99'
