"""A small publish/subscribe bus that records every message.

``Bus`` is the interface; :class:`InProcessBus` is the embedded transport
and :class:`transport.zenoh_bus.ZenohBus` the networked one: nodes see
only these four methods and the ``messages`` record.

Delivery is queued, not immediate: ``publish`` appends, ``spin`` delivers
in publication order.  That keeps one run single-threaded and deterministic
and means a handler never re-enters the code that published.
``spin_until`` is how a node waits for an answer (a step report, a peer's
"ready") without knowing whether the peer lives in this process.

A handler is given the whole :class:`Message`: topic, payload, the
simulated time it was published at, the publisher's role and its sequence
number.  Which role may publish on which topic is the application's
policy, handed to the bus (``may_publish``), never written here.

Media (camera frames, audio) take a channel of their own beside the
messages: ``publish_media`` sends bytes with a small JSON header, only
``subscribe_media`` handlers get them, and they are never part of the
``messages`` record (so not of a run's events either).
"""

from __future__ import annotations

import fnmatch
import functools
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

from .clock import SimClock

#: topic patterns each role may publish on (the application's policy, e.g. hrc.topics.MAY_PUBLISH)
RolePolicy = dict[str, tuple[str, ...]]

#: what a networked transport says about itself, as local messages to its own node:
#: a peer's process went or came, a message was refused
LOST_TOPIC, JOINED_TOPIC, REFUSED_TOPIC = "peer/lost", "peer/joined", "bus/refused"


@dataclass(frozen=True)
class Message:
    sim_t: float
    wall_t: float
    topic: str
    payload: dict = field(default_factory=dict)
    #: who published it ("" for a bus's own messages) and its place in that publisher's sequence
    role: str = ""
    seq: int = 0
    #: a media message's bytes (None: an ordinary message)
    data: bytes | None = None

    def to_json(self) -> dict[str, Any]:
        return {"sim_t": round(self.sim_t, 6), "wall_t": round(self.wall_t, 6), "topic": self.topic, "payload": self.payload,
                "role": self.role, "seq": self.seq}

    @classmethod
    def from_json(cls, entry: dict) -> "Message":
        return cls(entry["sim_t"], entry["wall_t"], entry["topic"], entry["payload"], entry.get("role", ""), entry.get("seq", 0))


Handler = Callable[[Message], None]


def may_publish(policy: RolePolicy | None, role: str, topic: str) -> bool:
    """Whether ``role`` may publish on ``topic`` under ``policy`` (no policy: anyone anything)."""
    return policy is None or _matches_any(tuple(policy.get(role, ())), topic)


@functools.lru_cache(maxsize=4096)  # asked for every message, of a few dozen topics
def _matches_any(patterns: tuple[str, ...], topic: str) -> bool:
    return any(fnmatch.fnmatchcase(topic, pattern) for pattern in patterns)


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

    def publish_media(self, topic: str, header: dict, data: bytes) -> None: ...

    def subscribe_media(self, pattern: str, handler: Handler) -> None: ...


class Routes:
    """Handlers by topic pattern (fnmatch), in the order they subscribed; each topic's list is worked out once.

    A run sends thousands of messages on a few dozen topics to a few dozen patterns: matching every
    pattern against every message cost more than the bus itself.
    """

    def __init__(self) -> None:
        self._subscribed: list[tuple[str, Handler]] = []
        self._by_topic: dict[str, tuple[Handler, ...]] = {}

    def add(self, pattern: str, handler: Handler) -> None:
        self._subscribed.append((pattern, handler))
        self._by_topic.clear()

    def handlers(self, topic: str) -> tuple[Handler, ...]:
        found = self._by_topic.get(topic)
        if found is None:
            found = self._by_topic[topic] = tuple(handler for pattern, handler in self._subscribed
                                                  if fnmatch.fnmatchcase(topic, pattern))
        return found

    @property
    def patterns(self) -> list[str]:
        return [pattern for pattern, _ in self._subscribed]


