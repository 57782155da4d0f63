"""Prints what happens as it happens: node, step, simulated time, and the dialogue.

:class:`Progress` is the tree's account of the whole run; :class:`NodeLog` is what a robot or a
dialogue node says of its own part (``hrc node robot|dialogue``): that it connected, and each
fault, dialogue and resolution it took part in.
"""

from __future__ import annotations

import sys

from architecture.messages import DIALOGUE_TOPIC, resolution_topic, state_topic
from architecture.remote import step_topic
from transport.bus import JOINED_TOPIC, LOST_TOPIC

from architecture.messages import issue_topic

from .topics import ANY, END_TOPIC, ROBOT, RUN_WARNING_TOPIC, TURN_TOPIC


class Progress:
    def __init__(self, bus, clock, stream=None, enabled: bool = True) -> None:
        self.clock = clock
        self.stream = stream
        self.enabled = enabled
        self.last_step: dict[str, int] = {}  # node -> the step last printed (two robots step at once)
        if enabled:
            bus.subscribe(state_topic(ANY), self._on_state)
            bus.subscribe(step_topic(ANY), self._on_step)
            bus.subscribe(DIALOGUE_TOPIC, self._on_issue)
            bus.subscribe(TURN_TOPIC, self._on_turn)
            bus.subscribe(resolution_topic(ANY), self._on_resolution)
            bus.subscribe(RUN_WARNING_TOPIC, lambda m: self.line(f"warning: {m.payload['warning']}"))
            for peer_topic in (LOST_TOPIC, JOINED_TOPIC):
                bus.subscribe(peer_topic, lambda m: self.line(f"{m.payload['role']}: {m.topic.split('/')[1]}"))

    def line(self, text: str) -> None:
        if self.enabled:
            print(f"[{self.clock.now:7.2f} s] {text}", file=self.stream or sys.stdout, flush=True)

    def _on_step(self, message) -> None:
        p = message.payload
        node, step = p["node"], p["step_index"]
        if step != self.last_step.get(node) and step > 0:
            self.last_step[node] = step
            self.line(f"{node}: step {step}")

    def _on_state(self, message) -> None:
        p = message.payload
        extra = f" ({p['issue']})" if p.get("issue") else ""
        by = f" [robot {p['robot']}]" if p.get("robot") else ""
        self.line(f"{p['node']}: {p['event']}{extra}{by}")

    def _on_issue(self, message) -> None:
        p = message.payload
        self.line(f"{p['node']}: fault '{p['issue']}' at step {p['step']}{'' if p.get('pauses', True) else ' (minor, no pause)'}")

    def _on_turn(self, message) -> None:
        p = message.payload
        if p.get("to"):  # between robots: the teammate's reply, not speech
            self.line(f"  robot {p['from']} to robot {p['to']}: {p['robot']}")
            if p.get("heard") is not None:
                self.line(f"  robot {p['to']}: {p['heard']} ({p.get('decoded', '')})")
            return
        self.line(f"  robot: {p['robot']}")
        if p.get("heard") is not None:
            self.line(f"  human: heard as '{p['heard']}' (confidence {p['confidence']:.2f})")

    def _on_resolution(self, message) -> None:
        p = message.payload
        self.line(f"{p['node']}: resolved {p['resolution']}{' (' + p['by'] + ')' if p.get('by') else ''}")


class NodeLog:
    """One line when the node connects, one at each fault, dialogue and resolution, one at the end."""

    def __init__(self, bus, role: str, clock, stream=None, enabled: bool = True) -> None:
        self.role = role
        self.clock = clock
        self.stream = stream
        self.enabled = enabled
        if not enabled:
            return
        if role == ROBOT:
            bus.subscribe(issue_topic(ANY), lambda m: self.line(
                f"{m.payload['node']}: saw fault '{m.payload['issue']}' on {m.payload['object']} at step {m.payload['step']}"))
        else:
            bus.subscribe(DIALOGUE_TOPIC, lambda m: self.line(
                f"{m.payload['node']}: talking '{m.payload['issue']}' on {m.payload['object']} through"
                f"{' again (asked anew)' if m.payload.get('asked_again') else ''}"))
        bus.subscribe(resolution_topic(ANY), lambda m: self.line(f"{m.payload['node']}: resolved {m.payload['resolution']}"))
        bus.subscribe(END_TOPIC, lambda m: self.line(f"the run ended: {m.payload['outcome']}"))
        for peer_topic in (LOST_TOPIC, JOINED_TOPIC):
            bus.subscribe(peer_topic, lambda m: self.line(f"{m.payload['role']}: {m.topic.split('/')[1]}"))

    def connected(self, run_id: str, where: str) -> "NodeLog":
        self.line(f"joined run {run_id} ({where})")
        return self

    def line(self, text: str) -> None:
        if self.enabled:
            print(f"[{self.clock.now:7.2f} s] {self.role}: {text}", file=self.stream or sys.stdout, flush=True)
