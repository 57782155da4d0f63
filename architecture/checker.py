"""An independent check of a run against the tree's constraints.

It reads only the tree's validated description and the sequence of leaf
events (``started``, ``done``, ``reset``) as recorded on the bus, never the
spreading code's own state, so a bug there cannot hide itself.
"""

from __future__ import annotations

from dataclasses import dataclass

from .loader import LEAF_TYPE, NodeSpec


@dataclass(frozen=True)
class LeafEvent:
    leaf: str
    event: str  # started | done | reset
    robot: str = ""  # which robot's arm, in a team; one robot: ""


def is_complete(spec: NodeSpec, done: set[str]) -> bool:
    if spec.type == LEAF_TYPE:
        return spec.name in done
    results = [is_complete(child, done) for child in spec.children]
    return any(results) if spec.type == "OR" else all(results)


def check_run(root: NodeSpec, events: list[LeafEvent], claimed_done: bool | None = None) -> list[str]:
    """Every way the events break THEN order, OR exclusivity, AND
    completeness or the one-arm rule; an empty list means none."""
    violations: list[str] = []
    done: set[str] = set()
    running: dict[str, str] = {}  # robot -> the leaf holding its arm
    for event in events:
        if event.event == "started":
            if event.robot in running:
                violations.append(f"{event.leaf} started while {running[event.robot]} still held the arm")
            if event.leaf in running.values():
                violations.append(f"{event.leaf} started by a second robot while it ran")
            if event.leaf in done:
                violations.append(f"{event.leaf} started again after it was done")
            violations.extend(_then_order(root, event.leaf, done))
            running[event.robot] = event.leaf
        elif event.event in ("done", "reset"):
            if event.event == "done":
                if event.leaf in done:
                    violations.append(f"{event.leaf} done twice")
                done.add(event.leaf)
            if running.get(event.robot) == event.leaf:
                del running[event.robot]
    violations.extend(_or_exclusive(root, done))
    if claimed_done is not None and claimed_done != is_complete(root, done):
        violations.append(f"run claims done={claimed_done} but the completed leaves make it {not claimed_done}")
    return violations


def _then_order(spec: NodeSpec, leaf: str, done: set[str]) -> list[str]:
    """A leaf under THEN child k may start only once children 1..k-1 are complete."""
    found: list[str] = []
    if spec.type == LEAF_TYPE:
        return found
    for index, child in enumerate(spec.children):
        if leaf in {l.name for l in child.leaves()}:
            if spec.type == "THEN":
                for earlier in spec.children[:index]:
                    if not is_complete(earlier, done):
                        found.append(f"{leaf} started before {earlier.name} was complete (THEN {spec.name})")
            found.extend(_then_order(child, leaf, done))
    return found


def _or_exclusive(spec: NodeSpec, done: set[str]) -> list[str]:
    found: list[str] = []
    if spec.type == LEAF_TYPE:
        return found
    if spec.type == "OR":
        branches = [child.name for child in spec.children if any(l.name in done for l in child.leaves())]
        if len(branches) > 1:
            found.append(f"OR {spec.name} has work done in {len(branches)} branches: {', '.join(branches)}")
    for child in spec.children:
        found.extend(_or_exclusive(child, done))
    return found


def events_from_messages(messages) -> list[LeafEvent]:
    """Leaf events from the bus record (``<leaf>/state`` messages)."""
    return [
        LeafEvent(m.payload["node"], m.payload["event"], m.payload.get("robot") or "")
        for m in messages
        if m.topic.endswith("/state") and m.payload.get("event") in ("started", "done", "reset")
    ]
