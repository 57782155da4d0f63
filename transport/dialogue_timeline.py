"""The bus and the clock that a dialogue sees.

A dialogue is worked out as soon as its issue arrives (a replayed answer
is already known; a live one blocks the run anyway), but it talks on a
clock of its own that starts when the issue arrived, and whatever it
publishes is held back until the run's clock reaches the moment it was
said (:meth:`DialogueTimeline.release`, called at every ``clock``
message).  So the dialogue of a minor issue goes on beside the moving
robot, and a pausing one keeps the tree paused exactly as long as the talk
takes, while the world and the human go on.
"""

from __future__ import annotations

from .clock import SimClock
from .lockstep import TIME_EPSILON


class DialogueTimeline:
    def __init__(self, bus, clock: SimClock) -> None:
        self.bus = bus
        self.clock = clock
        self.talk_clock = SimClock(clock.now)
        self.held: list[tuple[float, str, dict]] = []

    def subscribe(self, pattern: str, handler) -> None:
        def start_talking(message) -> None:
            self.talk_clock.advance_to(self.clock.now)  # after the previous dialogue, if that is later
            handler(message)

        self.bus.subscribe(pattern, start_talking)

    def publish(self, topic: str, payload: dict) -> None:
        self.held.append((self.talk_clock.now, topic, payload))

    def spin(self) -> int:
        return self.bus.spin()

    def release(self, clock_message: dict | None = None) -> dict:
        """Publish what the dialogue has said by now on the run's bus; says how much is still held."""
        now = self.clock.now
        while self.held and self.held[0][0] <= now + TIME_EPSILON:
            _, topic, payload = self.held.pop(0)
            self.bus.publish(topic, payload)
        return {"held": len(self.held)}
