"""The dialogue config file as a schema: every field's type, range and default, safe prompts, and the machine.

:mod:`dialogue.config` checks a file against :class:`DialogueFile` (one
line naming file, line and field), which checks each field and then the
machine as a whole (:meth:`DialogueFile._whole_machine`): every state
named exists, every trigger has phrases, every state is reached, every
question answered, final states resolve, nothing loops without listening,
every own intent is used.  A prompt may name only a plain
``{placeholder}`` of its set: a format spec or a conversion
(``{part:>999999999}``, ``{part!z}``, ``{part:d}``) is refused here, at
``hrc dialogue check``, not found mid-conversation.
"""

from __future__ import annotations

import string
from dataclasses import dataclass
from functools import cached_property
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, field_validator, model_validator

from architecture.messages import RESOLUTIONS, TEAM_OUTCOMES
from dialogue.answers import COMMON_INTENTS, NO, NO_SPEECH, NOT_UNDERSTOOD, SHIPPED_INTENTS, SHIPPED_INTENTS_FILE, YES, \
    is_intent_name
from dialogue.intents import IntentPhrases, LowerName, phrase_owners
from kit.schema import Bounds, Problem, Schema, Text

#: what a prompt template may name; `question` and `prompt` (all of `say`) only in a re-prompt
PROMPT_FIELDS = ("object", "part", "colour", "issue")
REPROMPT_FIELDS = PROMPT_FIELDS + ("question", "prompt")
#: callbacks a config may name; machine.DialogueSession implements each one
ACTION_CALLBACKS = ("say", "listen", "proceed", "resolve", "reprompt")
CONDITION_CALLBACKS = ("tries_left",)

MAX_TURNS = Bounds(1, 100, whole=True)   # a dialogue longer than this is a config mistake, not a conversation
MAX_TRIES = Bounds(1, 10, whole=True)
MAX_COMMON = Bounds(0, 10, whole=True)   # repeat / wait per question
WAIT_S = Bounds(1.0, 60.0)
PROMPT_LENGTH = 500
#: a question that listens for one of these must listen for both
ANSWER_TRIGGERS = (YES, NO)
#: triggers for answers that do not count; the retry policy handles them
RETRY_TRIGGERS = (NOT_UNDERSTOOD, NO_SPEECH)
#: fired right after the robot has spoken, with no listening (e.g. "thank you")
NEXT = "next"
#: triggers that are no intent a person says
MACHINE_TRIGGERS = RETRY_TRIGGERS + (NEXT,)
#: names an intent of a config may not take
RESERVED = MACHINE_TRIGGERS + ("begin", "give_up")
DEFAULT_REPROMPTS = {
    "not_understood": "Sorry, I did not understand. {question} Please answer yes or no.",
    "no_speech": "I did not hear an answer. {question} Please answer yes or no.",
}


def prompt_problem(text: Any, fields: tuple[str, ...]) -> str | None:
    """Why ``text`` is not a prompt the robot can say with ``fields``, or None."""
    if not isinstance(text, str) or not text.strip():
        return "needs a non-empty prompt text (what the robot says)"
    if len(text) > PROMPT_LENGTH:
        return f"a prompt of {len(text)} characters; keep it under {PROMPT_LENGTH}"
    allowed = ", ".join("{" + name + "}" for name in fields)
    try:
        parsed = list(string.Formatter().parse(text))
    except ValueError as err:
        return f"is not a valid template ({err}); write braces only around a field name, {{{{ and }}}} for a brace"
    for _, name, spec, conversion in parsed:
        if name is None:
            continue
        if spec or conversion:
            written = "{" + name + (f"!{conversion}" if conversion else "") + (f":{spec}" if spec else "") + "}"
            return f"{written} has a format spec or conversion; write a plain {{{name}}}"
        if name not in fields:
            return f"names unknown field {{{name}}}; use {allowed}"
    return None


def _prompt(fields: tuple[str, ...]):
    def check(text: Any) -> str:
        problem = prompt_problem(text, fields)
        if problem:
            raise ValueError(problem)
        return text
    return Annotated[str, BeforeValidator(check), Field(max_length=PROMPT_LENGTH)]


def _listed(value: Any) -> Any:
    return [value] if isinstance(value, str) else value


