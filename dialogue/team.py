"""A team's dialogues: a robot asks its teammates before the human, and the human hears one robot at a time.

On an issue from robot R (the tree names it in the ``dialogue`` message):

1. R asks each teammate T in turn, with the team dialogue for the issue
   (``dialogue/configs/team/<issue>.yaml``, the same state-machine format
   as the spoken ones).  R's words are text on the bus, not speech, and
   the answer is T's reply on the bus (``team/ask`` -> ``team/reply``):
   yes if T's arm is free and T perceives the part, and its place, within
   its reach.  Yes ends in ``teammate_finish``: the tree hands the leaf to T.
   A teammate whose process went (``peer/lost``) is not asked.
2. When no teammate can help (``ask_human``), R asks the human with the
   spoken dialogue, in R's own voice, naming itself first ("This is robot
   B. I dropped the pink bar...").  The resolution goes to R's leaf.

Every turn, between robots or with the human, is a ``dialogue/turn``
message (robot-robot turns carry ``from`` and ``to``), so both show in the
transcript and the recording.

Two prompts never overlap: :class:`hrc.prompt_queue.PromptQueue` feeds
this manager one issue at a time.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from architecture.messages import TEAMMATE_FINISH, Issue, resolution_payload, resolution_topic
from transport.bus import JOINED_TOPIC, LOST_TOPIC

from .answers import NO, YES, Answer, Utterance
from .config import DialogueConfig, DialogueLibrary
from .machine import run_dialogue
from .manager import TURN_TOPIC, DialogueManager

TEAM_DIALOGUES = Path(__file__).with_name("configs") / "team"
ASK_TOPIC, REPLY_TOPIC = "team/ask", "team/reply"
#: wall seconds a teammate may take to reply before it counts as unable to help
REPLY_TIMEOUT_S = 10.0


def robot_role(name: str) -> str:
    """A team robot's role on the bus: its topics live under ``robot/<name>/``."""
    return f"robot/{name}"


def robot_peer(name: str) -> str:
    """A team robot's controller as a peer on the bus (its process, one word, as a Zenoh key is made of)."""
    return f"robot_{name}"


class TextSpeaker:
    """What one robot says to another: text on the bus, no sound, no time taken."""

    def say(self, text: str) -> Utterance:
        return Utterance(text)


def opening_with(config: DialogueConfig, words: str) -> DialogueConfig:
    """The same dialogue with ``words`` said before its first prompt (a robot naming itself, or whom it asks)."""
    first = config.states[config.initial]
    return replace(config, states={**config.states, config.initial: replace(first, say=f"{words}{first.say}")})


class OpeningWith:
    """A dialogue library whose every dialogue opens with ``words``."""

    def __init__(self, library: DialogueLibrary, words: str) -> None:
        self.library = library
        self.words = words

    def get(self, issue: str) -> DialogueConfig | None:
        config = self.library.get(issue)
        return None if config is None else opening_with(config, self.words)


class TeammateListener:
    """The teammate's answer to one question: its reply on the bus, as a yes or a no."""

    def __init__(self, bus, replies: dict, asker: str, teammate: str, issue: Issue, timeout_s: float = REPLY_TIMEOUT_S) -> None:
        self.bus = bus
        self.replies = replies
        self.asker = asker
        self.teammate = teammate
        self.issue = issue
        self.timeout_s = timeout_s
        self.asked = 0

    def listen(self, context=None) -> Answer:
        self.asked += 1
        seq = f"{self.asker}>{self.teammate}:{self.issue.node}:{self.issue.issue}:{self.asked}"
        self.bus.publish(ASK_TOPIC, {"seq": seq, "from": self.asker, "to": self.teammate, "node": self.issue.node,
                                     "object": self.issue.object, "issue": self.issue.issue})
        try:
            self.bus.spin_until(lambda: seq in self.replies, self.timeout_s,
                                waiting_for=f"robot {self.teammate}'s reply", peer=robot_peer(self.teammate))
        except Exception as err:  # a teammate that does not reply cannot help
            return Answer(NO, 1.0, heard=f"no reply ({err})")
        reply = self.replies.pop(seq)
        return Answer(YES if reply.get("can") else NO, 1.0, heard=str(reply.get("why", "")))


class TeamDialogueManager(DialogueManager):
    """The dialogue manager of a team: teammates first, then the human in the asking robot's voice."""

    def __init__(self, bus, library: DialogueLibrary, voices: dict, listener, clock=None, robot_bus=None,
                 team_library: DialogueLibrary | None = None) -> None:
        super().__init__(bus, library, voices[sorted(voices)[0]], listener, clock)
        self.human_library = library
        self.voices = dict(voices)
        self.robots = sorted(voices)
        self.robot_bus = robot_bus or bus  # where teammates reply at once (not the talk's delayed timeline)
        self.team_library = team_library or DialogueLibrary(extra_dirs=[TEAM_DIALOGUES], include_shipped=False)
        self.replies: dict[str, dict] = {}
        self.lost: set[str] = set()  # robots whose process went: never asked again
        self.robot_bus.subscribe(REPLY_TOPIC, lambda message: self.replies.__setitem__(message.payload["seq"], message.payload))
        self.robot_bus.subscribe(LOST_TOPIC, self._on_lost)
        self.robot_bus.subscribe(JOINED_TOPIC, self._on_joined)

    def _on_lost(self, message) -> None:
        payload = message.payload
        self.lost.update(name for name in self.robots if robot_peer(name) == payload.get("role"))

    def _on_joined(self, message) -> None:
        self.lost.difference_update(name for name in self.robots if robot_peer(name) == message.payload.get("role"))

    def _on_issue(self, message) -> None:
        payload = message.payload
        robot = payload.get("robot")
        if robot not in self.voices:
            super()._on_issue(message)
            return
        issue = Issue.from_payload(payload)
        for teammate in [r for r in self.robots if r != robot and r not in self.lost]:
            if self._teammate_takes(issue, robot, teammate):
                return
        self.speaker = self.voices[robot]
        self.library = OpeningWith(self.human_library, f"This is robot {robot}. ")
        try:
            super()._on_issue(message)
        finally:
            self.library = self.human_library

    def _teammate_takes(self, issue: Issue, robot: str, teammate: str) -> bool:
        config = self.team_library.get(issue.issue)
        if config is None:
            return False
        config = opening_with(config, f"Robot {teammate}, ")
        listener = TeammateListener(self.robot_bus, self.replies, robot, teammate, issue)
        result = run_dialogue(config, issue.object, TextSpeaker(), listener, self.clock,
                              self._robot_turn_publisher(issue, robot, teammate))
        self.sessions.append({"node": issue.node, "step": issue.step, "from": robot, "to": teammate, **result.to_json()})
        if result.resolution != TEAMMATE_FINISH:
            return False
        self.bus.publish(resolution_topic(issue.node), resolution_payload(
            issue.node, TEAMMATE_FINISH, issue=issue.issue, object=issue.object, turns=len(result.turns),
            final_state=result.final_state, robot=robot, teammate=teammate))
        return True

    def _robot_turn_publisher(self, issue: Issue, robot: str, teammate: str):
        def publish(turn) -> None:
            self.bus.publish(TURN_TOPIC, {"node": issue.node, "issue": issue.issue, "object": issue.object, "step": issue.step,
                                          "from": robot, "to": teammate, **turn.to_json()})
        return publish
