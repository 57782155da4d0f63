"""Every node of a tree at one moment: its level, potential and state, depth first (what a recorder draws)."""

from __future__ import annotations

#: what a leaf or a goal node is doing, in the words the recording uses
STATES = ("waiting", "running", "paused", "done", "given up")


def node_levels(root) -> list[list]:
    """``[name, kind, depth, level, potential, state]`` for every node, depth first."""
    found = []

    def visit(node, depth: int) -> None:
        found.append([node.name, node.kind, depth, round(float(node.activation_level), 4),
                      round(float(node.activation_potential), 4), state_of(node)])
        for child in node.children:
            visit(child, depth + 1)

    visit(root, 0)
    return found


def state_of(node) -> str:
    if getattr(node, "given_up", False) and not node.done:
        return "given up"
    if node.done:
        return "done"
    if node.kind == "leaf":
        return "paused" if node.paused else "running" if node.active else "waiting"
    running = node.running_leaf()
    return "waiting" if running is None else "paused" if running.paused else "running"
