"""Claims: which robot works on which leaf, granted in one place and announced on the bus.

The lab's multi-robot code let every robot activate the leaf it liked best
without comparing potentials with its peers, so two robots could pick the
same part.  Here every robot bids for the leaves it could run (its
activation potential for each: nearer parts bid higher, a part beyond its
reach much lower), and one arbiter, the tree that owns the run's clock,
compares the bids:

- a leaf goes to the highest bid; a robot that is busy bids lower
  (:data:`BUSY_FACTOR`), and a leaf whose best bidder is busy waits for it;
- ties go to the robot whose name sorts first (deterministic);
- a claim is granted to one robot only: a second claim on a held leaf is
  refused (``claims/refused``), whoever asks;
- a claim ends when its leaf is done, reset or handed to a teammate, and
  every claim of a robot that is lost returns to the pool.

Every grant, refusal and release is a message on ``claims/<event>``, so
each robot's view of who works on what (:class:`ClaimView`) comes from the
bus, and so does the report's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable

GRANTED, REFUSED, RELEASED = "granted", "refused", "released"
CLAIM_EVENTS = (GRANTED, REFUSED, RELEASED)
#: a busy robot's bid, relative to the same bid from an idle one
BUSY_FACTOR = 0.5
#: a bid for a part the robot perceives beyond its reach, relative to one it can reach
UNREACHABLE_FACTOR = 0.25


def claim_topic(event: str) -> str:
    return f"claims/{event}"


def bid_value(potential: float, reachable: bool, busy: bool) -> float:
    """What a robot bids for a leaf: its potential, lowered for a part out of reach and for a busy arm."""
    value = max(0.0, float(potential)) * (1.0 if reachable else UNREACHABLE_FACTOR)
    return value * BUSY_FACTOR if busy else value


@dataclass(frozen=True)
class Grant:
    node: str
    robot: str
    bid: float


class ClaimBoard:
    """Who holds which leaf.  The one authority: a leaf is held by one robot at most."""

    def __init__(self, bus=None) -> None:
        self.bus = bus
        self.holders: dict[str, str] = {}

    def holder(self, node: str) -> str | None:
        return self.holders.get(node)

    def held_by(self, robot: str) -> list[str]:
        return [node for node, holder in self.holders.items() if holder == robot]

    def claim(self, node: str, robot: str, **extra) -> bool:
        """Grant ``node`` to ``robot`` unless another robot holds it (then refused, and said so)."""
        current = self.holders.get(node)
        if current is not None and current != robot:
            self._publish(REFUSED, node=node, robot=robot, holder=current)
            return False
        self.holders[node] = robot
        self._publish(GRANTED, node=node, robot=robot, **extra)
        return True

    def release(self, node: str, robot: str, why: str) -> bool:
        if self.holders.get(node) != robot:
            return False
        del self.holders[node]
        self._publish(RELEASED, node=node, robot=robot, why=why)
        return True

    def release_robot(self, robot: str, why: str) -> list[str]:
        """Every claim of ``robot`` back to the pool (it is lost)."""
        returned = self.held_by(robot)
        for node in returned:
            self.release(node, robot, why)
        return returned

    def _publish(self, event: str, **payload) -> None:
        if self.bus is not None:
            self.bus.publish(claim_topic(event), payload)


def arbitrate(eligible: Callable[[], list[str]], bids: dict[str, dict[str, float]], busy: Iterable[str],
              reserved: dict[str, str] | None = None,
              grant: Callable[[str, str, float], None] | None = None) -> list[Grant]:
    """Grant the leaves that may start now to the best bids, best first.

    ``eligible()`` lists the leaves that may start now, in tree order; it
    is asked again after every grant, since a grant can change it (an OR
    is committed to the branch it started), so ``grant(node, robot, bid)``
    applies each grant before the next is chosen.  ``bids[robot][node]``
    is a robot's raw bid (:func:`bid_value` without the busy factor, which
    is applied here); a leaf ``reserved`` for a robot (a teammate that said
    it will take it) goes to that robot alone.  A robot gets one leaf at a
    time; a leaf whose best bidder is busy waits for it.  Ties: the earlier
    leaf, then the robot whose name sorts first.
    """
    busy = set(busy)
    reserved = reserved or {}
    grants: list[Grant] = []
    while True:
        best: tuple[float, int, str, str] | None = None
        for order, node in enumerate(eligible()):
            if any(g.node == node for g in grants):
                continue
            offers = sorted(((bids[robot].get(node, 0.0) * (BUSY_FACTOR if robot in busy else 1.0), robot)
                             for robot in bids if reserved.get(node, robot) == robot), key=lambda o: (-o[0], o[1]))
            if not offers or offers[0][0] <= 0.0 or offers[0][1] in busy:
                continue  # nobody bids, or the best robot for it is busy: the leaf waits
            value, robot = offers[0]
            if best is None or (value, -order) > best[:2]:
                best = (value, -order, robot, node)
        if best is None:
            return grants
        value, _, robot, node = best
        grants.append(Grant(node, robot, value))
        busy.add(robot)
        if grant is not None:
            grant(node, robot, value)


class ClaimView:
    """A robot's view of the claims, from the bus: which leaf each robot works on."""

    def __init__(self, bus, me: str) -> None:
        self.me = me
        self.holders: dict[str, str] = {}
        bus.subscribe(claim_topic(GRANTED), self._on_granted)
        bus.subscribe(claim_topic(RELEASED), self._on_released)

    def worked_on_by_other(self, node: str) -> bool:
        holder = self.holders.get(node)
        return holder is not None and holder != self.me

    def _on_granted(self, message) -> None:
        self.holders[message.payload["node"]] = message.payload["robot"]

    def _on_released(self, message) -> None:
        payload = message.payload
        if self.holders.get(payload["node"]) == payload["robot"]:
            del self.holders[payload["node"]]
