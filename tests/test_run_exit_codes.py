"""``hrc run``'s exit status: 0 clean, 1 not, 2 bad input, 3 the scenario's expect not met (with or without --json),
so a CI replay of a scenario catches a regression by its exit code."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hrc.cli import build_parser
from hrc.commands.run import EXIT_NOT_AS_EXPECTED, exit_code

ROOT = Path(__file__).resolve().parents[1]


def summary(met=None, completed=True, violations=0, failures=()):
    expected = {"checked": met is not None, "met": bool(met), "differences": [] if met else ["placed: ..."]}
    return {"completed": completed, "constraint_violations": violations, "failures": list(failures),
            "expected": expected}


def test_the_exit_status_says_what_the_run_came_to():
    assert exit_code(summary()) == 0 and exit_code(summary(met=True)) == 0
    assert exit_code(summary(met=False)) == EXIT_NOT_AS_EXPECTED == 3
    assert exit_code(summary(met=False, completed=False)) == 3     # the expectation is what the scenario asked
    assert exit_code(summary(completed=False)) == 1
    assert exit_code(summary(violations=1)) == 1 and exit_code(summary(failures=["x"])) == 1


def test_help_documents_the_exit_status(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "3 the scenario's expect was not met" in text


@pytest.mark.slow
def test_an_unmet_expectation_exits_3_with_and_without_json(tmp_path):
    """The green leg alone, no fault, but the scenario expects a drop that never comes."""
    tree = tmp_path / "tree.yaml"
    tree.write_text("name: one\nroot: {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}\n")
    scenario = tmp_path / "unmet.yaml"
    scenario.write_text(f"name: unmet\ntree: {tree}\nscene: {ROOT / 'sim/scenes/eket.yaml'}\n"
                        "expect:\n  faults: [[green_leg, dropped, human_finish]]\n  placed: [green_leg]\n")
    for flags in (["--json"], []):
        out = tmp_path / f"report{len(flags)}"
        done = subprocess.run([sys.executable, "-m", "hrc.cli", "run", str(scenario), "--no-record", "--out", str(out),
                               *flags], capture_output=True, text=True, timeout=900)
        assert done.returncode == 3, done.stderr[-2000:]
        if flags:
            assert json.loads(done.stdout)["expected"]["met"] is False
        else:
            assert "expected:   NOT met: faults: expected" in done.stdout