Prompt = _prompt(PROMPT_FIELDS)
Reprompt = _prompt(REPROMPT_FIELDS)
Actions = Annotated[list[Literal[ACTION_CALLBACKS]], BeforeValidator(_listed), Field(max_length=10)]
Conditions = Annotated[list[Literal[CONDITION_CALLBACKS]], BeforeValidator(_listed), Field(max_length=10)]


@dataclass(frozen=True)
class TransitionSpec:
    """One transition of the machine, from one source state (a file's transition may list several)."""

    trigger: str
    source: str
    dest: str
    conditions: tuple[str, ...] = ()
    unless: tuple[str, ...] = ()
    before: tuple[str, ...] = ()
    after: tuple[str, ...] = ()


class MachineShape:
    """What the checks and the machine ask of a dialogue's transitions: a subclass gives ``edges``, a sequence
    of :class:`TransitionSpec` (one source each; not annotated here, so a schema does not take it for a field)."""

    def outgoing(self, state: str) -> list[TransitionSpec]:
        return [t for t in self.edges if t.source == state]

    def is_final(self, state: str) -> bool:
        return not self.outgoing(state)

    def listens(self, state: str) -> bool:
        """A question: the robot waits for an answer after saying it."""
        return any(t.trigger != NEXT for t in self.outgoing(state))

    def answers(self, state: str) -> list[str]:
        """The intents a question state has transitions for, in the config's order."""
        return list(dict.fromkeys(t.trigger for t in self.outgoing(state) if t.trigger not in MACHINE_TRIGGERS))


class StateFile(Schema):
    """One state: what the robot says on entering it, and for a final state the resolution."""

    say: Prompt = Field(description="what the robot says (a prompt: see the placeholders below)")
    question: Prompt | None = Field(None, description="a question state: what a re-prompt asks again (default: all of `say`)")
    resolution: Literal[RESOLUTIONS + TEAM_OUTCOMES] | None = Field(
        None, description="a final state (no transitions out): how the fault is resolved (a team dialogue's: "
        "`teammate_finish` or `ask_human`)")
    on_enter: Actions | None = Field(None, description="callbacks in order: `say`, then `listen` (a question), `proceed` "
                                     "(a `next` state) or `resolve` (a final state); default: chosen by the state's kind")


class TransitionFile(Schema):
    """From `source` to `dest` when the human's answer is `trigger`."""

    trigger: Annotated[str, BeforeValidator(lambda v: v if not isinstance(v, bool) else ("yes" if v else "no"))] = Field(
        description="an intent (`yes`, `no`, one of `intents:`), or `not_understood`, `no_speech`, `next` (go on without listening)")
    source: LowerName | Annotated[list[LowerName], Field(min_length=1, max_length=100)] = Field(
        description="the state (or a list of states) it leaves")
    dest: LowerName = Field(description="the state it enters")
    conditions: Conditions | None = Field(None, description="only if these hold (`tries_left`)")
    unless: Conditions | None = Field(None, description="only if these do not hold")
    before: Actions | None = Field(None, description="callbacks before leaving")
    after: Actions | None = Field(None, description="callbacks after entering")


class RetryFile(Schema):
    """Answers that do not count (not understood, no speech) re-prompt; after `max_tries` of them, `fallback`."""

    max_tries: MAX_TRIES.typed(default=3, description="answers that do not count before the fallback")
    fallback: LowerName = Field(description="the final state taken when the tries run out (or the dialogue fails)")
    not_understood: Reprompt = Field(DEFAULT_REPROMPTS["not_understood"], description="re-prompt after an answer not understood")
    no_speech: Reprompt = Field(DEFAULT_REPROMPTS["no_speech"], description="re-prompt after silence")


class RepeatFile(Schema):
    """The human says "repeat" (or "say that again"): the robot says `say`; not a try."""

    max: MAX_COMMON.typed(default=3, description="repeats per question")
    say: Reprompt = Field("{prompt}", description="what the robot says")


class WaitFile(Schema):
    """The human says "wait": the robot says `say`, waits `seconds`, says `again`; not a try."""

    seconds: WAIT_S.typed(default=5.0, description="how long a wait lasts, simulated s")
    max: MAX_COMMON.typed(default=2, description="waits per question")
    say: Reprompt = Field("All right, I will wait.", description="what the robot says first")
    again: Reprompt = Field("{question}", description="what it says after the wait")


