"""A campaign's progress on stderr: runs done / total, outcomes so far, runs per hour and the time left.

On a terminal a live line (rich) stays at the bottom and each finished
run is printed above it; anywhere else (a pipe, a CI log) one plain line
per finished run carries the same figures.  Never on stdout, which
carries the table or the ``--json`` result.
"""

from __future__ import annotations

import sys
import time
from collections import Counter

from .campaign_judge import OUTCOMES, RunRecord


class CampaignProgress:
    """``total`` runs of which ``done`` were finished before (a resumed campaign)."""

    def __init__(self, total: int, done: int = 0, stream=None, clock=time.monotonic, live: bool | None = None) -> None:
        self.stream = stream or sys.stderr
        self.total = total
        self.done = done
        self.this_session = 0
        self.outcomes: Counter = Counter()
        self.clock = clock
        self.started = clock()
        self.live = _is_terminal(self.stream) if live is None else live
        self._bar = None

    def __enter__(self) -> "CampaignProgress":
        if self.live:
            self._start_bar()
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None

    def note(self, text: str) -> None:
        """A line of its own (the campaign's start, an interruption)."""
        if self._bar is not None:
            self._bar.console.print(text, highlight=False, markup=False)
        else:
            print(text, file=self.stream, flush=True)

    def finished(self, record: RunRecord) -> None:
        self.done += 1
        self.this_session += 1
        self.outcomes[record.outcome] += 1
        line = run_line(record, self.done, self.total)
        if self._bar is not None:
            self._bar.console.print(line, highlight=False, markup=False)
            self._bar.update(self._task, completed=self.done, status=self.status())
        else:
            print(f"{line}  | {self.status()}", file=self.stream, flush=True)

    def already(self, records: list[RunRecord]) -> None:
        """Runs a resumed campaign finished before: counted in the outcomes, not in the rate."""
        self.outcomes.update(r.outcome for r in records)

    # -- the figures --------------------------------------------------------

    def runs_per_hour(self) -> float | None:
        elapsed = self.clock() - self.started
        return self.this_session * 3600.0 / elapsed if self.this_session and elapsed > 0 else None

    def eta_s(self) -> float | None:
        rate = self.runs_per_hour()
        return (self.total - self.done) * 3600.0 / rate if rate else None

    def status(self) -> str:
        outcomes = ", ".join(f"{k.replace('_', ' ')} {self.outcomes[k]}" for k in OUTCOMES if self.outcomes[k]) or "none yet"
        rate, eta = self.runs_per_hour(), self.eta_s()
        speed = f"{rate:.1f} runs/h" if rate else "- runs/h"
        left = f"ETA {_clock(eta)}" if eta is not None else "ETA -"
        return f"{self.done}/{self.total} done; {outcomes}; {speed}; {left}"

    def _start_bar(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn

        console = Console(file=self.stream, force_terminal=True)
        self._bar = Progress(TextColumn("campaign"), BarColumn(), TextColumn("{task.fields[status]}"),
                             console=console, transient=False, refresh_per_second=2)
        self._task = self._bar.add_task("campaign", total=self.total, completed=self.done, status=self.status())
        self._bar.start()


def run_line(record: RunRecord, done: int, total: int) -> str:
    extra = f"  {record.reason}" if record.reason else ""
    if record.constraint_violations:
        extra += f"  {record.constraint_violations} violation(s): {record.violation_details[0]}"
    if record.lost_parts or record.placed_twice:
        extra += f"  lost {record.lost_parts}, placed twice {record.placed_twice}"
    if record.attempts > 1:
        extra += f"  (attempt {record.attempts}: its worker was lost before)"
    return (f"[{done:3d}/{total}] run {record.index:3d}  {record.outcome:<15} {record.wall_s:6.1f} s wall "
            f"{record.sim_s:6.1f} s sim  faults: {', '.join(record.faults)}{extra}")


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
