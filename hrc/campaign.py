"""The randomized fault campaign: many drawn scenarios through the real stack, and what became of each.

Each run is drawn by :mod:`hrc.campaign_draw` into an ordinary scenario
file and played by ``hrc run FILE --json`` in a process of its own (the
same code path a user runs), under a wall-clock bound: a run past it is
killed and counted as a hang, a run that ends without a summary is a
crash.  A run that finishes is judged from its summary and its final
world, never from the scenario's intent: completed, gave up (with the
reason the robot declared), not done by the simulated-time bound, a
dialogue that broke, constraint violations, parts lost (fallen off the
table without the human taking them) or placed twice.

Every run keeps its scenario file, its answers' audio and its report in
the campaign's folder; the failing ones are listed with the command that
plays them again.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .campaign_draw import Draw, FAULTS, TAKEN_AWAY, draw_scenario
from .scenario import REPO

#: a part whose centre ends below this height (m) has fallen off the table
FLOOR_Z = 0.3
DEFAULT_WALL_BOUND_S = 600.0
#: the outcomes of a run; the first two are the goal, every other one is a finding
COMPLETED, GAVE_UP = "completed", "gave_up"
NOT_DONE, DIALOGUE_FAILED, HANG, CRASH = "not_done", "dialogue_failed", "hang", "crash"
OUTCOMES = (COMPLETED, GAVE_UP, NOT_DONE, DIALOGUE_FAILED, HANG, CRASH)
TOTAL_KEYS = ("runs", "completed", "gave_up", "constraint_violations", "lost_parts", "hangs", "crashes",
              "not_done", "dialogue_failures")
FAULT_ROWS = (*FAULTS, TAKEN_AWAY, "none")


@dataclass
class RunRecord:
    index: int
    scenario: str
    faults: list[str]
    drawn: dict
    outcome: str = CRASH
    reason: str = ""
    constraint_violations: int = 0
    violation_details: list[str] = field(default_factory=list)
    lost_parts: list[str] = field(default_factory=list)
    placed_twice: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    sim_s: float = 0.0
    report: str = ""

    @property
    def failing(self) -> bool:
        return (self.outcome not in (COMPLETED, GAVE_UP) or self.constraint_violations > 0
                or bool(self.lost_parts) or bool(self.placed_twice))

    def to_json(self) -> dict:
        return {**self.__dict__, "failing": self.failing}


class Campaign:
    """``runs`` drawn scenarios seeded ``seed``, ``jobs`` at a time, everything kept under ``out``."""

    def __init__(self, runs: int, seed: int, out: Path, jobs: int = 1, wall_bound_s: float = DEFAULT_WALL_BOUND_S,
                 progress: Callable[[str], None] | None = None) -> None:
        self.runs = runs
        self.seed = seed
        self.out = Path(out)
        self.jobs = jobs
        self.wall_bound_s = wall_bound_s
        self.progress = progress or (lambda line: None)
        self.records: list[RunRecord] = []
        self._playing: set[subprocess.Popen] = set()
        self._stopping = False

    def run(self) -> dict:
        """Every run, or those finished when interrupted (Ctrl-C / SIGTERM): the runs still going are killed
        and left out, and the result says ``interrupted``."""
        (self.out / "scenarios").mkdir(parents=True, exist_ok=True)
        (self.out / "reports").mkdir(exist_ok=True)
        self.progress(f"campaign: {self.runs} runs, seed {self.seed}, {self.jobs} at a time, "
                      f"wall bound {self.wall_bound_s:.0f} s per run, in {self.out}")
        started = time.perf_counter()
        interrupted = not self._play_all()
        self.records.sort(key=lambda r: r.index)
        result = tally(self.records)
        result.update(seed=self.seed, planned_runs=self.runs, interrupted=interrupted,
                      wall_s=round(time.perf_counter() - started, 1))
        result["failing"] = [r.scenario for r in self.records if r.failing]
        self._write(result)
        return result

    def _play_all(self) -> bool:
        """Play the runs ``jobs`` at a time, recording each as it ends; False if interrupted."""
        pool = ThreadPoolExecutor(max_workers=self.jobs)
        try:
            futures = [pool.submit(self._one, index) for index in range(self.runs)]
            for future in as_completed(futures):
                record = future.result()
                if record is None:
                    continue
                self.records.append(record)
                with (self.out / "runs.jsonl").open("a") as log:
                    log.write(json.dumps(record.to_json()) + "\n")
                self.progress(_progress_line(record, len(self.records), self.runs))
            return True
        except KeyboardInterrupt:
            self._stopping = True
            for process in list(self._playing):
                _kill_group(process)
            self.progress(f"campaign: interrupted; {len(self.records)} of {self.runs} runs finished, the rest left out")
            return False
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def _write(self, result: dict) -> None:
        """campaign.json, failing.txt and campaign.png in the campaign's folder."""
        from .campaign_chart import draw_outcomes

        result["chart"] = str(self.out / "campaign.png")
        (self.out / "campaign.json").write_text(json.dumps(result, indent=2))
        (self.out / "failing.txt").write_text("".join(f"hrc run {path}\n" for path in result["failing"]))
        draw_outcomes(result["by_fault"], self.out / "campaign.png",
                      title=f"hrc campaign --runs {len(self.records)} --seed {self.seed}: outcomes by fault type")

    def _one(self, index: int) -> RunRecord | None:
        if self._stopping:
            return None
        path, draw = draw_scenario(self.seed, index, self.out / "scenarios")
        record = RunRecord(index, str(path), draw.fault_types or ["none"], draw.faults)
        report = self.out / "reports" / path.stem
        record.report = str(report)
        started = time.perf_counter()
        code, out, err = self._play(path, report)
        if self._stopping:
            return None
        record.wall_s = round(time.perf_counter() - started, 1)
        if code is None:
            record.outcome, record.reason = HANG, f"still running after {self.wall_bound_s:.0f} s wall; killed"
            return record
        try:
            summary = json.loads(out)
        except ValueError:
            last = (err.strip().splitlines() or [f"exit {code}, no summary"])[-1]
            record.outcome, record.reason = CRASH, f"exit {code}: {last[:300]}"
            return record
        judge(record, summary, draw)
        return record

    def _play(self, scenario: Path, report: Path) -> tuple[int | None, str, str]:
        """``hrc run SCENARIO --json`` in its own process group; exit code None if it outlived the wall bound."""
        command = [sys.executable, "-m", "hrc.cli", "run", str(scenario), "--json", "--no-record", "--out", str(report)]
        process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   start_new_session=True)
        self._playing.add(process)
        try:
            out, err = process.communicate(timeout=self.wall_bound_s)
            return process.returncode, out, err
        except subprocess.TimeoutExpired:
            _kill_group(process)
            out, err = process.communicate(timeout=30)
            return None, out, err
        finally:
            self._playing.discard(process)


