"""The campaign's picture: outcomes by fault type, one stacked bar per type."""

from __future__ import annotations

from pathlib import Path

from kit.outputs import write_atomically

#: outcome -> (label, colour); the two goal outcomes first, the findings in warm colours
SEGMENTS = {
    "completed": ("completed", "#59a14f"),
    "gave_up": ("gave up (declared)", "#4e79a7"),
    "not_done": ("not done by max_sim_s", "#f28e2b"),
    "dialogue_failures": ("dialogue failed", "#edc948"),
    "hangs": ("hang (wall bound)", "#b07aa1"),
    "crashes": ("crash", "#e15759"),
}


def draw_outcomes(by_fault: dict, path: Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(by_fault)
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * max(len(kinds), 1), 4.2))
    bottoms = [0] * len(kinds)
    for key, (label, colour) in SEGMENTS.items():
        heights = [by_fault[k][key] for k in kinds]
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
    ax.set_ylabel("runs with this fault")
    ax.set_ylim(0, max(bottoms + [1]) * 1.25 + 1)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper right", frameon=False)
    ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    try:
        return write_atomically(Path(path), lambda temporary: fig.savefig(temporary, dpi=110))
    finally:
        plt.close(fig)