class DialogueFile(Schema, MachineShape):
    """A fault dialogue (`dialogue/configs/missed.yaml`): states, transitions on the human's answers, and the retry policy."""

    issue: LowerName = Field(description="the fault it talks through (a fault type's name, or `failure`)")
    description: Text = Field("", description="what happened, for people")
    initial: LowerName = Field(description="the first state")
    max_turns: MAX_TURNS.typed(default=12, description="turns before the dialogue takes its fallback")
    intents: IntentPhrases = Field(
        {}, description="the dialogue's own intents, each with the phrases a person says for it, e.g. "
        "`pink: [\"the pink one\", \"pink\"]` (a phrase says one intent, here and in the shipped ones)")
    states: dict[LowerName, StateFile] = Field(min_length=1, max_length=100, description="the states by name")
    transitions: list[TransitionFile] = Field(max_length=500, description="the transitions")
    retry: RetryFile = Field(description="what answers that do not count do")
    repeat: RepeatFile = Field(default_factory=RepeatFile, description="what \"repeat\" does")
    wait: WaitFile = Field(default_factory=WaitFile, description="what \"wait\" does")

    @field_validator("intents")
    @classmethod
    def _new_beside_the_shipped(cls, intents: dict[str, list[str]], info: ValidationInfo) -> dict[str, list[str]]:
        for name in intents:
            if name in SHIPPED_INTENTS:
                raise Problem((name,), f"is a shipped intent ({SHIPPED_INTENTS_FILE.name}); use it without declaring "
                                       f"it, or give yours another name")
            if name in RESERVED:
                raise Problem((name,), f"is reserved for the machine ({', '.join(RESERVED)}); give the intent another name")
        _, clash = phrase_owners([("shipped", SHIPPED_INTENTS), ("own", intents)])
        if clash:
            phrase, (first, _), (second, _) = clash
            raise Problem((second, intents[second].index(phrase)), f"phrase {phrase!r} is also a phrase of the shipped "
                          f"intent {first!r}; a phrase may say one intent only")
        return intents

    @cached_property
    def edges(self) -> tuple[TransitionSpec, ...]:
        """The transitions, one per source state, in the file's order."""
        return tuple(TransitionSpec(t.trigger, source, t.dest, *(tuple(getattr(t, key) or ()) for key in
                                                                  ("conditions", "unless", "before", "after")))
                     for t in self.transitions for source in ([t.source] if isinstance(t.source, str) else t.source))

    @model_validator(mode="after")
    def _whole_machine(self) -> "DialogueFile":
        """The machine as a whole, in the order a reader meets it: names, then the shape, then what is reached and used."""
        self._names_known()
        for name in self.states:
            self._state_shape(name)
        if not self.is_final(self.retry.fallback):
            raise Problem(("retry", "fallback"), f"state {self.retry.fallback!r} is not a final state; name a state with "
                                                 f"a resolution and no transitions out")
        self._no_silent_loop()
        self._all_reached()
        for name in self.intents:
            if name not in {t.trigger for t in self.edges}:
                raise Problem(("intents", name), "is declared but no transition triggers on it; use it or remove it")
        return self

    # -- the whole-machine checks, each a Problem at the field it is about ----------------------

    def _state_known(self, value: str, at: tuple) -> None:
        if value not in self.states:
            raise Problem(at, f"unknown state {value!r}; use one of the states: {', '.join(self.states)}")

    def _names_known(self) -> None:
        """Every trigger has phrases (or is the machine's), every state named exists."""
        for index, transition in enumerate(self.transitions):
            at = ("transitions", index)
            self._trigger_known(transition.trigger, at + ("trigger",))
            self._state_known(transition.dest, at + ("dest",))
            sources = [transition.source] if isinstance(transition.source, str) else transition.source
            for position, source in enumerate(sources):
                self._state_known(source, at + (("source",) if isinstance(transition.source, str) else ("source", position)))
        self._state_known(self.initial, ("initial",))
        self._state_known(self.retry.fallback, ("retry", "fallback"))

    def _trigger_known(self, trigger: str, at: tuple) -> None:
        intents = {**SHIPPED_INTENTS, **self.intents}
        answers = ", ".join(i for i in intents if i not in COMMON_INTENTS)
        if trigger in COMMON_INTENTS:
            raise Problem(at, f"{trigger!r} is understood by every question (the machine handles it); "
                              f"remove this transition, and tune it under '{trigger}:' instead")
        if trigger in MACHINE_TRIGGERS or trigger in intents:
            return
        if is_intent_name(trigger):
            raise Problem(at, f"{trigger!r} has no phrases (no intent declares it); declare it under intents:, "
                              f"e.g. {trigger}: [\"a phrase\"], or use one of {answers}")
        raise Problem(at, f"unknown trigger {trigger!r}; use an intent ({answers}) or one of {', '.join(MACHINE_TRIGGERS)}")

    def _state_shape(self, name: str) -> None:
        state, at = self.states[name], ("states", name)
        triggers = [t.trigger for t in self.outgoing(name) if not t.conditions and not t.unless]
        if self.is_final(name) and state.resolution is None:
            raise Problem(at, f"is a final state (no transitions out) without a resolution; add resolution: one of "
                              f"{', '.join(RESOLUTIONS)}")
        if not self.is_final(name) and state.resolution is not None:
            raise Problem(at, "has a resolution but also transitions out; a final state ends the dialogue, so remove one of them")
        if NEXT in triggers and self.listens(name):
            raise Problem(at, f"mixes '{NEXT}' (go on without listening) with answer triggers; split it into two states")
        duplicates = sorted({t for t in triggers if triggers.count(t) > 1})
        if duplicates:
            raise Problem(at, f"has two unconditional transitions for {duplicates[0]!r}; keep one")
        self._on_enter_moves_on(name)
        if state.question is not None and not self.listens(name):
            raise Problem(at, "has a 'question' but listens for no answer; only a question state re-asks, so remove it")
        if self.listens(name):
            self._question_answered(name)

    def _question_answered(self, name: str) -> None:
        """A question listens for at least one intent, and a yes/no question for both yes and no."""
        answers = self.answers(name)
        if not answers:
            raise Problem(("states", name), "is a question with transitions only for answers that do not count; "
                                            "add one for an intent (yes, no or the dialogue's own)")
        if set(answers) & set(ANSWER_TRIGGERS):
            for answer in ANSWER_TRIGGERS:
                if answer not in answers:
                    raise Problem(("states", name), f"is a question with no transition for {answer!r}; add one "
                                                    f"(a yes/no question needs both)")

    def _on_enter_moves_on(self, name: str) -> None:
        """Exactly one callback moves a state on: listen (question), proceed (then), resolve (final)."""
        on_enter = self.states[name].on_enter
        if not on_enter:
            return
        at = ("states", name, "on_enter")
        kind, driver = ("a final state", "resolve") if self.is_final(name) else \
            ("a question", "listen") if self.listens(name) else ("a 'next' state", "proceed")
        if driver not in on_enter:
            raise Problem(at, f"is {kind}, so it must name {driver!r}; add it after 'say'")
        for other in sorted({"listen", "proceed", "resolve"} - {driver}):
            if other in on_enter:
                raise Problem(at, f"is {kind}, so {other!r} does not belong there; use {driver!r}")

    def _no_silent_loop(self) -> None:
        """A loop of 'next' transitions would talk forever without listening."""
        for start in self.states:
            seen, state = set(), start
            while state not in seen:
                seen.add(state)
                nexts = [t.dest for t in self.outgoing(state) if t.trigger == NEXT]
                if not nexts:
                    break
                state = nexts[0]
            else:
                raise Problem(("states", start), f"starts a loop of '{NEXT}' transitions that never listens or ends; "
                                                 f"break the loop")

    def _all_reached(self) -> None:
        reached, frontier = {self.initial}, [self.initial]
        while frontier:
            for transition in self.outgoing(frontier.pop()):
                if transition.dest not in reached:
                    reached.add(transition.dest)
                    frontier.append(transition.dest)
        if any(self.listens(s) for s in reached):
            reached.add(self.retry.fallback)
        for name in self.states:
            if name not in reached:
                raise Problem(("states", name), f"is never reached from the initial state {self.initial!r}; add a "
                                                f"transition to it or remove it")
