"""docs/distributed.png: the three processes of a Zenoh run and the topics between them, drawn from
:mod:`hrc.topics` (so the picture cannot drift from the code).

    python -m hrc.topology docs/distributed.png
"""

from __future__ import annotations

import sys
from pathlib import Path

from architecture.display import save_figure

from .topics import BUS, DIALOGUE, RECORDER, ROBOT, TOPICS, TREE

BOXES = {  # name: (x, y, what it holds)
    TREE: (0.5, 0.80, "task tree (THEN/AND/OR)\nowns the run's clock\nrecorder (run.rrd) and report\nZenoh hub (listens)"),
    ROBOT: (0.16, 0.25, "PR2 world (PyBullet)\ncameras + fault monitors\nPickAndPlace behaviours\nsimulated human"),
    DIALOGUE: (0.84, 0.25, "dialogue manager\nrecogniser (speech embedding)\nvoice (espeak-ng)\nmicrophone or replayed WAVs"),
}
#: where each arrow's label sits (x, y, topics per line), and how much the arrow bends
PLACES = {(TREE, ROBOT): (0.13, 0.56, 3, 0.18), (ROBOT, TREE): (0.37, 0.43, 2, 0.18), (TREE, DIALOGUE): (0.87, 0.56, 3, -0.18),
          (DIALOGUE, TREE): (0.63, 0.43, 2, -0.18), (DIALOGUE, ROBOT): (0.5, 0.2, 3, 0.0), (ROBOT, DIALOGUE): (0.5, 0.3, 3, 0.0)}
COLOURS = {TREE: "#4e79a7", ROBOT: "#59a14f", DIALOGUE: "#f28e2b"}


def flows() -> dict[tuple[str, str], list[str]]:
    """(publisher, listener) -> the topics between them; the recorder listens in the tree's process."""
    found: dict[tuple[str, str], list[str]] = {}
    for topic in TOPICS:
        if topic.role == BUS:
            continue  # local to each node, never sent
        for listener in topic.listeners:
            node = TREE if listener == RECORDER else listener
            if node != topic.role:
                label = topic.key.replace("*", "<node>", 1) if topic.key.startswith("*") else topic.key
                label += " (media)" if topic.media else ""
                entries = found.setdefault((topic.role, node), [])
                if label not in entries:
                    entries.append(label)
    return found


def _label(topics: list[str], per_line: int = 3) -> str:
    return "\n".join("   ".join(topics[i:i + per_line]) for i in range(0, len(topics), per_line))


def draw_topology(out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    fig, ax = plt.subplots(figsize=(13, 8.5))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    for name, (x, y, text) in BOXES.items():
        ax.add_patch(FancyBboxPatch((x - 0.13, y - 0.09), 0.26, 0.18, boxstyle="round,pad=0.01", fc=COLOURS[name], alpha=0.18,
                                    ec=COLOURS[name], lw=2))
        ax.text(x, y + 0.06, f"hrc node {name}", ha="center", fontsize=12, weight="bold", color=COLOURS[name])
        ax.text(x, y - 0.025, text, ha="center", va="center", fontsize=8.5)
    for (start, end), topics in flows().items():
        if (start, end) not in PLACES:
            continue  # a team's world and robot controllers: not in the picture of a one-robot run
        (x0, y0, _), (x1, y1, _) = BOXES[start], BOXES[end]
        x, y, per_line, bend = PLACES[(start, end)]
        ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), connectionstyle=f"arc3,rad={bend}", arrowstyle="-|>",
                                     mutation_scale=16, shrinkA=70, shrinkB=70, color=COLOURS[start], lw=1.6))
        ax.text(x, y, _label(topics, per_line), ha="center", va="center", fontsize=7.5,
                color=COLOURS[start], bbox={"fc": "white", "ec": "none", "alpha": 0.85})
    ax.text(0.5, 0.985, "one run over Zenoh: every key under hrc/<run_id>/ (media under hrc/<run_id>/@media/), every "
            "message signed with the run's key; drawn from hrc/topics.py", ha="center", va="top", fontsize=10)
    ax.text(0.5, 0.015, "lock-step: the tree advances the clock, the robot steps physics to it and the dialogue releases "
            "what it has said by then; each answers <role>/ready before the next cycle.\nliveliness tokens "
            "hrc/<run_id>/alive/<role>/<bus>, each proved by a hello signed over a nonce: a process that dies is noticed at once "
            "(robot lost -> the run ends; dialogue "
            "lost -> asked again or fallback)", ha="center", va="bottom", fontsize=8.5, color="#333333")
    try:
        save_figure(fig, Path(out), dpi=110)
    finally:
        plt.close(fig)
    return Path(out)


if __name__ == "__main__":
    print(draw_topology(sys.argv[1] if len(sys.argv) > 1 else "docs/distributed.png"))
