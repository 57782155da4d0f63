"""Lock-step time: one owner of a run's clock, and followers that say when they are there.

The task tree owns the clock (:class:`ClockOwner`): each cycle it advances
it, which announces the new time on ``clock``.  Every other node follows
(:class:`ClockFollower`): it brings its own part of the run up to that time
(the robot its physics and its human, the dialogue its held words) and
answers on ``<role>/ready``.  The owner starts no cycle before each
follower it waits for is ready, so a run spread over processes is the very
run one process gives, message for message.

``realtime`` makes the owner keep simulated time no faster than the wall
clock, for a person at the microphone.  ``announce`` hooks add to each
``clock`` message what the followers should bring along with their ready
answer (the tree asks the robot for its potentials there, saving a round
trip per cycle).
"""

from __future__ import annotations

import time
from typing import Callable

from .clock import SimClock

CLOCK_TOPIC = "clock"
#: a node's answer to each ``clock`` message
READY = "ready"
TIME_EPSILON = 1e-9


def ready_topic(role: str) -> str:
    return f"{role}/{READY}"


class ClockOwner(SimClock):
    """The run's one clock; advancing it tells the followers."""

    def __init__(self, start: float = 0.0, realtime: bool = False) -> None:
        super().__init__(start)
        self.bus = None
        self.cycle = 0
        self.realtime = realtime
        self.ready: dict[str, dict] = {}  # role -> its last ready payload
        self.waiting_for: set[str] = set()
        self.announce: list[Callable[[], dict]] = []
        self._wall0 = time.perf_counter()
        self._sim0 = start

    def attach(self, bus, followers=()) -> None:
        self.bus = bus
        for role in followers:
            self.follow(role)

    def follow(self, role: str, caught_up: bool = False) -> None:
        """Wait for ``role`` at every cycle from now on (``caught_up``: from the next cycle on)."""
        if role not in self.ready:
            self.bus.subscribe(ready_topic(role), lambda message, role=role: self._on_ready(role, message.payload))
        self.ready[role] = {"t": self.now if caught_up else -1.0}
        self.waiting_for.add(role)

    def drop(self, role: str) -> None:
        """Stop waiting for a follower that is gone."""
        self.waiting_for.discard(role)

    def _on_ready(self, role: str, payload: dict) -> None:
        self.ready[role] = payload

    def advance(self, seconds: float) -> float:
        now = super().advance(seconds)
        self.cycle += 1
        if self.realtime:
            ahead = (now - self._sim0) - (time.perf_counter() - self._wall0)
            if ahead > 0:
                time.sleep(ahead)  # pacing for a live human only; no result depends on it
        if self.bus is not None:
            extra: dict = {}
            for hook in self.announce:
                extra.update(hook())
            self.bus.publish(CLOCK_TOPIC, {"t": now, "cycle": self.cycle, **extra})
        return now

    def behind(self) -> list[str]:
        return sorted(r for r in self.waiting_for if self.ready[r].get("t", -1.0) < self.now - TIME_EPSILON)

    def wait_for_followers(self, timeout_s: float) -> None:
        """Deliver messages until every follower has caught up with ``now``."""
        self.bus.spin_until(lambda: not self.behind(), timeout_s, peer=lambda: " and ".join(self.behind()),
                            waiting_for=lambda: f"{' and '.join(self.behind())} to reach {self.now:.2f} s")


class ClockFollower(SimClock):
    """A node's view of the run's clock; ``on_time`` hooks bring the node up to each new time.

    A hook is given the ``clock`` message (``t`` and whatever the owner
    announced) and returns what the node adds to its ready answer (or None).
    """

    def __init__(self, bus, role: str, on_time: list[Callable[[dict], dict | None]] | None = None) -> None:
        super().__init__(0.0)
        self.bus = bus
        self.role = role
        self.on_time = list(on_time or [])
        bus.subscribe(CLOCK_TOPIC, self._on_clock)

    def _on_clock(self, message) -> None:
        payload = message.payload
        t = float(payload["t"])
        self.advance_to(t)
        extra: dict = {}
        for hook in self.on_time:
            extra.update(hook(payload) or {})
        self.bus.publish(ready_topic(self.role), {"t": t, **extra})
