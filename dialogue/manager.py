"""The dialogue as a bus node: issues in on ``dialogue``, resolutions out.

The architecture only publishes an Issue and waits for ``<node>/resolution``
while the leaf holds its arm, so the manager must answer every issue, even
one it has no dialogue for or one whose conversation breaks (a prompt that
could not be rendered, a device gone): it then publishes a safe resolution
rather than leave the node holding the arm forever.  A dialogue with no
config is a warning; a dialogue that broke is a failure (``failures``, and
the run's summary says so): never a fallback passed off as a conversation.

Everything a report needs goes out as messages: each turn on
``dialogue/turn`` (what was said and heard, the audio, when), each warning
on ``dialogue/warning``, each failure on ``dialogue/failure``, the outcome
on ``<node>/resolution``.  The listener is told which issue it answers
(``for_issue``), so no listener needs to watch the bus for it.
"""

from __future__ import annotations

import logging

from transport.bus import Bus, Message
from transport.clock import SimClock
from kit.errors import InputError
from architecture.messages import DIALOGUE_TOPIC, Issue, resolution_payload, resolution_topic
from dialogue.answers import Listener, Speaker
from dialogue.config import DialogueLibrary
from dialogue.machine import DialogueResult, Turn, run_dialogue

TURN_TOPIC = "dialogue/turn"
WARNING_TOPIC = "dialogue/warning"
FAILURE_TOPIC = "dialogue/failure"

log = logging.getLogger(__name__)


class DialogueManager:
    """Runs one dialogue per issue published on ``dialogue``, to a final state."""

    def __init__(self, bus: Bus, library: DialogueLibrary, speaker: Speaker, listener: Listener, clock: SimClock | None = None) -> None:
        self.bus = bus
        self.library = library
        self.speaker = speaker
        self.listener = listener
        self.clock = clock
        self.sessions: list[dict] = []
        self.warnings: list[str] = []
        self.failures: list[str] = []
        bus.subscribe(DIALOGUE_TOPIC, self._on_issue)

    def _on_issue(self, message: Message) -> None:
        issue = Issue.from_payload(message.payload)
        config = self.library.get(issue.dialogue_name)
        failed = None
        if config is None:
            result = self._without_dialogue(issue)
        else:
            try:
                result = run_dialogue(config, issue.object, self.speaker, self._listener_for(issue), self.clock,
                                      self._turn_publisher(issue))
            except InputError:
                raise  # the user's to fix (a voice, a device): one clear line, not a silent fallback
            except Exception as err:  # a prompt or device failing mid-talk must not leave the node holding its arm
                fallback = self.library.fallback_for(issue.dialogue_name)
                failed = f"dialogue {issue.issue!r} for {issue.object} failed ({err}); resolved {fallback}"
                result = DialogueResult(issue.issue, issue.object, fallback, [], "", [])
                self.failures.append(f"{issue.node or '?'}: {failed}")
                self.bus.publish(FAILURE_TOPIC, {"failure": self.failures[-1]})
                log.error(self.failures[-1])
        for warning in result.warnings:
            self._warn(f"{issue.node or '?'}: {warning}")
        self.sessions.append({"node": issue.node, "step": issue.step, **result.to_json(), "failed": failed})
        self.bus.publish(
            resolution_topic(issue.node),
            resolution_payload(issue.node, result.resolution, issue=issue.issue, object=issue.object, turns=len(result.turns),
                               final_state=result.final_state, failed=failed),
        )

    def _listener_for(self, issue: Issue) -> Listener:
        """A listener that knows which fault it hears answers about, or the one listener for all."""
        for_issue = getattr(self.listener, "for_issue", None)
        return for_issue(issue) if for_issue else self.listener

    def _without_dialogue(self, issue: Issue) -> DialogueResult:
        """Speak nothing: answer with the failure dialogue's fallback, or robot_retry."""
        resolution = self.library.fallback_for(issue.dialogue_name)
        warning = f"no dialogue for issue {issue.issue!r} (object {issue.object}); resolved {resolution} without speaking"
        return DialogueResult(issue.issue, issue.object, resolution, [], "", [warning])

    def _turn_publisher(self, issue: Issue):
        def publish(turn: Turn) -> None:
            self.bus.publish(TURN_TOPIC, {
                "node": issue.node,
                "issue": issue.issue,
                "object": issue.object,
                "step": issue.step,
                **turn.to_json(),
            })
        return publish

    def _warn(self, message: str) -> None:
        self.warnings.append(message)
        self.bus.publish(WARNING_TOPIC, {"warning": message})
        log.warning(message)
