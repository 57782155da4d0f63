"""A run whose dialogue breaks says so: a failed prompt is a failure in the
summary and the exit code, never a fallback passed off as a conversation.
The real world, recogniser and dialogue; only the espeak-ng program is a
stand-in that fails (the boundary under test)."""

import json
import os
from pathlib import Path

import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def one_leaf_scenario(tmp_path):
    tree = tmp_path / "tree.yaml"
    tree.write_text("name: one\nroot: {type: leaf, name: pink_bar, behavior: PickAndPlace, object: pink_bar}\n")
    scenario = tmp_path / "dropped_once.yaml"
    scenario.write_text(
        f"name: dropped_once\ntree: {tree}\nscene: {ROOT / 'sim/scenes/eket.yaml'}\n"
        "human:\n"
        "  - {when: {object: pink_bar, event: step, step: 5}, do: take_from_gripper}\n"
        "  - {when: {object: pink_bar, event: issue, issue: dropped}, do: put_back}\n"
        f"answers:\n  - {{object: pink_bar, issue: dropped, wav: [{ROOT / 'audio_fixtures/yes_us_150.wav'}]}}\n")
    return scenario


def test_a_prompt_that_cannot_be_rendered_fails_the_run(tmp_path, monkeypatch, capsys):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "espeak-ng").write_text("#!/bin/sh\necho 'espeak-ng: no audio device' >&2\nexit 1\n")
    (bin_dir / "espeak-ng").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    code = main(["run", str(one_leaf_scenario(tmp_path)), "--out", str(tmp_path / "report"), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 1
    assert summary["completed"] is True  # the fallback (robot_retry) freed the arm and the retry placed the bar
    assert summary["outcome"].startswith("failed: 1 dialogue(s) broke")
    [failure] = summary["failures"]
    assert failure.startswith("pink_bar: dialogue 'dropped' for pink_bar failed (espeak-ng could not render 'I dropped")
    assert failure.endswith("espeak-ng: no audio device); resolved robot_retry")
    assert "FAILED: dialogue 'dropped'" in (tmp_path / "report" / "transcript.txt").read_text()
