"""Pictures of a tree: text for the terminal, PNG or SVG for people."""

from __future__ import annotations

from pathlib import Path

from kit.errors import InputError
from kit.outputs import write_atomically
from .loader import LEAF_TYPE, NodeSpec

KIND_COLOURS = {"THEN": "#4e79a7", "AND": "#59a14f", "OR": "#f28e2b", LEAF_TYPE: "#e8e8e8"}


def ascii_tree(spec: NodeSpec, states: dict[str, str] | None = None) -> str:
    """The tree as indented text, one node a line, with optional state marks."""
    lines: list[str] = []

    def label(node: NodeSpec) -> str:
        mark = f"  [{states[node.name]}]" if states and node.name in states else ""
        if node.type == LEAF_TYPE:
            return f"{node.behavior}({node.object})  {node.name}{mark}"
        return f"{node.type}  {node.name}{mark}"

    def visit(node: NodeSpec, prefix: str, last: bool, top: bool) -> None:
        branch = "" if top else ("└── " if last else "├── ")
        lines.append(prefix + branch + label(node))
        child_prefix = prefix if top else prefix + ("    " if last else "│   ")
        for i, child in enumerate(node.children):
            visit(child, child_prefix, i == len(node.children) - 1, False)

    visit(spec, "", True, True)
    return "\n".join(lines)


def draw_tree(spec: NodeSpec, out: str | Path, title: str = "") -> Path:
    """Draw the tree top-down with matplotlib (no system program needed)."""
    out = Path(out)
    if out.suffix.lower() not in (".png", ".svg"):
        raise InputError(f"{out}: --out must end in .png or .svg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    positions = _layout(spec)
    depth = max(y for _, y in positions.values()) + 1
    width = max(x for x, _ in positions.values()) + 1
    fig, ax = plt.subplots(figsize=(max(6, 1.9 * width), 1.5 + 1.3 * depth))
    for node in spec.walk():
        x, y = positions[node.name]
        for child in node.children:
            cx, cy = positions[child.name]
            ax.plot([x, cx], [-y - 0.22, -cy + 0.22], color="#888888", lw=1.2, zorder=1)
    for node in spec.walk():
        x, y = positions[node.name]
        text = f"{node.type}\n{node.name}" if node.type != LEAF_TYPE else f"{node.behavior}\n({node.object})"
        colour = KIND_COLOURS.get(node.type, "#cccccc")
        ax.text(x, -y, text, ha="center", va="center", fontsize=9, zorder=2,
                color="white" if node.type != LEAF_TYPE else "black",
                bbox=dict(boxstyle="round,pad=0.4", fc=colour, ec="#333333"))
    ax.set_xlim(-0.8, width - 0.2)
    ax.set_ylim(-depth + 0.4, 0.6)
    ax.axis("off")
    ax.set_title(title or spec.name)
    fig.tight_layout()
    try:
        save_figure(fig, out)
    finally:
        plt.close(fig)
    return out


def _layout(spec: NodeSpec) -> dict[str, tuple[float, int]]:
    """Leaves spread left to right; a goal node sits above its children's middle."""
    positions: dict[str, tuple[float, int]] = {}
    next_x = [0.0]

    def place(node: NodeSpec, depth: int) -> float:
        if not node.children:
            x = next_x[0]
            next_x[0] += 1.0
        else:
            xs = [place(child, depth + 1) for child in node.children]
            x = (xs[0] + xs[-1]) / 2
        positions[node.name] = (x, depth)
        return x

    place(spec, 0)
    return positions


def save_figure(fig, out: Path, dpi: int = 120) -> None:
    """Write a matplotlib figure under a temporary name, then rename it:
    never a half-written picture, and one clear line if it cannot be written."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(out, lambda temporary: fig.savefig(temporary, dpi=dpi))
    except OSError as err:
        raise InputError(f"{out}: cannot write the picture ({err.strerror or err}); choose another --out") from None