class InProcessBus:
    """Queued, recorded, in-process delivery; topic patterns use fnmatch.

    The parts of a run each publish through their own :meth:`view`, which
    stamps their role (and a sequence number of that role) on every
    message; with a ``may_publish`` policy a view that publishes outside
    its role's topics is a programming error, raised at once.
    """

    def __init__(self, clock: SimClock | None = None, max_messages: int = 1000,
                 may_publish: RolePolicy | None = None) -> None:
        self.clock = clock or SimClock()
        self.may_publish = may_publish
        self.messages: list[Message] = []
        self._seq: dict[tuple[str, bool], int] = {}
        self._routes = Routes()
        self._media = Routes()
        self._pending: deque[Message] = deque()
        self._max_messages = max_messages
        self._wall0 = time.perf_counter()

    def publish(self, topic: str, payload: dict, role: str = "") -> None:
        message = self._message(topic, payload, role, None)
        self.messages.append(message)
        self._pending.append(message)

    def publish_media(self, topic: str, header: dict, data: bytes, role: str = "") -> None:
        """Bytes for the media subscribers only: delivered in order, never recorded."""
        self._pending.append(self._message(topic, header, role, bytes(data)))

    def _message(self, topic: str, payload: dict, role: str, data: bytes | None) -> Message:
        if role and not may_publish(self.may_publish, role, topic):
            raise ValueError(f"bus: a {role} may not publish on {topic}; declare the topic (hrc/topics.py)")
        key = (role, data is not None)  # media count apart: a run numbers its messages alike with or without them
        self._seq[key] = seq = self._seq.get(key, 0) + 1
        return Message(self.clock.now, time.perf_counter() - self._wall0, topic, dict(payload), role, seq, data)

    def view(self, role: str) -> "RoleView":
        """This bus as the part of the run that has ``role`` sees it."""
        return RoleView(self, role)

    def subscribe(self, pattern: str, handler: Handler) -> None:
        """Handlers run in the order they subscribed, whether by name or pattern."""
        self._routes.add(pattern, handler)

    def subscribe_media(self, pattern: str, handler: Handler) -> None:
        self._media.add(pattern, handler)

    def _handlers(self, message: Message) -> tuple[Handler, ...]:
        return (self._media if message.data is not None else self._routes).handlers(message.topic)

    def spin(self) -> int:
        """Deliver everything pending, including what handlers publish."""
        delivered = 0
        while self._pending:
            if delivered >= self._max_messages:
                raise RuntimeError(f"bus: more than {self._max_messages} messages in one spin; a handler loop?")
            message = self._pending.popleft()
            for handler in self._handlers(message):
                handler(message)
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


class RoleView:
    """One part's handle on a shared :class:`InProcessBus`: what it publishes carries its role."""

    def __init__(self, bus: InProcessBus, role: str) -> None:
        self.bus = bus
        self.role = role

    @property
    def messages(self) -> list[Message]:
        return self.bus.messages

    @property
    def clock(self) -> SimClock:
        return self.bus.clock

    def publish(self, topic: str, payload: dict) -> None:
        self.bus.publish(topic, payload, self.role)

    def subscribe(self, pattern: str, handler: Handler) -> None:
        self.bus.subscribe(pattern, handler)

    def publish_media(self, topic: str, header: dict, data: bytes) -> None:
        self.bus.publish_media(topic, header, data, self.role)

    def subscribe_media(self, pattern: str, handler: Handler) -> None:
        self.bus.subscribe_media(pattern, handler)

    def spin(self) -> int:
        return self.bus.spin()

    def spin_until(self, done: Callable[[], bool], timeout_s: float = 0.0, waiting_for="an answer", peer="") -> None:
        self.bus.spin_until(done, timeout_s, waiting_for, peer)

    def on(self, topic_pattern: str) -> list[Message]:
        return self.bus.on(topic_pattern)
