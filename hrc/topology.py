"""docs/distributed.png: the three processes of a Zenoh run and the topics between them.

    python -m hrc.topology docs/distributed.png
"""

from __future__ import annotations

import sys
from pathlib import Path

from architecture.display import save_figure

BOXES = {  # name: (x, y, what it holds)
    "tree": (0.5, 0.80, "task tree (THEN/AND/OR)\nowns the run's clock\nwrites the report\nZenoh hub (listens)"),
    "robot": (0.16, 0.22, "PR2 world (PyBullet)\ncameras + fault monitors\nPickAndPlace behaviours\nsimulated human"),
    "dialogue": (0.84, 0.22, "dialogue manager\nrecogniser (PocketSphinx)\nvoice (espeak-ng)\nmicrophone or replayed WAVs"),
}
ARROWS = [  # from, to, label, bend
    ("tree", "robot", "<node>/command   robot/sense\nclock {t, sense}   run/end", 0.18),
    ("robot", "tree", "<node>/issue   <node>/step\nrobot/ready {potentials}   robot/final", 0.18),
    ("tree", "dialogue", "dialogue (the issue)\nclock {t}   run/end", -0.18),
    ("dialogue", "tree", "<node>/resolution   dialogue/turn\ndialogue/warning   dialogue/ready", -0.18),
    ("dialogue", "robot", "<node>/resolution (the human hears it)", 0.0),
]


def draw_topology(out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    fig, ax = plt.subplots(figsize=(11, 7.2))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    colours = {"tree": "#4e79a7", "robot": "#59a14f", "dialogue": "#f28e2b"}
    for name, (x, y, text) in BOXES.items():
        ax.add_patch(FancyBboxPatch((x - 0.14, y - 0.1), 0.28, 0.2, boxstyle="round,pad=0.01", fc=colours[name], alpha=0.18,
                                    ec=colours[name], lw=2))
        ax.text(x, y + 0.065, f"hrc node {name}", ha="center", fontsize=12, weight="bold", color=colours[name])
        ax.text(x, y - 0.025, text, ha="center", va="center", fontsize=8.5)
    for start, end, label, bend in ARROWS:
        (x0, y0, _), (x1, y1, _) = BOXES[start], BOXES[end]
        arrow = FancyArrowPatch((x0, y0), (x1, y1), connectionstyle=f"arc3,rad={bend}", arrowstyle="-|>", mutation_scale=16,
                                shrinkA=62, shrinkB=62, color=colours[start], lw=1.6)
        ax.add_patch(arrow)
        mx, my = (x0 + x1) / 2, (y0 + y1) / 2
        offset = {("tree", "robot"): (-0.16, 0.03), ("robot", "tree"): (0.02, -0.12), ("tree", "dialogue"): (0.16, 0.03),
                  ("dialogue", "tree"): (-0.02, -0.12), ("dialogue", "robot"): (0, -0.06)}[(start, end)]
        ax.text(mx + offset[0], my + offset[1], label, ha="center", va="center", fontsize=8, color=colours[start],
                bbox={"fc": "white", "ec": "none", "alpha": 0.85})
    ax.text(0.5, 0.985, "one run over Zenoh: every key under hrc/<run_id>/, every message signed with the run's key",
            ha="center", va="top", fontsize=10.5)
    ax.text(0.5, 0.015, "lock-step: the tree advances the clock, the robot steps physics to it and the dialogue releases "
            "what it has said by then; each answers <role>/ready before the next cycle.\nliveliness tokens hrc/<run_id>/alive/<role>: "
            "a process that dies is noticed at once (robot lost -> the run ends; dialogue lost -> asked again or fallback)",
            ha="center", va="bottom", fontsize=8.5, color="#333333")
    try:
        save_figure(fig, Path(out), dpi=110)
    finally:
        plt.close(fig)
    return Path(out)


if __name__ == "__main__":
    print(draw_topology(sys.argv[1] if len(sys.argv) > 1 else "docs/distributed.png"))
