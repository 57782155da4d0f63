"""One task tree, several robots: leaves claimed by bids, branches run in parallel.

:class:`TeamTaskTree` is the :class:`~architecture.tree.TaskTree` for a
team.  Every leaf's behaviour is a :class:`SharedBehavior`: one behaviour
per robot, and whichever robot holds the leaf's claim drives it.  Each
cycle the tree lists the leaves that may start now (:func:`startable`)
and grants them to the best bids (:func:`~architecture.claims.arbitrate`):

- THEN order holds across robots: only its first child not done may start;
- AND children may run at once on different robots;
- an OR is committed to a branch as soon as a leaf of it runs or is done,
  so two robots never work on two branches, and it is done once either
  robot finishes one; a branch reset before any of it was done frees the
  OR again (the lab's sticky OR flags blocked retries forever).

A fault pauses its own leaf only: the other robots work on.  The fault
interface is the one-robot tree's, plus ``teammate_finish`` (a teammate
said it will take the leaf: the leaf goes back to the pool, reserved for
that teammate), and a robot that is lost gives every leaf it held back to
the pool.
"""

from __future__ import annotations

from transport.bus import NoAnswer

from .behavior import Behavior, Status
from .claims import ClaimBoard, arbitrate
from .messages import DIALOGUE_TOPIC, TEAMMATE_FINISH, Issue
from .nodes import ACTIVATION_THRESHOLD, And, Leaf, Node, Or, Then
from .tree import TaskTree


#: simulated s that leaves no robot bids for may wait, with no robot working, before one robot tries them anyway
UNSEEN_WAIT_S = 10.0


class SharedBehavior(Behavior):
    """A leaf any robot of a team could run: one behaviour per robot; the claimed one drives."""

    def __init__(self, object_name: str, behaviors: dict[str, Behavior]) -> None:
        super().__init__(object_name)
        self.behaviors = dict(behaviors)
        self.available = set(self.behaviors)
        self.assigned: str | None = None

    @property
    def resource(self) -> str:
        return f"{self.assigned}/right_arm"

    @property
    def driving(self) -> Behavior:
        return self.behaviors[self.assigned]

    def bids(self) -> dict[str, float]:
        """Each available robot's raw bid (its potential, reach included) for this leaf."""
        return {robot: behavior.potential() for robot, behavior in sorted(self.behaviors.items()) if robot in self.available}

    def potential(self) -> float:
        return max(self.bids().values(), default=0.0)

    def assign(self, robot: str) -> None:
        self.assigned = robot

    def start(self) -> None:
        self.step_index = 0
        self.failure = ""
        self.driving.start()

    def step(self) -> Status:
        status = self.driving.step()
        self.step_index = self.driving.step_index
        self.failure = self.driving.failure
        return status

    def resolve(self, resolution: str) -> None:
        self.driving.resolve(resolution)

    def reset(self) -> None:
        self.driving.reset()

    def stop(self) -> None:
        self.driving.stop()


def startable(node: Node) -> list[Leaf]:
    """The leaves that may start now, in tree order (not done, not running, not given up)."""
    if node.done:
        return []
    if isinstance(node, Leaf):
        return [] if node.active or node.given_up else [node]
    if isinstance(node, Then):
        current = node.current()
        return startable(current) if current is not None else []
    if isinstance(node, Or):
        committed = [child for child in node.children if any(leaf.done or leaf.active for leaf in child.leaves())]
        return [leaf for child in (committed or node.children) for leaf in startable(child)]
    if isinstance(node, And):
        return [leaf for child in node.pending_children() for leaf in startable(child)]
    raise TypeError(f"unknown node type {type(node).__name__}")


