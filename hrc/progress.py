"""Prints what happens as it happens: node, step, simulated time, and the dialogue."""

from __future__ import annotations

import sys


class Progress:
    def __init__(self, bus, clock, stream=None, enabled: bool = True) -> None:
        self.clock = clock
        self.stream = stream
        self.enabled = enabled
        self.last_step: dict[str, int] = {}  # node -> the step last printed (two robots step at once)
        if enabled:
            bus.subscribe("*/state", self._on_state)
            bus.subscribe("*/step", self._on_step)
            bus.subscribe("dialogue", self._on_issue)
            bus.subscribe("dialogue/turn", self._on_turn)
            bus.subscribe("*/resolution", self._on_resolution)
            bus.subscribe("run/warning", lambda topic, p: self.line(f"warning: {p['warning']}"))
            bus.subscribe("peer/*", lambda topic, p: self.line(f"{p['role']}: {topic.split('/')[1]}"))

    def line(self, text: str) -> None:
        if self.enabled:
            print(f"[{self.clock.now:7.2f} s] {text}", file=self.stream or sys.stdout, flush=True)

    def _on_step(self, topic, p) -> None:
        node, step = p["node"], p["step_index"]
        if step != self.last_step.get(node) and step > 0:
            self.last_step[node] = step
            self.line(f"{node}: step {step}")

    def _on_state(self, topic, p) -> None:
        extra = f" ({p['issue']})" if p.get("issue") else ""
        by = f" [robot {p['robot']}]" if p.get("robot") else ""
        self.line(f"{p['node']}: {p['event']}{extra}{by}")

    def _on_issue(self, topic, p) -> None:
        self.line(f"{p['node']}: fault '{p['issue']}' at step {p['step']}{'' if p.get('pauses', True) else ' (minor, no pause)'}")

    def _on_turn(self, topic, p) -> None:
        if p.get("to"):  # between robots: the teammate's reply, not speech
            self.line(f"  robot {p['from']} to robot {p['to']}: {p['robot']}")
            if p.get("heard") is not None:
                self.line(f"  robot {p['to']}: {p['heard']} ({p.get('decoded', '')})")
            return
        self.line(f"  robot: {p['robot']}")
        if p.get("heard") is not None:
            self.line(f"  human: heard as '{p['heard']}' (confidence {p['confidence']:.2f})")

    def _on_resolution(self, topic, p) -> None:
        self.line(f"{p['node']}: resolved {p['resolution']}{' (' + p['by'] + ')' if p.get('by') else ''}")
