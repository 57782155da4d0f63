"""Draw a dialogue machine with matplotlib: no graphviz on the machine.

States are boxes laid out in columns by their distance from the initial
state; an arrow labelled by its trigger joins each transition's ends; a
final state shows its resolution; each question box says how many tries
it allows before the fallback state (dashed border when nothing else leads
there), so the picture is the whole machine without a tangle of arrows.
Below the machine: what repeat and wait do in every question, and the
dialogue's own intents with their phrases.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyBboxPatch  # noqa: E402

from kit.errors import InputError  # noqa: E402
from kit.outputs import write_atomically  # noqa: E402
from dialogue.answers import REPEAT, WAIT  # noqa: E402
from dialogue.config import NEXT, DialogueConfig  # noqa: E402

FORMATS = (".png", ".svg")
RESOLUTION_COLOURS = {
    "human_finish": "#c7e9c0",
    "robot_finish": "#c6dbef",
    "collab_finish": "#dadaeb",
    "robot_retry": "#fdd0a2",
}
QUESTION_COLOUR = "#f7f7f7"
RELAY_COLOUR = "#fff7bc"
COLUMN_STEP, ROW_STEP = 4.6, 2.5
BOX_W, BOX_H = 3.6, 1.9


def layout(config: DialogueConfig) -> dict[str, tuple[float, float]]:
    """Centre of each state's box: column = hops from the initial state, fallback last."""
    depth = {config.initial: 0}
    frontier = [config.initial]
    while frontier:
        state = frontier.pop(0)
        for transition in config.outgoing(state):
            if transition.dest not in depth:
                depth[transition.dest] = depth[state] + 1
                frontier.append(transition.dest)
    fallback = config.retry.fallback
    if fallback not in depth or (depth[fallback] > 0 and _only_reached_by_retry(config, fallback)):
        depth[fallback] = max(depth.values()) + 1
    columns: dict[int, list[str]] = {}
    for state in config.states:
        columns.setdefault(depth.get(state, max(depth.values()) + 1), []).append(state)
    tallest = max(len(states) for states in columns.values())
    centres = {}
    for column, states in columns.items():
        top = (tallest - len(states)) * ROW_STEP / 2
        for row, state in enumerate(states):
            centres[state] = (column * COLUMN_STEP, -(top + row * ROW_STEP))
    return centres


def _only_reached_by_retry(config: DialogueConfig, state: str) -> bool:
    return not any(t.dest == state for t in config.transitions)


def _box_text(config: DialogueConfig, state: str) -> str:
    lines = textwrap.wrap(f'"{config.states[state].say}"', 40)
    if len(lines) > 4:
        lines = lines[:4]
        lines[-1] = lines[-1][:36] + ' ..."'
    return "\n".join(lines)


def _draw_box(ax, config: DialogueConfig, state: str, centre: tuple[float, float]):
    x, y = centre
    final = config.is_final(state)
    colour = RESOLUTION_COLOURS[config.states[state].resolution] if final else QUESTION_COLOUR if config.listens(state) else RELAY_COLOUR
    box = FancyBboxPatch(
        (x - BOX_W / 2, y - BOX_H / 2), BOX_W, BOX_H, boxstyle="round,pad=0.05,rounding_size=0.15",
        facecolor=colour, edgecolor="black", linewidth=2.2 if state == config.initial else 1.2,
        linestyle="--" if state == config.retry.fallback and _only_reached_by_retry(config, state) else "-",
    )
    ax.add_patch(box)
    title = state + ("  (start)" if state == config.initial else "")
    ax.text(x, y + BOX_H / 2 - 0.25, title, ha="center", va="center", fontsize=10, fontweight="bold")
    ax.text(x, y - 0.05, _box_text(config, state), ha="center", va="center", fontsize=7.5, style="italic")
    if final:
        ax.text(x, y - BOX_H / 2 + 0.22, f"resolution: {config.states[state].resolution}", ha="center", va="center",
                fontsize=9, fontweight="bold", color="#08306b")
    elif config.listens(state):
        ax.text(x, y - BOX_H / 2 + 0.22, f"no answer: ask again ({config.retry.max_tries} tries), then {config.retry.fallback}",
                ha="center", va="center", fontsize=7.5, color="dimgrey")
    return box