def _kill_group(process: subprocess.Popen) -> None:
    """The run and its decoder workers."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def judge(record: RunRecord, summary: dict, draw: Draw) -> None:
    """What a finished run came to, from its summary and final world."""
    record.sim_s = summary.get("sim_s", 0.0)
    record.constraint_violations = summary["constraint_violations"]
    record.violation_details = summary["violation_details"]
    positions = summary.get("part_positions", {})
    record.lost_parts = sorted(p for p, xyz in positions.items() if xyz[2] < FLOOR_Z and p not in draw.taken_away)
    order = summary["order"]
    record.placed_twice = sorted({leaf for leaf in order if order.count(leaf) > 1})
    outcome = summary["outcome"]
    if summary.get("failures"):
        record.outcome, record.reason = DIALOGUE_FAILED, "; ".join(summary["failures"])
    elif summary["completed"]:
        record.outcome = COMPLETED
    elif outcome.startswith("stopped: gave up"):
        record.outcome, record.reason = GAVE_UP, outcome.removeprefix("stopped: ")
    else:
        record.outcome, record.reason = NOT_DONE, outcome.removeprefix("stopped: ")


def tally(records: list[RunRecord]) -> dict:
    """The issue's shape: totals, the same counts by fault type, and every run."""
    def counts(rows: list[RunRecord]) -> dict:
        return {
            "runs": len(rows),
            "completed": sum(r.outcome == COMPLETED for r in rows),
            "gave_up": sum(r.outcome == GAVE_UP for r in rows),
            "constraint_violations": sum(r.constraint_violations for r in rows),
            "lost_parts": sum(len(r.lost_parts) + len(r.placed_twice) for r in rows),
            "hangs": sum(r.outcome == HANG for r in rows),
            "crashes": sum(r.outcome == CRASH for r in rows),
            "not_done": sum(r.outcome == NOT_DONE for r in rows),
            "dialogue_failures": sum(r.outcome == DIALOGUE_FAILED for r in rows),
        }

    by_fault = {kind: counts([r for r in records if kind in r.faults]) for kind in FAULT_ROWS}
    return {"totals": counts(records), "by_fault": {k: v for k, v in by_fault.items() if v["runs"]},
            "gave_up_reasons": sorted({r.reason for r in records if r.outcome == GAVE_UP}),
            "runs": [r.to_json() for r in records]}


def _progress_line(record: RunRecord, done: int, total: int) -> str:
    extra = f"  {record.reason}" if record.reason else ""
    if record.constraint_violations:
        extra += f"  {record.constraint_violations} violation(s): {record.violation_details[0]}"
    if record.lost_parts or record.placed_twice:
        extra += f"  lost {record.lost_parts}, placed twice {record.placed_twice}"
    return (f"[{done:3d}/{total}] run {record.index:3d}  {record.outcome:<15} {record.wall_s:6.1f} s wall "
            f"{record.sim_s:6.1f} s sim  faults: {', '.join(record.faults)}{extra}")


def format_table(result: dict) -> str:
    """The final table: one row of totals, then one per fault type."""
    columns = ("runs", "completed", "gave_up", "not_done", "dialogue_failures", "constraint_violations",
               "lost_parts", "hangs", "crashes")
    heads = ("runs", "completed", "gave up", "not done", "dialogue failed", "violations", "lost/twice", "hangs", "crashes")
    widths = [max(len(h), 4) + 2 for h in heads]
    lines = [f"{'':<13}" + "".join(f"{h:>{w}}" for h, w in zip(heads, widths))]
    rows = [("all runs", result["totals"])] + [(kind, row) for kind, row in result["by_fault"].items()]
    for name, row in rows:
        lines.append(f"{name:<13}" + "".join(f"{row[c]:>{w}}" for c, w in zip(columns, widths)))
    for reason in result["gave_up_reasons"]:
        lines.append(f"gave up: {reason}")
    return "\n".join(lines)
