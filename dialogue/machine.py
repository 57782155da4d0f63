"""Build a `transitions` state machine from a dialogue config and run it.

The config names callbacks by string; :class:`DialogueSession` is the model
that implements them, and it is the only code a dialogue has.  The machine
is queued: ``listen`` fires the trigger named by the answer from inside a
callback, and the machine takes it once the current transition is over, so
a whole conversation runs from one ``begin()`` call without recursion.

Every question listens in its own context (:meth:`DialogueConfig.context`:
the intents it has transitions for, with repeat and wait), and gets
generated transitions:

* ``repeat``: say the question again; not a try, up to ``repeat.max``
  times a question, after that it counts as not understood;
* ``wait``: say so, let ``wait.seconds`` pass (the simulated clock, and
  the listener's ``pause`` if it has one), ask again; not a try, up to
  ``wait.max`` times a question, after that it counts as not understood;
* answers that do not count (not understood, no speech): re-prompt while
  the question has tries left, then go to the config's fallback state.

A cap on turns and ``ignore_invalid_triggers`` mean a conversation always
ends, and one that ends without a resolution takes the fallback's.
Nothing waits forever.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Callable

from transitions import Machine

from transport.clock import SimClock
from dialogue.answers import NO_SPEECH, NOT_UNDERSTOOD, REPEAT, WAIT, Answer, Context, Listener, Speaker
from dialogue.config import NEXT, RETRY_TRIGGERS, DialogueConfig, PromptFields

BEGIN = "begin"
GIVE_UP = "give_up"
IDLE = "idle_before_dialogue"


@dataclass
class Turn:
    """What the robot said, then the intent it heard (None: nothing was asked).

    In JSON, ``decoded`` (the recogniser's raw hypothesis) is left out when
    there was none, and ``end_of_speech_to_decision_ms`` (wall time from the
    end of the human's speech to the recogniser's decision) when no speech
    was heard.
    """

    robot: str
    heard: str | None
    confidence: float = 0.0
    end_of_speech_to_decision_ms: float | None = None
    decoded: str = ""
    state: str = ""
    robot_wavs: list[str] = field(default_factory=list)
    answer_wav: str | None = None
    sim_t: float = 0.0
    waited_s: float = 0.0                # the robot waited this long (a 'wait') before it spoke

    def to_json(self) -> dict:
        data = asdict(self)
        data["confidence"] = round(self.confidence, 4)
        data["sim_t"] = round(self.sim_t, 4)
        data["waited_s"] = round(self.waited_s, 4)
        if self.end_of_speech_to_decision_ms is None:
            del data["end_of_speech_to_decision_ms"]
        else:
            data["end_of_speech_to_decision_ms"] = round(self.end_of_speech_to_decision_ms, 2)
        if not self.decoded:
            del data["decoded"]
        return data


@dataclass
class DialogueResult:
    issue: str
    object: str
    resolution: str
    turns: list[Turn]
    final_state: str
    warnings: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        return {
            "issue": self.issue,
            "object": self.object,
            "resolution": self.resolution,
            "final_state": self.final_state,
            "turns": [turn.to_json() for turn in self.turns],
            "warnings": list(self.warnings),
        }


def default_on_enter(config: DialogueConfig, state: str) -> list[str]:
    """Final states speak and resolve; questions speak and listen; others speak and go on."""
    if config.states[state].on_enter:
        return list(config.states[state].on_enter)
    if config.is_final(state):
        return ["say", "resolve"]
    return ["say", "listen"] if config.listens(state) else ["say", "proceed"]


def machine_transitions(config: DialogueConfig) -> list[dict]:
    """The config's transitions plus the generated repeat, wait, retry, give-up and begin ones, in priority order."""
    rows = [
        {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(t).items() if value != ()}
        for t in config.transitions
    ]
    for state in config.states:
        if not config.listens(state):
            continue
        rows.append({"trigger": REPEAT, "source": state, "dest": None, "conditions": ["repeats_left"],
                     "after": ["repeat_question", "listen"]})
        rows.append({"trigger": WAIT, "source": state, "dest": None, "conditions": ["waits_left"],
                     "after": ["wait_then_ask", "listen"]})
        for trigger in (REPEAT, WAIT):
            rows.append({"trigger": trigger, "source": state, "dest": None, "after": ["count_as_not_understood"]})
        for trigger in RETRY_TRIGGERS:
            rows.append({"trigger": trigger, "source": state, "dest": None, "conditions": ["tries_left"], "after": ["reprompt", "listen"]})
            rows.append({"trigger": trigger, "source": state, "dest": config.retry.fallback})
        rows.append({"trigger": GIVE_UP, "source": state, "dest": config.retry.fallback})
    rows.append({"trigger": BEGIN, "source": IDLE, "dest": config.initial})
    return rows


class DialogueSession:
    """The model of one conversation: implements the callbacks a config may name."""

    def __init__(
        self,
        config: DialogueConfig,
        object_name: str,
        speaker: Speaker,
        listener: Listener,
        clock: SimClock | None = None,
        on_turn: Callable[[Turn], None] | None = None,
    ) -> None:
        self.config = config
        self.fields = PromptFields(object_name, config.issue).as_dict()
        self.speaker = speaker
        self.listener = listener
        self.clock = clock
        self.on_turn = on_turn
        self.turns: list[Turn] = []
        self.resolution: str | None = None
        self.failures: dict[str, int] = {}
        self.repeats: dict[str, int] = {}
        self.waits: dict[str, int] = {}
        self.warnings: list[str] = []
        self._waited_s = 0.0
        self._spoken: list[str] = []
        self._spoken_wavs: list[str] = []
        states = [IDLE] + [{"name": name, "on_enter": default_on_enter(config, name)} for name in config.states]
        self.machine = Machine(
            model=self,
            states=states,
            transitions=machine_transitions(config),
            initial=IDLE,
            auto_transitions=False,
            queued=True,
            send_event=True,
            ignore_invalid_triggers=True,
        )

    # -- callbacks named in configs -------------------------------------------

    def say(self, event=None) -> None:
        self._speak(self.prompt(self.state))

    def reprompt(self, event) -> None:
        self._speak(self._asked_again(self.config.retry.prompts[event.event.name]))

    def repeat_question(self, event=None) -> None:
        self.repeats[self.state] = self.repeats.get(self.state, 0) + 1
        self._speak(self._asked_again(self.config.repeat.say))

    def wait_then_ask(self, event=None) -> None:
        self.waits[self.state] = self.waits.get(self.state, 0) + 1
        self._speak(self._asked_again(self.config.wait.say))
        seconds = self.config.wait.seconds
        self._advance(seconds)
        pause = getattr(self.listener, "pause", None)   # a live listener lets the time pass for real
        if pause:
            pause(seconds)
        self._waited_s += seconds
        self._speak(self._asked_again(self.config.wait.again))

    def count_as_not_understood(self, event) -> None:
        """A repeat or wait beyond its bound: the question is not getting through, so it costs a try."""
        self.warnings.append(f"{event.event.name!r} more than its bound in state {self.state!r}; counted as not understood")
        self._count_try()
        self.trigger(NOT_UNDERSTOOD)

    def listen(self, event=None) -> None:
        if len(self.turns) >= self.config.max_turns:
            self.warnings.append(f"gave up after {self.config.max_turns} answers (max_turns)")
            self.trigger(GIVE_UP)
            return
        context = self.context()
        answer = self.listener.listen(context)
        self._advance(answer.audio_s)
        self._record(answer)
        intent = answer.intent
        if intent not in context.intents and intent not in RETRY_TRIGGERS:
            # a listener that does not restrict itself to the context (the yes/no recogniser asked which part)
            self.warnings.append(f"heard {intent!r} in state {self.state!r}, which does not understand it; "
                                 f"taken as not understood")
            intent = NOT_UNDERSTOOD
        if intent in RETRY_TRIGGERS:
            self._count_try()
        self.trigger(intent)

    def proceed(self, event=None) -> None:
        self.trigger(NEXT)

    def resolve(self, event=None) -> None:
        self.resolution = self.config.states[self.state].resolution

    def tries_left(self, event=None) -> bool:
        return self.failures.get(self.state, 0) < self.config.retry.max_tries

    def repeats_left(self, event=None) -> bool:
        return self.repeats.get(self.state, 0) < self.config.repeat.max

    def waits_left(self, event=None) -> bool:
        return self.waits.get(self.state, 0) < self.config.wait.max

    def context(self) -> Context:
        """What the current question understands."""
        return self.config.context(self.state)

    # -- running -------------------------------------------------------------

    def prompt(self, state: str) -> str:
        return self.config.states[state].say.format(**self.fields)

    def run(self) -> DialogueResult:
        self.trigger(BEGIN)
        self._flush_spoken()
        if self.resolution is None:
            self.warnings.append(f"ended in state {self.state!r} without a resolution; used the fallback")
            self.resolution = self.config.fallback_resolution
        return DialogueResult(self.config.issue, self.fields["object"], self.resolution, self.turns, self.state, self.warnings)

    def _count_try(self) -> None:
        self.failures[self.state] = self.failures.get(self.state, 0) + 1

    def _asked_again(self, template: str) -> str:
        spec = self.config.states[self.state]
        question = (spec.question or spec.say).format(**self.fields)
        return template.format(question=question, prompt=spec.say.format(**self.fields), **self.fields)

    def _speak(self, text: str) -> None:
        utterance = self.speaker.say(text)
        self._advance(utterance.duration_s)
        self._spoken.append(text)
        if utterance.wav_path:
            self._spoken_wavs.append(utterance.wav_path)

    def _advance(self, seconds: float) -> None:
        if self.clock is not None and seconds > 0:
            self.clock.advance(seconds)

    def _record(self, answer: Answer | None) -> None:
        turn = Turn(
            robot=" ".join(self._spoken),
            heard=answer.intent if answer else None,
            confidence=answer.confidence if answer else 0.0,
            end_of_speech_to_decision_ms=answer.latency_ms if answer and answer.intent != NO_SPEECH else None,
            decoded=answer.heard if answer else "",
            state=self.state,
            robot_wavs=list(self._spoken_wavs),
            answer_wav=answer.wav_path if answer else None,
            sim_t=self.clock.now if self.clock else 0.0,
            waited_s=self._waited_s,
        )
        self._waited_s = 0.0
        self._spoken.clear()
        self._spoken_wavs.clear()
        self.turns.append(turn)
        if self.on_turn:
            self.on_turn(turn)

    def _flush_spoken(self) -> None:
        if self._spoken:
            self._record(None)


def run_dialogue(
    config: DialogueConfig,
    object_name: str,
    speaker: Speaker,
    listener: Listener,
    clock: SimClock | None = None,
    on_turn: Callable[[Turn], None] | None = None,
) -> DialogueResult:
    """Talk one fault through to a final state and say how it was resolved."""
    return DialogueSession(config, object_name, speaker, listener, clock, on_turn).run()
