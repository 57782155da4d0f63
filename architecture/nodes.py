"""Goal nodes (THEN, AND, OR) and behaviour leaves.

Each cycle the tree recomputes, from the world, every node's
``activation_potential`` bottom-up and its ``activation_level`` top-down,
then lets the leaf nominated at the root start if its resource is free.

Fixes to the base architecture (see the project notes):
- the root's level is re-injected every cycle, so a long pause does not
  drain activation away;
- THEN looks up its first not-done child every cycle, so a child reset
  after being passed runs again;
- AND passes its whole level to each child instead of 1/n, so an AND of
  any width clears the activation threshold;
- potentials are recomputed every cycle and clamped to finite values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ACTIVATION_THRESHOLD = 0.1
LEVEL_DECAY = 0.98


@dataclass(frozen=True)
class NodeState:
    """The part of a node that ``robot_retry`` must restore exactly."""

    activation_level: float
    activation_potential: float
    active: bool
    done: bool


class Node:
    kind = "node"

    def __init__(self, name: str, children: list["Node"] | None = None) -> None:
        self.name = name
        self.children: list[Node] = list(children or [])
        self.parent: Node | None = None
        for child in self.children:
            child.parent = self
        self.activation_level = 0.0
        self.activation_potential = 0.0
        self.active = False
        self.done = False
        self._leaves: list[Leaf] | None = None

    def state(self) -> NodeState:
        return NodeState(self.activation_level, self.activation_potential, self.active, self.done)

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()

    def leaves(self) -> list["Leaf"]:
        """The leaves below this node; the shape of a tree never changes."""
        if self._leaves is None:
            self._leaves = [node for node in self.walk() if isinstance(node, Leaf)]
        return self._leaves

    def receive_level(self, incoming: float) -> None:
        """Top-down: keep the stronger of what arrives and what is decaying."""
        self.activation_level = max(incoming, self.activation_level * LEVEL_DECAY)
        for child, share in self.child_levels():
            child.receive_level(share)

    def child_levels(self) -> list[tuple["Node", float]]:
        return []

    def update_bottom_up(self) -> None:
        for child in self.children:
            child.update_bottom_up()
        self.done = self.compute_done()
        self.activation_potential = 0.0 if self.done else self.compute_potential()

    def compute_done(self) -> bool:
        raise NotImplementedError

    def compute_potential(self) -> float:
        raise NotImplementedError

    def nominee(self) -> "Leaf | None":
        """The leaf this subtree would run now (greedy descent)."""
        raise NotImplementedError

    def running_leaf(self) -> "Leaf | None":
        return next((leaf for leaf in self.leaves() if leaf.active), None)

    def pending_children(self) -> list["Node"]:
        return [child for child in self.children if not child.done]


class Then(Node):
    """Children in order: only the first child not yet done gets activation."""

    kind = "THEN"

    def current(self) -> Node | None:
        return next((child for child in self.children if not child.done), None)

    def child_levels(self):
        current = self.current()
        return [(child, self.activation_level if child is current else 0.0) for child in self.children]

    def compute_done(self) -> bool:
        return all(child.done for child in self.children)

    def compute_potential(self) -> float:
        current = self.current()
        return current.activation_potential if current else 0.0

    def nominee(self):
        current = self.current()
        return current.nominee() if current else None


class And(Node):
    """All children, any order: the best one goes first."""

    kind = "AND"

    def child_levels(self):
        return [(child, 0.0 if child.done else self.activation_level) for child in self.children]

    def compute_done(self) -> bool:
        return all(child.done for child in self.children)

    def compute_potential(self) -> float:
        pending = self.pending_children()
        return sum(child.activation_potential for child in pending) / len(pending) if pending else 0.0

    def nominee(self):
        return _best_nominee(self.pending_children())


class Or(Node):
    """Exactly one child, whichever is best; the others simply never run."""

    kind = "OR"

    def child_levels(self):
        return [(child, self.activation_level) for child in self.children]

    def compute_done(self) -> bool:
        return any(child.done for child in self.children)

    def compute_potential(self) -> float:
        return max((child.activation_potential for child in self.children), default=0.0)

    def nominee(self):
        """Once a branch has finished any leaf the OR is committed to it."""
        committed = [child for child in self.children if any(leaf.done for leaf in child.leaves())]
        return _best_nominee(committed or self.children)


def _best_nominee(candidates: list[Node]) -> "Leaf | None":
    """A subtree that is already running keeps the arm; else the highest
    potential wins, ties going to the earlier child (determinism)."""
    for child in candidates:
        if child.running_leaf() is not None:
            return child.nominee()
    best: Leaf | None = None
    best_potential = -math.inf
    for child in candidates:
        leaf = child.nominee()
        if leaf is not None and child.activation_potential > best_potential:
            best, best_potential = leaf, child.activation_potential
    return best


class Leaf(Node):
    """A behaviour node; the tree drives its :class:`~architecture.behavior.Behavior`."""

    kind = "leaf"

    def __init__(self, name: str, behavior, behavior_name: str = "", object_name: str = "") -> None:
        super().__init__(name)
        self.behavior = behavior
        self.behavior_name = behavior_name
        self.object_name = object_name or getattr(behavior, "object_name", "")
        self.paused = False
        self.state_at_activation: NodeState | None = None

    def compute_done(self) -> bool:
        return self.done

    def compute_potential(self) -> float:
        return sanitize_potential(self.behavior.potential())

    def nominee(self):
        return None if self.done else self

    def running_leaf(self):
        return self if self.active else None


def sanitize_potential(value: float) -> float:
    """A potential is a finite utility >= 0; anything else counts as 0."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return 0.0
    return value if math.isfinite(value) and value > 0 else 0.0
