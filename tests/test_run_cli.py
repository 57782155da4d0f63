"""``hrc run``: bad input gets one line and exit 2; a failed run leaves no
report that looks complete."""

from pathlib import Path

import pytest

from hrc.cli import main
from hrc.scenario import DEFAULT_SCENARIO, load_scenario

ROOT = Path(__file__).resolve().parents[1]


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def one_error_line(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def tree_line():
    return f"tree: {ROOT / 'data/trees/eket.yaml'}\n"


@pytest.mark.parametrize("text, expected", [
    ("name: x\n", "tree: missing"),
    ("tree: nowhere.yaml\n", "tree: nowhere.yaml is no file"),
    ("{tree: [\n", "YAML syntax error"),
    ("TREE\nanswers: [{object: pink_bar, issue: dropped, wav: [gone.wav]}]\n", "answers[0].wav[0]: gone.wav is no file"),
    ("TREE\nanswers: [{object: pink_bar}]\n", "answers[0].issue: missing"),
    ("TREE\nspeed: 3\n", "speed: unknown field"),
    ("TREE\ncycle_s: fast\n", "cycle_s: 'fast' is not a number; give a number in 0.01..0.1"),
    ("TREE\nanswers: [{object: pink_bar, issue: dropped, say: [yes], times: 0}]\n", "times"),
])
def test_bad_scenarios(tmp_path, capsys, text, expected):
    path = write(tmp_path, text.replace("TREE\n", tree_line()))
    assert main(["run", str(path)]) == 2
    err = one_error_line(capsys)
    assert str(path) in err and expected in err


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.yaml")]) == 2
    assert "no such scenario file" in one_error_line(capsys)


def test_invalid_tree_named_by_the_scenario(tmp_path, capsys):
    tree = write(tmp_path, "root: {type: XOR, name: r}\n", "tree.yaml")
    path = write(tmp_path, f"tree: {tree}\n")
    assert main(["run", str(path)]) == 2
    assert "root.type: 'XOR' is not one of" in one_error_line(capsys)


def test_invalid_scene_named_by_the_scenario(tmp_path, capsys):
    scene = write(tmp_path, "parts: {pink_bar: {size: [1, 2]}}\n", "scene.yaml")
    path = write(tmp_path, tree_line() + f"scene: {scene}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert str(scene) in one_error_line(capsys)
    assert not (tmp_path / "r").exists()


def test_an_unreadable_wav_answer(tmp_path, capsys):
    bad = write(tmp_path, "not a wav", "bad.wav")
    path = write(tmp_path, tree_line() + f"answers: [{{object: pink_bar, issue: dropped, wav: [{bad}]}}]\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "bad.wav" in one_error_line(capsys)
    assert not (tmp_path / "r").exists()


def test_mic_with_a_missing_device(tmp_path, capsys):
    assert main(["run", "--mic", "--device", "no-such-microphone", "--out", str(tmp_path / "r")]) == 2
    err = one_error_line(capsys)
    assert "no-such-microphone" in err and "--device" in err
    assert not (tmp_path / "r").exists()


def test_gui_without_a_display(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["run", "--gui"]) == 2
    assert "no display" in one_error_line(capsys)


def test_an_interrupted_run_leaves_no_complete_looking_report(tmp_path, monkeypatch, capsys):
    from architecture.tree import TaskTree

    ticks = {"n": 0}
    original = TaskTree.tick

    def interrupted(self):
        ticks["n"] += 1
        if ticks["n"] == 40:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(TaskTree, "tick", interrupted)
    out = tmp_path / "report"
    assert main(["run", "--out", str(out)]) == 130
    assert not out.exists() and list(tmp_path.iterdir()) == []  # the unfinished report is removed, and it says so
    assert "hrc: stopped by SIGINT (Ctrl-C); the run did not finish, and its unfinished report" in capsys.readouterr().err


def test_shipped_scenarios_load():
    names = sorted(p.stem for p in DEFAULT_SCENARIO.parent.glob("*.yaml"))
    assert {"paper", "all_no", "unrecognised", "purple_taken"} <= set(names)
    for name in names:
        assert load_scenario(DEFAULT_SCENARIO.parent / f"{name}.yaml").tree.is_file()


@pytest.mark.parametrize("text, expected", [
    ("TREE\nanswers: [{object: pink_bar, issue: dropped, say: [yes], rate: fast}]\n", "answers[0].rate: 'fast' is not a whole number; give a whole number in 80..450"),
    ("TREE\nexpect: [1]\n", "expect: expected a mapping of fields"),
    ("TREE\nexpect: {faults: 3}\n", "expect.faults: expected a list"),
    ("TREE\nexpect: {placd: [green_leg]}\n", "expect.placd: unknown field"),
    ("TREE\nneeds_human: pink_bar\n", "needs_human: expected a list, got text"),
    ("TREE\ncycle_s: .nan\n", "cycle_s: nan is not a finite number; give a number in 0.01..0.1"),
    ("TREE\ncycle_s: true\n", "is not a number"),
    ("TREE\nanswers: {object: pink_bar}\n", "answers: expected a list, got a mapping"),
])
def test_more_bad_scenario_fields(tmp_path, capsys, text, expected):
    path = write(tmp_path, text.replace("TREE\n", tree_line()))
    assert main(["run", str(path)]) == 2
    assert expected in one_error_line(capsys)


def test_needs_human_names_scene_parts(tmp_path, capsys):
    path = write(tmp_path, tree_line() + "needs_human: [pink_barr]\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert "needs_human[0]: 'pink_barr' is not a part" in one_error_line(capsys)


def test_out_must_not_overwrite_an_existing_folder(tmp_path, capsys):
    keep = tmp_path / "mine"
    keep.mkdir()
    (keep / "keep.txt").write_text("precious")
    assert main(["run", "--out", str(keep)]) == 2
    assert "already exists" in one_error_line(capsys)
    assert (keep / "keep.txt").read_text() == "precious"


def test_a_half_built_run_closes_the_simulator(tmp_path):
    import pybullet as pb

    path = write(tmp_path, tree_line() + "human: [{when: 3, do: hold}]\n")
    before = [i for i in range(16) if pb.isConnected(physicsClientId=i)]
    for _ in range(2):
        assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert [i for i in range(16) if pb.isConnected(physicsClientId=i)] == before


@pytest.mark.parametrize("rule, expected", [
    ("{when: {object: pink_bar, event: resolution, resolution: human_finsh}, do: place}", "when.resolution: 'human_finsh'"),
    ("{when: {object: blue_leg, event: step, step: 2}, do: move_part, xyz: [a, b]}", "xyz[0]: 'a' is not a number"),
])
def test_bad_human_rules(tmp_path, capsys, rule, expected):
    path = write(tmp_path, tree_line() + f"human: [{rule}]\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r")]) == 2
    assert expected in one_error_line(capsys)


@pytest.mark.parametrize("recogniser", ["pocketsphinx", None])
def test_the_run_s_dialogue_hears_with_the_chosen_recogniser(tmp_path, recogniser):
    from transport.bus import InProcessBus
    from hrc.parts import DialoguePart
    from hrc.report import Report
    from speech.asr import DEFAULT_RECOGNISER

    part = DialoguePart(load_scenario(), InProcessBus(), Report(tmp_path / "r"), recogniser=recogniser)
    try:
        assert part.recognizer.recogniser == (recogniser or DEFAULT_RECOGNISER)
    finally:
        part.close()
