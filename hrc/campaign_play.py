"""One campaign run, start to end: draw it, play it with ``hrc run FILE --json`` in a process of its own, judge it.

The same function plays a run in a thread of this process (``--jobs``)
and in a Ray task (``--ray``), so the two cannot differ.  The run's files
go under the campaign's folder when this machine sees it (one machine, or
a cluster sharing the folder); otherwise the run is drawn again into a
folder of its own here (the draw depends only on (seed, index), so it is
the same run) and only its record travels back.

The run's process is in its own process group, killed with it at the wall
bound (a hang); it also dies with the process that started it (Linux's
parent-death signal), so a Ray worker lost mid-run takes its run along and
the retry starts from nothing.  Each attempt of a run gets its own report
folder (``reports/run_007``, then ``reports/run_007.2``) and leaves a
``workers/run_007.<pid>`` file naming the process that played it.

A run draws no ``timeline.png`` (``hrc run --no-timeline``: importing
matplotlib and drawing was about a tenth of a run's CPU); a run that fails
gets its picture afterwards, drawn here from its ``events.jsonl``, so the
failing runs a person looks at have it.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .campaign_draw import PARTS, draw_scenario
from .campaign_team import draw_team_scenario
from .campaign_judge import CRASH, HANG, RunRecord, judge, new_record

#: past the scenario's own max_wall_s (1800 s by default), so that a run slowed by a loaded machine stops itself
#: (not done, a declared outcome) and only a run that cannot stop counts as a hang
DEFAULT_WALL_BOUND_S = 2000.0
PR_SET_PDEATHSIG = 1
#: how a campaign plays each run: no recording, no timeline (drawn afterwards for a failing run)
PLAY_FLAGS = ("--json", "--no-record", "--no-timeline")


def _prctl():
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):   # not Linux: a run outlives a lost worker until its wall bound
        return None


#: looked up before any fork: the child between fork and exec should only call it
_PRCTL = _prctl()


@dataclass(frozen=True)
class RunPlan:
    """What every run of one campaign shares (small and picklable: it travels to Ray workers)."""

    seed: int
    out: str                       # the campaign's folder, absolute
    wall_bound_s: float = DEFAULT_WALL_BOUND_S
    parts: tuple[str, ...] = PARTS
    #: two robots across the table (hrc.campaign_team) instead of one
    team: bool = False

    def scenario_path(self, index: int) -> Path:
        return Path(self.out) / "scenarios" / f"run_{index:03d}.yaml"


def play_run(plan: RunPlan, index: int, started: Callable[[subprocess.Popen], None] = lambda p: None,
             finished: Callable[[subprocess.Popen], None] = lambda p: None) -> RunRecord:
    """Run ``index`` of the campaign ``plan``: drawn, played under the wall bound, judged."""
    out = Path(plan.out)
    if not out.is_dir():                                  # a cluster node that does not share the folder
        out = Path(tempfile.mkdtemp(prefix=f"hrc-campaign-{plan.seed}-{index}-"))
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    path, draw = (draw_team_scenario if plan.team else draw_scenario)(plan.seed, index, out / "scenarios", plan.parts)
    record = new_record(index, str(path), draw)
    report = _fresh(out / "reports" / path.stem)
    record.report = str(report)
    record.attempts = _note_worker(out, path.stem)
    began = time.perf_counter()
    code, stdout, stderr = _play(path, report, plan.wall_bound_s, started, finished)
    record.wall_s = round(time.perf_counter() - began, 1)
    if code is None:
        record.outcome, record.reason = HANG, f"still running after {plan.wall_bound_s:.0f} s wall; killed"
        return record
    try:
        summary = json.loads(stdout)
    except ValueError:
        last = (stderr.strip().splitlines() or [f"exit {code}, no summary"])[-1]
        record.outcome, record.reason = CRASH, f"exit {code}: {last[:300]}"
        return record
    judge(record, summary, draw)
    if record.failing:
        _draw_timeline(path, report, summary)
    return record


def _draw_timeline(scenario: Path, report: Path, summary: dict) -> None:
    """The failing run's timeline.png, as ``hrc run`` would have drawn it, from its events."""
    from architecture.loader import load_tree_spec

    from .analysis import read_events
    from .finish import draw_run_timeline
    from .scenario import load_scenario

    events = report / "events.jsonl"
    if not events.is_file():
        return
    leaves = [leaf.name for leaf in load_tree_spec(load_scenario(scenario).tree).root.leaves()]
    draw_run_timeline(read_events(events), leaves, summary.get("scenario", scenario.stem), bool(summary.get("completed")),
                      report / "timeline.png", end_t=summary.get("sim_s"))


def _fresh(report: Path) -> Path:
    """The run's report folder, or the next free one if an earlier attempt left its own."""
    candidate, attempt = report, 1
    while candidate.exists():
        attempt += 1
        candidate = report.with_name(f"{report.name}.{attempt}")
    return candidate


def _note_worker(out: Path, name: str) -> int:
    """Leave ``workers/<run>.<pid>``; how many attempts of this run have left one (this one included)."""
    workers = out / "workers"
    workers.mkdir(exist_ok=True)
    (workers / f"{name}.{os.getpid()}").write_text(f"{os.getpid()}\n")
    return len(list(workers.glob(f"{name}.*")))


def _play(scenario: Path, report: Path, bound_s: float, started, finished) -> tuple[int | None, str, str]:
    """``hrc run SCENARIO --json`` in its own process group; exit code None if it outlived the wall bound."""
    command = [sys.executable, "-m", "hrc.cli", "run", str(scenario), *PLAY_FLAGS, "--out", str(report)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=_die_with_parent)
    started(process)
    try:
        out, err = process.communicate(timeout=bound_s)
        return process.returncode, out, err
    except subprocess.TimeoutExpired:
        kill_group(process)
        out, err = process.communicate(timeout=30)
        return None, out, err
    finally:
        finished(process)


def _die_with_parent() -> None:
    """In the child before exec: SIGKILL when the thread that started it ends (so when its process dies)."""
    if _PRCTL is not None:
        _PRCTL(PR_SET_PDEATHSIG, signal.SIGKILL)


def kill_group(process: subprocess.Popen) -> None:
    """The run and its decoder workers."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
