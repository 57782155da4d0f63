"""The campaign's picture: outcomes by fault type (one stacked bar per type), and beside it the faults drawn
against those the robot reported, with the drawn ones that never fired as drawn."""

from __future__ import annotations

from pathlib import Path

from kit.outputs import write_atomically

#: outcome -> (label, colour); the two goal outcomes first, the findings in warm colours
SEGMENTS = {
    "completed": ("completed", "#59a14f"),
    "gave_up": ("gave up (declared)", "#4e79a7"),
    "not_as_drawn": ("not as drawn", "#9c755f"),
    "not_done": ("not done by max_sim_s", "#f28e2b"),
    "dialogue_failures": ("dialogue failed", "#edc948"),
    "hangs": ("hang (wall bound)", "#b07aa1"),
    "crashes": ("crash", "#e15759"),
    "workers_lost": ("worker lost (Ray)", "#bab0ac"),
}
#: the second panel: count -> (label, colour)
FAULT_COUNTS = {"owed": ("owed by the draw", "#a0cbe8"), "reported": ("reported by the robot", "#4e79a7"),
                "not_fired": ("owed, not reported", "#e15759")}


def draw_outcomes(by_fault: dict, path: Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(by_fault)
    width = 1.6 + 1.3 * max(len(kinds), 1)
    fig, (outcomes, faults) = plt.subplots(1, 2, figsize=(2 * width, 4.4))
    _outcome_bars(outcomes, by_fault, kinds)
    _fault_bars(faults, by_fault, kinds)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    try:
        return write_atomically(Path(path), lambda temporary: fig.savefig(temporary, dpi=110))
    finally:
        plt.close(fig)


def _outcome_bars(ax, by_fault: dict, kinds: list[str]) -> None:
    bottoms = [0] * len(kinds)
    for key, (label, colour) in SEGMENTS.items():
        heights = [by_fault[k].get(key, 0) for k in kinds]
        if any(heights):
            ax.bar(kinds, heights, bottom=bottoms, color=colour, label=label, edgecolor="white", width=0.6)
            bottoms = [b + h for b, h in zip(bottoms, heights)]
    for x, kind in enumerate(kinds):
        row = by_fault[kind]
        marks = []
        if row["constraint_violations"]:
            marks.append(f"{row['constraint_violations']} violations")
        if row["lost_parts"]:
            marks.append(f"{row['lost_parts']} lost/twice")
        ax.text(x, bottoms[x] + 0.3, "\n".join(marks) or f"{row['runs']}", ha="center", va="bottom", fontsize=8)
    ax.set_ylabel("runs with this fault (drawn or reported)")
    ax.set_ylim(0, max(bottoms + [1]) * 1.25 + 1)
    ax.set_title("outcome of the runs", fontsize=9)
    _tidy(ax)


def _fault_bars(ax, by_fault: dict, kinds: list[str]) -> None:
    step = 0.27     # three bars side by side per fault type
    top = 1
    for n, (key, (label, colour)) in enumerate(FAULT_COUNTS.items()):
        heights = [by_fault[k].get(key, 0) for k in kinds]
        top = max(top, *heights) if heights else top
        ax.bar([x + (n - 1) * step for x in range(len(kinds))], heights, width=step, color=colour, label=label)
    ax.set_xticks(range(len(kinds)), kinds)
    ax.set_ylabel("faults")
    ax.set_ylim(0, top * 1.3 + 1)
    ax.set_title("faults drawn and reported", fontsize=9)
    _tidy(ax)


def _tidy(ax) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))      # counts of runs and faults
    ax.legend(fontsize=7, loc="upper right", frameon=False)
    ax.spines[["top", "right"]].set_visible(False)
    ax.tick_params(axis="x", labelsize=8)
