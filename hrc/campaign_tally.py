"""A campaign's counts: totals, the same by fault type, the faults drawn beside those the robot reported, and the table."""

from __future__ import annotations

from .campaign_draw import FAULTS, TAKEN_AWAY
from .campaign_judge import (COMPLETED, CRASH, DIALOGUE_FAILED, GAVE_UP, HANG, NOT_AS_DRAWN, NOT_DONE, WORKER_LOST,
                             RunRecord)

#: the rows by fault type, in this order first; any other type the robot reported (e.g. failure) follows
FAULT_ROWS = (*FAULTS, TAKEN_AWAY, "none")
#: count -> the outcome it counts
OUTCOME_COUNTS = {"completed": COMPLETED, "gave_up": GAVE_UP, "not_as_drawn": NOT_AS_DRAWN, "not_done": NOT_DONE,
                  "dialogue_failures": DIALOGUE_FAILED, "hangs": HANG, "crashes": CRASH, "workers_lost": WORKER_LOST}
#: the table's columns: (key, heading)
COLUMNS = (("runs", "runs"), ("completed", "completed"), ("gave_up", "gave up"), ("not_as_drawn", "not as drawn"),
           ("not_done", "not done"), ("dialogue_failures", "dialogue failed"),
           ("constraint_violations", "violations"), ("lost_parts", "lost/twice"), ("double_claims", "2 robots"),
           ("hangs", "hangs"),
           ("crashes", "crashes"), ("drawn", "drawn"), ("owed", "owed"), ("reported", "reported"),
           ("not_fired", "not fired"))


def counts(rows: list[RunRecord], kind: str | None = None) -> dict:
    """Outcomes of ``rows``; with ``kind``, how often that fault was drawn, reported and drawn but not fired."""
    result = {"runs": len(rows)}
    result.update({key: sum(r.outcome == outcome for r in rows) for key, outcome in OUTCOME_COUNTS.items()})
    result["constraint_violations"] = sum(r.constraint_violations for r in rows)
    result["lost_parts"] = sum(len(r.lost_parts) + len(r.placed_twice) for r in rows)
    result["double_claims"] = sum(r.double_claims for r in rows)
    for key, per_run in (("drawn", "drawn_counts"), ("owed", "owed"), ("reported", "reported"), ("not_fired", "not_fired")):
        result[key] = sum((getattr(r, per_run).get(kind, 0) if kind else sum(getattr(r, per_run).values()))
                          for r in rows)
    return result


def fault_rows(records: list[RunRecord]) -> list[str]:
    reported = sorted({kind for r in records for kind in r.reported} - set(FAULT_ROWS))
    return [*FAULT_ROWS, *reported]


def tally(records: list[RunRecord]) -> dict:
    """Totals, the same counts by fault type (a run counts under every type it drew or reported), and every run."""
    by_fault = {}
    for kind in fault_rows(records):
        rows = [r for r in records if kind in r.faults or kind in r.reported]
        if rows:
            by_fault[kind] = counts(rows, kind)
    return {"totals": counts(records), "by_fault": by_fault,
            "gave_up_reasons": sorted({r.reason for r in records if r.outcome == GAVE_UP}),
            "runs": [r.to_json() for r in records]}


def format_table(result: dict) -> str:
    """The final table: one row of totals, then one per fault type."""
    widths = [max(len(head), 4) + 2 for _, head in COLUMNS]
    lines = [f"{'':<13}" + "".join(f"{head:>{w}}" for (_, head), w in zip(COLUMNS, widths))]
    rows = [("all runs", result["totals"])] + list(result["by_fault"].items())
    for name, row in rows:
        lines.append(f"{name:<13}" + "".join(f"{row.get(key, 0):>{w}}" for (key, _), w in zip(COLUMNS, widths)))
    lines.append("(a run counts under every fault type it drew or the robot reported; drawn, owed and reported "
                 "count faults, not runs: owed is what the drawn faults called for, given how far the robot got)")
    for reason in result["gave_up_reasons"]:
        lines.append(f"gave up: {reason}")
    return "\n".join(lines)