def _arrow(ax, start_box, end_box, start, end, label: str) -> None:
    rad = 0.0 if end[0] > start[0] else 0.35
    ax.annotate(
        "", xy=end, xytext=start,
        arrowprops=dict(arrowstyle="-|>", color="black", linewidth=1.5, patchA=start_box, patchB=end_box, shrinkA=2, shrinkB=2,
                        connectionstyle=f"arc3,rad={rad}", mutation_scale=14),
    )
    dx, dy = end[0] - start[0], end[1] - start[1]
    mid = ((start[0] + end[0]) / 2 + rad * dy / 2, (start[1] + end[1]) / 2 - rad * dx / 2)  # on the arc3 curve
    ax.text(*mid, label, ha="center", va="center", fontsize=9, color="#a50f15", fontweight="bold",
            bbox=dict(boxstyle="round,pad=0.15", facecolor="white", edgecolor="none"))


def draw_dialogue(config: DialogueConfig, out_path: str | Path) -> Path:
    """Write the machine's picture to ``out_path`` (.png or .svg), atomically."""
    out_path = Path(out_path)
    if out_path.suffix.lower() not in FORMATS:
        raise InputError(f"{out_path}: cannot draw to {out_path.suffix or 'a file without a suffix'}; give --out FILE.png or FILE.svg")
    if not out_path.parent.is_dir():
        raise InputError(f"{out_path}: folder {out_path.parent} does not exist; create it or choose another --out")
    fig = _figure(config, layout(config))
    def save(temporary: Path) -> None:
        with plt.rc_context({"svg.fonttype": "none"}):  # SVG text stays text: searchable, selectable
            fig.savefig(temporary, dpi=110, bbox_inches="tight", format=out_path.suffix[1:].lower())

    try:
        write_atomically(out_path, save)
    except OSError as err:
        raise InputError(f"{out_path}: cannot write the picture ({err.strerror or err}); choose another --out") from None
    finally:
        plt.close(fig)
    return out_path


def _notes(config: DialogueConfig) -> list[str]:
    """The lines under the machine: the generated transitions, then the dialogue's own intents."""
    if not any(map(config.listens, config.states)):
        return ["no question: the robot speaks and goes on; nothing waits for an answer"]
    notes = [
        f"not understood / no speech: re-prompt and ask again, up to {config.retry.max_tries} tries per question, "
        f"then '{config.retry.fallback}' ({config.fallback_resolution}); at most {config.max_turns} answers in all",
        f"every question: repeat ({_quoted(config.intents[REPEAT], 3)}) says it again, up to {config.repeat.max} times; "
        f"wait ({_quoted(config.intents[WAIT], 3)}) waits {config.wait.seconds:g} s, then asks again, up to "
        f"{config.wait.max} times; neither is a try",
    ]
    return notes + [f"{name}: {_quoted(phrases, 5)}" for name, phrases in config.own_intents.items()]


def _quoted(phrases: tuple[str, ...], most: int) -> str:
    shown = ", ".join(f'"{p}"' for p in phrases[:most])
    return shown + (", ..." if len(phrases) > most else "")


def _figure(config: DialogueConfig, centres: dict):
    xs = [c[0] for c in centres.values()]
    ys = [c[1] for c in centres.values()]
    width = max(xs) - min(xs) + COLUMN_STEP
    height = max(ys) - min(ys) + ROW_STEP + 1.6
    fig, ax = plt.subplots(figsize=(max(width * 1.1, 7), max(height * 1.1, 4)))
    boxes = {state: _draw_box(ax, config, state, centre) for state, centre in centres.items()}
    loops: dict[str, list[str]] = {}
    for transition in config.transitions:
        label = "(then)" if transition.trigger == NEXT else transition.trigger
        if transition.source == transition.dest:
            loops.setdefault(transition.source, []).append(label)
            continue
        _arrow(ax, boxes[transition.source], boxes[transition.dest], centres[transition.source], centres[transition.dest], label)
    for state, labels in loops.items():
        x, y = centres[state]
        ax.text(x, y + BOX_H / 2 + 0.2, f"{', '.join(labels)}: back to {state}", ha="center", va="center",
                fontsize=9, color="#a50f15", fontweight="bold")
    notes = _notes(config)
    ax.set_title(f"dialogue '{config.issue}': {config.description}", fontsize=12, fontweight="bold")
    for row, note in enumerate(notes):
        ax.text((max(xs) + min(xs)) / 2, min(ys) - BOX_H / 2 - 0.5 - 0.4 * row, note, ha="center", va="center", fontsize=8.5,
                color="dimgrey")
    ax.set_xlim(min(xs) - BOX_W / 2 - 0.3, max(xs) + BOX_W / 2 + 0.3)
    ax.set_ylim(min(ys) - BOX_H / 2 - 0.5 - 0.4 * len(notes), max(ys) + BOX_H / 2 + (0.5 if loops else 0.3))
    ax.set_aspect("equal")
    ax.axis("off")
    return fig
