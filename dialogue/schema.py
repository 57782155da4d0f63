"""The dialogue config file as a schema: every field's type, range and default, and safe prompts.

:mod:`dialogue.config` checks a file against :class:`DialogueFile` first
(one line naming file, line and field), then checks the machine as a
whole (states reached, questions answered, intents used).  A prompt may
name only a plain ``{placeholder}`` of its set: a format spec or a
conversion (``{part:>999999999}``, ``{part!z}``, ``{part:d}``) is refused
here, at ``hrc dialogue check``, not found mid-conversation.
"""

from __future__ import annotations

import string
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field

from architecture.messages import RESOLUTIONS, TEAM_OUTCOMES
from kit.schema import Bounds, Schema, Text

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
DEFAULT_REPROMPTS = {
    "not_understood": "Sorry, I did not understand. {question} Please answer yes or no.",
    "no_speech": "I did not hear an answer. {question} Please answer yes or no.",
}
_LOWER = "abcdefghijklmnopqrstuvwxyz"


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


def _lower_name(value: Any) -> str:
    if not isinstance(value, str) or not value or value[0] not in _LOWER or \
            any(c not in _LOWER + "0123456789_" for c in value) or len(value) > 64:
        raise ValueError(f"{value!r} is not a lower-case name (letters, digits, _; at most 64)")
    return value


def _listed(value: Any) -> Any:
    return [value] if isinstance(value, str) else value


Prompt = _prompt(PROMPT_FIELDS)
Reprompt = _prompt(REPROMPT_FIELDS)
LowerName = Annotated[str, BeforeValidator(_lower_name), Field(pattern=r"^[a-z][a-z0-9_]*$")]
Actions = Annotated[list[Literal[ACTION_CALLBACKS]], BeforeValidator(_listed), Field(max_length=10)]
Conditions = Annotated[list[Literal[CONDITION_CALLBACKS]], BeforeValidator(_listed), Field(max_length=10)]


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


class DialogueFile(Schema):
    """A fault dialogue (`dialogue/configs/missed.yaml`): states, transitions on the human's answers, and the retry policy."""

    issue: LowerName = Field(description="the fault it talks through (a fault type's name, or `failure`)")
    description: Text = Field("", description="what happened, for people")
    initial: LowerName = Field(description="the first state")
    max_turns: MAX_TURNS.typed(default=12, description="turns before the dialogue takes its fallback")
    intents: dict[LowerName, Annotated[list[Annotated[str, Field(max_length=100)]], Field(min_length=1, max_length=50)]] = Field(
        {}, max_length=50, description="the dialogue's own intents, each with the phrases a person says for it, e.g. "
        "`pink: [\"the pink one\", \"pink\"]`")
    states: dict[LowerName, StateFile] = Field(min_length=1, max_length=100, description="the states by name")
    transitions: list[TransitionFile] = Field(max_length=500, description="the transitions")
    retry: RetryFile = Field(description="what answers that do not count do")
    repeat: RepeatFile = Field(default_factory=RepeatFile, description="what \"repeat\" does")
    wait: WaitFile = Field(default_factory=WaitFile, description="what \"wait\" does")
