"""timeline.png: the tree's leaves over simulated time, with each fault,
the dialogue it started and the resolution it ended in."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from architecture.display import save_figure

RESOLUTION_COLOURS = {"human_finish": "#e15759", "robot_finish": "#4e79a7", "collab_finish": "#59a14f", "robot_retry": "#f28e2b"}


@dataclass
class Span:
    leaf: str
    start: float
    end: float
    outcome: str  # done | reset | running
    robot: str = ""  # which robot ran the attempt, in a team


def spans_from(messages, end_t: float) -> list[Span]:
    """Each attempt of each leaf, from its start to its done or reset."""
    spans: list[Span] = []
    open_spans: dict[str, tuple[float, str]] = {}
    for m in messages:
        if m.topic.endswith("/state"):
            leaf, event = m.payload["node"], m.payload["event"]
            if event == "started":
                open_spans[leaf] = (m.sim_t, m.payload.get("robot") or "")
            elif event in ("done", "reset") and leaf in open_spans:
                start, robot = open_spans.pop(leaf)
                spans.append(Span(leaf, start, m.sim_t, event, robot))
    return spans + [Span(leaf, start, end_t, "running", robot) for leaf, (start, robot) in open_spans.items()]


def draw_timeline(messages, leaves: list[str], out: str | Path, title: str = "", end_t: float | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    out = Path(out)
    end_t = end_t if end_t is not None else (messages[-1].sim_t if messages else 0.0)
    from .analysis import faults_from

    spans = spans_from(messages, end_t)
    rows = {leaf: i for i, leaf in enumerate(leaves)}
    fig, ax = plt.subplots(figsize=(12, 0.75 * len(leaves) + 2.2))
    for span in spans:
        y = rows.get(span.leaf)
        if y is None:
            continue
        colour = {"done": "#bab0ac", "reset": "#ffffff", "running": "#d4d4d4"}[span.outcome]
        ax.barh(y, span.end - span.start, left=span.start, height=0.5, color=colour, edgecolor="#555555",
                hatch="//" if span.outcome == "reset" else None)
        if span.outcome == "done":
            ax.plot(span.end, y, marker="D", color="#333333", ms=5)
        if span.robot:  # a team: which robot ran this attempt
            ax.annotate(f"robot {span.robot}", (span.start + 0.2, y + 0.08), fontsize=7, color="#333333")
    for fault in faults_from(messages, end_t):
        y = rows.get(fault["node"])
        if y is None:
            continue
        start, end = fault["sim_t"], fault["resolved_sim_t"]
        colour = RESOLUTION_COLOURS.get(fault["resolution"], "#000000")
        ax.barh(y + 0.33, max(end - start, 0.15), left=start, height=0.16, color=colour)
        ax.plot(start, y, marker="v", color=colour, ms=9, markeredgecolor="black")
        ax.annotate(f"{fault['issue']} → {fault['resolution']}", (start, y + 0.42), fontsize=8,
                    xytext=(0, -9), textcoords="offset points", color="#222222", va="top")
    ax.set_yticks(range(len(leaves)), leaves)
    ax.set_ylim(len(leaves) - 0.2, -0.6)  # first leaf on top, room for the last one's labels
    ax.set_xlabel("simulated time (s)")
    ax.set_xlim(0, max(end_t, 1.0) * 1.02)
    ax.set_title(title or "run timeline")
    ax.grid(axis="x", alpha=0.3)
    legend = [Patch(fc="#bab0ac", ec="#555555", label="attempt that finished"),
              Patch(fc="#ffffff", ec="#555555", hatch="//", label="attempt reset (robot_retry)")]
    legend += [Patch(fc=c, label=f"dialogue → {r}") for r, c in RESOLUTION_COLOURS.items()]
    ax.legend(handles=legend, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    try:
        save_figure(fig, out, dpi=110)
    finally:
        plt.close(fig)
    return out
