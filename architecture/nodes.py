"""Goal nodes (THEN, AND, OR) and behaviour leaves.

Each cycle the tree recomputes, in one pass, every node's ``activation_level``
top-down and its ``activation_potential`` bottom-up from the world, then
lets the leaf nominated at the root start if its resource is free.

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

    def cycle(self, incoming: float) -> None:
        """One spreading pass: take the level from above, pass shares down,
        gather potentials back up.  THEN and AND skip done subtrees (an OR
        that is done is skipped by its parent): ``done`` is kept up to date
        by :meth:`refresh_done` whenever a leaf finishes."""
        raise NotImplementedError

    def take_level(self, incoming: float) -> float:
        """Keep the stronger of what arrives and what is decaying."""
        decayed = self.activation_level * LEVEL_DECAY
        self.activation_level = level = incoming if incoming > decayed else decayed
        return level

    def refresh_done(self) -> None:
        """A leaf below finished: recompute ``done`` from here to the root."""
        node = self
        while node is not None:
            node.done = node.compute_done()
            if node.done:
                node.activation_potential = 0.0
            node = node.parent

    def compute_done(self) -> bool:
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

    def cycle(self, incoming: float) -> None:
        level = self.take_level(incoming)
        current = None
        for child in self.children:
            if child.done:
                continue
            if current is None:
                current = child
                child.cycle(level)
            else:
                child.cycle(0.0)
        self.activation_potential = current.activation_potential if current is not None else 0.0

    def compute_done(self) -> bool:
        return all(child.done for child in self.children)

    def nominee(self):
        current = self.current()
        return current.nominee() if current else None


class And(Node):
    """All children, any order: the best one goes first."""

    kind = "AND"

    def cycle(self, incoming: float) -> None:
        level = self.take_level(incoming)
        total, pending = 0.0, 0
        for child in self.children:
            if not child.done:
                child.cycle(level)
                total += child.activation_potential
                pending += 1
        self.activation_potential = total / pending if pending else 0.0

    def compute_done(self) -> bool:
        return all(child.done for child in self.children)

    def nominee(self):
        return _best_nominee(self.pending_children())


class Or(Node):
    """Exactly one child, whichever is best; the others simply never run."""

    kind = "OR"

    def cycle(self, incoming: float) -> None:
        level = self.take_level(incoming)
        best = 0.0
        for child in self.children:
            child.cycle(level)
            if child.activation_potential > best:
                best = child.activation_potential
        self.activation_potential = best

    def compute_done(self) -> bool:
        return any(child.done for child in self.children)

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
        self.attempts = 0
        self.given_up = False
        self.open_issues: dict = {}  # issue name -> Issue, raised in this attempt and not yet answered

    def cycle(self, incoming: float) -> None:
        self.take_level(incoming)
        self.activation_potential = 0.0 if self.given_up else sanitize_potential(self.behavior.potential())

    def compute_done(self) -> bool:
        return self.done

    def nominee(self):
        return None if self.done or self.given_up else self

    def running_leaf(self):
        return self if self.active else None


def sanitize_potential(value: float) -> float:
    """A potential is a finite utility >= 0; anything else (nan, inf, < 0,
    not a number) counts as 0."""
    try:
        return value if 0.0 < value < math.inf else 0.0
    except TypeError:
        return 0.0
