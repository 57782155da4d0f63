"""How a run ends, in whichever process holds the tree: the tree driven to its end, the
recording closed, the report written from the recorded messages, the summary printed.

Both the in-process run (:mod:`hrc.run`) and the Zenoh tree node (:mod:`hrc.distributed`) end
here, so neither needs the other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from transport.bus import NoAnswer

from .analysis import compare_with_expectations, misheard, sessions_from, summarise
from .parts import TreePart
from .recording import RECORDING_FILE
from .recording.run_recording import RecordingOptions
from .report import Report
from .scenario import Scenario


@dataclass
class RunResult:
    summary: dict
    report: Path
    messages: list = field(default_factory=list)


def drive(tree: TreePart) -> None:
    """Run the tree to its end; a part that stops answering ends the run with that said."""
    try:
        tree.run()
    except NoAnswer as lost:
        tree.end(outcome=f"{lost.peer or 'a part'} lost: {lost}", lost=lost.peer)
        return
    tree.end()


def start_recording(report: Report, options: RecordingOptions, bus, scenario: Scenario):
    """run.rrd in the report, from what arrives on ``bus`` (the bus of the node that writes the report)."""
    from .recording.run_recording import RunRecording

    return RunRecording(report.file(RECORDING_FILE), options, bus, name=f"{scenario.name}: {scenario.tree.name}")


def write_report(report: Report, scenario: Scenario, tree: TreePart, messages, wall_s: float, extra: dict | None = None,
                 timeline: bool = True) -> dict:
    """events.jsonl, the transcript, timeline.png (unless not ``timeline``) and summary.json, all from the messages
    (and ``extra``)."""
    summary = {**summarise(messages, scenario.name, tree.spec.root, wall_s), **(extra or {})}
    report.write_events(messages)
    sessions = sessions_from(messages)
    report.write_transcript(sessions)
    summary["misheard"] = misheard(sessions, scenario.answers)
    if timeline:
        draw_run_timeline(messages, [leaf.name for leaf in tree.spec.root.leaves()], scenario.name, summary["completed"],
                          report.file("timeline.png"), end_t=tree.clock.now)
    summary["report"] = str(report.final)
    summary["expected"] = compare_with_expectations(summary, scenario.expect)
    report.write_json("summary.json", summary)
    return summary


def draw_run_timeline(messages, leaves: list[str], name: str, completed: bool, out: Path, end_t: float | None = None) -> Path:
    """A run's timeline.png (matplotlib is imported here, the first time a picture is drawn)."""
    from .timeline import draw_timeline

    return draw_timeline(messages, leaves, out, title=f"{name}: {'completed' if completed else 'not completed'}", end_t=end_t)


def print_summary(summary: dict) -> None:
    print()
    print(f"faults ({len(summary['faults'])}):")
    for fault in summary["faults"]:
        print(f"  {fault['object']:<11} {fault['issue']:<12} step {fault['step']}  at {fault['sim_t']:7.2f} s  -> {fault['resolution']}")
    print(f"placed:     {', '.join(summary['placed']) or 'nothing'}")
    print(f"outcome:    {summary['outcome']}   constraint violations: {summary['constraint_violations']}")
    for failure in summary["failures"]:
        print(f"FAILED:     {failure}")
    print(f"time:       {summary['sim_s']:.1f} s simulated, {summary['wall_s']:.1f} s wall")
    expected = summary.get("expected", {})
    if expected.get("checked"):
        print(f"expected:   {'met' if expected['met'] else 'NOT met: ' + '; '.join(expected['differences'])}")
    drawn = "timeline.png, " if (Path(summary["report"]) / "timeline.png").exists() else ""
    print(f"report:     {summary['report']}  ({drawn}transcript.txt, summary.json"
          f"{', run.rrd: hrc view ' + summary['report'] if summary.get('recording') else ''})")
