"""``hrc run``'s success path end to end: the exit code, ``--json`` and the printed summary,
through the installed ``hrc`` console script as a user runs it.

A one-leaf tree (the green leg, no fault) keeps each run to a few seconds;
the paper's scenario itself is run by test_run_scenarios.py.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hrc.cli import main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
HRC = Path(sys.executable).parent / "hrc"   # the console script pip installed with the project


def one_leaf_scenario(tmp_path: Path, extra: str = "") -> Path:
    (tmp_path / "tree.yaml").write_text(
        "name: one_leg\nroot:\n  type: THEN\n  name: just_the_leg\n  children:\n"
        "    - {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}\n")
    path = tmp_path / "one_leg.yaml"
    path.write_text(f"name: one_leg\ntree: tree.yaml\nscene: {ROOT / 'sim/scenes/eket.yaml'}\n{extra}")
    return path


def test_the_installed_console_script_runs_a_scenario_and_prints_its_summary(tmp_path):
    assert HRC.is_file(), f"{HRC}: the hrc console script is not installed; run ./scripts/install.sh"
    out = tmp_path / "report"
    done = subprocess.run([str(HRC), "run", str(one_leaf_scenario(tmp_path)), "--out", str(out)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert "faults (0):" in lines
    assert "placed:     green_leg" in lines
    assert any(line.startswith("outcome:    completed   constraint violations: 0") for line in lines)
    assert f"report:     {out}  (timeline.png, transcript.txt, summary.json, run.rrd: hrc view {out})" in lines
    assert (out / "run.rrd").stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] and summary["order"] == ["green_leg"] and summary["faults"] == []


def test_a_run_that_does_not_complete_exits_1_and_json_says_why(tmp_path, capsys):
    scenario = one_leaf_scenario(tmp_path, "max_sim_s: 2\n")
    assert main(["run", str(scenario), "--json", "--out", str(tmp_path / "report")]) == 1
    summary = json.loads(capsys.readouterr().out)   # --json: the summary and nothing else on stdout
    assert summary["constraint_violations"] == 0 and summary["order"] == []
    assert not summary["completed"] and summary["placed"] == []
    assert summary["outcome"] == "stopped: not done after 2 simulated seconds (max_sim_s)"