class TeamTaskTree(TaskTree):
    def __init__(self, root: Node, bus, robots: list[str], clock=None, cycle_s: float = 0.05, max_attempts: int = 4) -> None:
        super().__init__(root, bus, clock, cycle_s, max_attempts)
        self.robots = list(robots)
        self.claims = ClaimBoard(bus)
        self.lost: set[str] = set()
        self.reserved: dict[str, str] = {}  # node -> the teammate that said it will take it
        self._unseen_since: float | None = None  # since when leaves wait that no robot bids for
        for leaf in self.leaves.values():
            if not isinstance(leaf.behavior, SharedBehavior):
                raise TypeError(f"leaf {leaf.name}: a team tree needs a SharedBehavior, not {type(leaf.behavior).__name__}")

    # -- the cycle -------------------------------------------------------

    @property
    def paused(self) -> bool:
        """A team never stops as a whole (so every tick cycles): a fault holds its own leaf only."""
        return False

    @property
    def stuck(self) -> bool:
        return not self.root.done and not self.running and not startable(self.root)

    def busy_robots(self) -> set[str]:
        return {leaf.behavior.assigned for leaf in self.running}

    def _activate_nominee(self) -> None:
        """Grant the startable leaves to the best bids, one leaf per robot."""
        def eligible() -> list[str]:
            return [leaf.name for leaf in startable(self.root) if leaf.activation_level > ACTIVATION_THRESHOLD]

        bids: dict[str, dict[str, float]] = {robot: {} for robot in self.robots if robot not in self.lost}
        for name in eligible():
            for robot, value in self.leaves[name].behavior.bids().items():
                if robot in bids:
                    bids[robot][name] = value
        granted = arbitrate(eligible, bids, self.busy_robots(), self.reserved, grant=self._grant)
        self._try_what_nobody_sees(eligible() if not granted and not self.running else [])

    def _try_what_nobody_sees(self, waiting: list[str]) -> None:
        """Leaves may start, yet no robot bids (none sees their part) and none works: after UNSEEN_WAIT_S the
        robot that last had the first of them (or the first robot) tries it anyway, fails to find the part and
        says so, and the leaf is retried and given up as one robot's would be; a team never waits for ever."""
        if not waiting:
            self._unseen_since = None
            return
        if self._unseen_since is None:
            self._unseen_since = self.clock.now
        robots = [robot for robot in self.robots if robot not in self.lost]
        if self.clock.now - self._unseen_since < UNSEEN_WAIT_S or not robots:
            return
        self._unseen_since = None
        leaf = self.leaves[waiting[0]]
        last = leaf.behavior.assigned
        self._grant(leaf.name, last if last in robots else robots[0], 0.0)

    def _step(self, leaf: Leaf) -> None:
        """As one robot's tree, except that a robot lost while the tree waits for its step has its leaf back in the pool."""
        if leaf not in self.running:
            return  # its robot went while an earlier leaf was stepped
        try:
            super()._step(leaf)
        except NoAnswer:
            if leaf.behavior.assigned not in self.lost:
                raise

    def _grant(self, node: str, robot: str, bid: float) -> None:
        leaf = self.leaves[node]
        if not self.claims.claim(node, robot, bid=round(bid, 4)):
            return
        self.reserved.pop(node, None)
        leaf.behavior.assign(robot)
        if not self._activate(leaf):
            self.claims.release(node, robot, "arm busy")

    # -- the fault interface ----------------------------------------------

    def _raise(self, leaf: Leaf, issue: Issue) -> None:
        leaf.open_issues[issue.issue] = issue
        if issue.pauses:
            leaf.paused = True
            self._publish_state(leaf, "paused", issue=issue.issue)
        self.bus.publish(DIALOGUE_TOPIC, {**issue.to_payload(), "node": leaf.name, "robot": leaf.behavior.assigned})

    def _on_resolution(self, message) -> None:
        payload = message.payload
        if payload.get("resolution") != TEAMMATE_FINISH:
            super()._on_resolution(message)
            return
        leaf = self.leaves[message.topic.rsplit("/", 1)[0]]
        if self._answered_issue(leaf, payload.get("issue")) is None:
            return
        teammate = str(payload.get("teammate", ""))
        leaf.paused = False
        leaf.behavior.reset()
        self._deactivate(leaf)
        if teammate in self.robots and teammate not in self.lost:
            self.reserved[leaf.name] = teammate

    def _finish(self, leaf: Leaf, event: str, **extra) -> None:
        super()._finish(leaf, event, **extra)
        self.claims.release(leaf.name, leaf.behavior.assigned, event)

    def _deactivate(self, leaf: Leaf, give_up: bool = False) -> None:
        super()._deactivate(leaf, give_up)
        self.claims.release(leaf.name, leaf.behavior.assigned, "reset")

    def _publish_state(self, leaf: Leaf, event: str, **extra) -> None:
        super()._publish_state(leaf, event, robot=leaf.behavior.assigned, **extra)

    # -- a robot that goes, and comes back ----------------------------------

    def lose_robot(self, robot: str) -> list[str]:
        """``robot`` is gone: every leaf it ran goes back to the pool (its behaviour is not asked)."""
        if robot in self.lost:
            return []
        self.lost.add(robot)
        self.claims.release_robot(robot, "robot lost")  # first, so that each release says why
        returned = []
        for leaf in [leaf for leaf in self.running if leaf.behavior.assigned == robot]:
            leaf.paused = False
            self._deactivate(leaf)
            returned.append(leaf.name)
        self.reserved = {node: r for node, r in self.reserved.items() if r != robot}
        for leaf in self.leaves.values():
            leaf.behavior.available.discard(robot)
        return returned

    def readmit_robot(self, robot: str) -> bool:
        """``robot`` is back (its process again on the bus): it may bid and be granted leaves again."""
        if robot not in self.lost:
            return False
        self.lost.discard(robot)
        for leaf in self.leaves.values():
            if robot in leaf.behavior.behaviors:
                leaf.behavior.available.add(robot)
        return True
