"""Hostile and broken input for every command, drawn from the schemas: one line and exit 2, or a valid result.

A fixed-seed slice of hrc/fuzzing.py (the long run is ``python -m
benchmarks fuzz --examples 5000``).  Each case runs ``hrc.cli.main`` in
this process, under a time bound, in a scratch folder; the test fails on
a traceback, a hang, an input the schema must refuse that is accepted, a
changed user file, or an exit that is neither 0 nor 2 with one line.  It
turns red, for instance, if a schema field loses its ``allow_inf_nan=False``
(NaN accepted), if kit/schema.py's one-line adapter lets a ValidationError
escape (traceback), or if dialogue/schema.py's prompt check goes (format
specs accepted).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from hrc.fuzzing import ROOT, Case, file_case, flag_case, run_case

def _slice(examples: int):
    return settings(max_examples=examples, derandomize=True, database=None, deadline=None, phases=[Phase.generate],
                    suppress_health_check=list(HealthCheck))


def assert_clean(case) -> None:
    with tempfile.TemporaryDirectory(prefix="hrc-fuzz-") as folder:
        outcome = run_case(case, Path(folder), bound_s=60)
    assert outcome.kind in ("refused", "accepted"), (outcome.kind, case.what, case.argv, outcome.stderr, outcome.detail)


@_slice(45)
@given(st.one_of(file_case(("tree", "scene", "scenario", "faults", "dialogue", "intents")), flag_case()))
def test_every_generated_input_is_refused_in_one_line_or_accepted_as_valid(case):
    assert_clean(case)


@_slice(5)
@given(file_case(("calibration",)))
def test_every_generated_calibration_file_is_refused_in_one_line_or_decodes(case):
    """A valid one decodes a real clip, so fewer of these."""
    assert_clean(case)


def test_the_oracle_tells_silent_accepts_refusals_valid_results_and_tracebacks_apart(tmp_path, monkeypatch):
    """Without this, a runner that called everything 'refused' would pass the slice above."""
    eket = ["tree", "check", str(ROOT / "data/trees/eket.yaml")]
    assert run_case(Case("tree", eket, None, must_refuse=True), tmp_path / "a").kind == "silent_accept"
    assert run_case(Case("tree", eket), tmp_path / "b").kind == "accepted"
    bad = Case("tree", ["tree", "check", "@FILE@"], "root: {type: leaf, name: a, behavior: PickAndPlace, object: x}\n")
    assert run_case(bad, tmp_path / "c").kind == "refused"
    import architecture.loader

    monkeypatch.setattr(architecture.loader, "load", lambda *a, **k: 1 / 0)
    assert run_case(Case("tree", eket), tmp_path / "d").kind == "traceback"


def test_a_refusal_through_the_console_script_is_one_line_and_leaves_the_file_alone(tmp_path):
    path = tmp_path / "t.yaml"
    text = "root: {type: leaf, name: 'g#1', behavior: PickAndPlace, object: green_leg}\n"
    path.write_text(text)
    done = subprocess.run([sys.executable, "-m", "hrc.cli", "tree", "check", str(path)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "root.name" in done.stderr
    assert path.read_text() == text and sorted(p.name for p in tmp_path.iterdir()) == ["t.yaml"]
