"""One human, several robots: the dialogue takes one fault at a time.

A dialogue is worked out when its issue arrives and said on the talk clock
(:class:`~transport.dialogue_timeline.DialogueTimeline`).  With several
robots a second fault can come while the human is still being spoken to;
:class:`PromptQueue` holds it until the talk has caught up with the run's
clock, so two prompts never overlap.
"""

from __future__ import annotations

from architecture.messages import DIALOGUE_TOPIC
from transport.dialogue_timeline import DialogueTimeline
from transport.lockstep import TIME_EPSILON

from . import topics


class PromptQueue(DialogueTimeline):
    """The dialogue's timeline for one human and several robots: prompts never overlap.

    An issue that arrives while an earlier dialogue is still being said
    waits here; once the talk has caught up with the run's clock the next
    is taken: the earliest, unless a later one pauses its leaf (major) and
    the earliest does not (minor).  Every wait is a ``dialogue/queued``
    message.
    """

    QUEUED_TOPIC = topics.QUEUED_TOPIC

    def __init__(self, bus, clock) -> None:
        super().__init__(bus, clock)
        self.waiting: list[tuple[float, dict]] = []
        self._handlers: list = []

    def subscribe(self, pattern: str, handler) -> None:
        if pattern != DIALOGUE_TOPIC:
            super().subscribe(pattern, handler)
            return
        self._handlers.append(handler)
        if len(self._handlers) == 1:
            self.bus.subscribe(DIALOGUE_TOPIC, self._on_issue)

    def talking(self) -> bool:
        return self.talk_clock.now > self.clock.now + TIME_EPSILON

    def _on_issue(self, message) -> None:
        payload = message.payload
        self.waiting.append((self.clock.now, message))
        if self.talking() or len(self.waiting) > 1:
            self.bus.publish(self.QUEUED_TOPIC, {"node": payload.get("node"), "issue": payload.get("issue"),
                                                 "robot": payload.get("robot"), "waiting": len(self.waiting)})
        else:
            self._next()

    def release(self, clock_message: dict | None = None) -> dict:
        answer = super().release(clock_message)
        while self.waiting and not self.talking():
            self._next()
            answer = super().release(clock_message)
        return {**answer, "held": len(self.held) + len(self.waiting)}

    def _next(self) -> None:
        earliest = self.waiting[0]
        majors = [entry for entry in self.waiting if entry[1].payload.get("pauses", True)]
        chosen = majors[0] if majors and not earliest[1].payload.get("pauses", True) else earliest
        self.waiting.remove(chosen)
        self.talk_clock.advance_to(self.clock.now)
        for handler in self._handlers:
            handler(chosen[1])
