"""A small publish/subscribe bus that records every message.

``Bus`` is the interface; :class:`InProcessBus` is the embedded transport
and :class:`transport.zenoh_bus.ZenohBus` the networked one: nodes see
only these four methods and the ``messages`` record.

Delivery is queued, not immediate: ``publish`` appends, ``spin`` delivers
in publication order.  That keeps one run single-threaded and deterministic
and means a handler never re-enters the code that published.
``spin_until`` is how a node waits for an answer (a step report, a peer's
"ready") without knowing whether the peer lives in this process.
"""

from __future__ import annotations

import fnmatch
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

from .clock import SimClock

Handler = Callable[[str, dict], None]

#: what a networked transport says about itself, as local messages to its own node:
#: a peer's process went or came, a message was refused
LOST_TOPIC, JOINED_TOPIC, REFUSED_TOPIC = "peer/lost", "peer/joined", "bus/refused"


@dataclass(frozen=True)
class Message:
    sim_t: float
    wall_t: float
    topic: str
    payload: dict = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"sim_t": round(self.sim_t, 6), "wall_t": round(self.wall_t, 6), "topic": self.topic, "payload": self.payload}


class NoAnswer(RuntimeError):
    """``spin_until`` gave up: the node that should have answered did not."""

    def __init__(self, message: str, peer: str = "") -> None:
        super().__init__(message)
        self.peer = peer


def describe(waiting_for) -> str:
    """What a waiting node waits for: text, or a callable that says it (evaluated only on failure)."""
    return waiting_for() if callable(waiting_for) else str(waiting_for)


class Bus(Protocol):
    messages: list[Message]

    def publish(self, topic: str, payload: dict) -> None: ...

    def subscribe(self, pattern: str, handler: Handler) -> None: ...

    def spin(self) -> int: ...

    def spin_until(self, done: Callable[[], bool], timeout_s: float, waiting_for, peer) -> None: ...


class InProcessBus:
    """Queued, recorded, in-process delivery; topic patterns use fnmatch."""

    def __init__(self, clock: SimClock | None = None, max_messages: int = 1000) -> None:
        self.clock = clock or SimClock()
        self.messages: list[Message] = []
        self._exact: dict[str, list[tuple[int, Handler]]] = {}
        self._patterns: list[tuple[int, str, Handler]] = []
        self._subscribed = 0
        self._pending: deque[Message] = deque()
        self._max_messages = max_messages
        self._wall0 = time.perf_counter()

    def publish(self, topic: str, payload: dict) -> None:
        message = Message(self.clock.now, time.perf_counter() - self._wall0, topic, dict(payload))
        self.messages.append(message)
        self._pending.append(message)

    def subscribe(self, pattern: str, handler: Handler) -> None:
        """Handlers run in the order they subscribed, whether by name or pattern."""
        self._subscribed += 1
        if any(c in pattern for c in "*?["):
            self._patterns.append((self._subscribed, pattern, handler))
        else:
            self._exact.setdefault(pattern, []).append((self._subscribed, handler))

    def _handlers(self, topic: str) -> list[Handler]:
        found = list(self._exact.get(topic, ()))
        found += [(order, handler) for order, pattern, handler in self._patterns if fnmatch.fnmatchcase(topic, pattern)]
        return [handler for _, handler in sorted(found, key=lambda pair: pair[0])]

    def spin(self) -> int:
        """Deliver everything pending, including what handlers publish."""
        delivered = 0
        while self._pending:
            if delivered >= self._max_messages:
                raise RuntimeError(f"bus: more than {self._max_messages} messages in one spin; a handler loop?")
            message = self._pending.popleft()
            for handler in self._handlers(message.topic):
                handler(message.topic, message.payload)
            delivered += 1
        return delivered

    def spin_until(self, done: Callable[[], bool], timeout_s: float = 0.0, waiting_for="an answer", peer="") -> None:
        """Deliver until ``done()``.  Every node of an in-process bus answers
        within the spin, so an answer still missing afterwards never comes."""
        if done():
            return
        self.spin()
        if not done():
            raise NoAnswer(f"nobody answered while waiting for {describe(waiting_for)}", describe(peer))

    def on(self, topic_pattern: str) -> list[Message]:
        """The recorded messages whose topic matches, in order."""
        return [m for m in self.messages if fnmatch.fnmatchcase(m.topic, topic_pattern)]
