"""A fault dialogue as data: load one YAML file and check it completely.

A dialogue config names its states (what the robot says in each, and the
resolution of the final ones), the transitions between them (fired by the
intent of the human's answer: ``yes``, ``no``, or one of the dialogue's own
``intents`` with their phrases), and what happens when an answer is not
understood or not heard.  ``repeat`` and ``wait`` are understood by every
question; the machine generates their transitions, bounded by ``repeat``
and ``wait``.  Everything is checked here, before a machine is built, so that a
mistake in a config is reported as one line naming the file and line,
the state or field, and what to do, instead of surfacing mid-conversation.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from kit.errors import InputError
from architecture.messages import FAILURE_ISSUE, RESOLUTIONS, ROBOT_RETRY, TEAM_OUTCOMES
from kit.schema import validate
from kit.yaml_lines import parse_located, read_text
from dialogue.answers import (COMMON_INTENTS, NO, NO_SPEECH, NOT_UNDERSTOOD, SHIPPED_INTENTS, SHIPPED_INTENTS_FILE, YES,
                              Context, context, is_intent_name, normal_phrase)
from dialogue.intents import phrase_owners, phrase_problem, unsayable
from dialogue.schema import (ACTION_CALLBACKS, CONDITION_CALLBACKS, DEFAULT_REPROMPTS, MAX_COMMON, MAX_TRIES, MAX_TURNS,
                             PROMPT_FIELDS, REPROMPT_FIELDS, WAIT_S, DialogueFile, prompt_problem)

#: a question that listens for one of these must listen for both
ANSWER_TRIGGERS = (YES, NO)
#: triggers for answers that do not count; the retry policy handles them
RETRY_TRIGGERS = (NOT_UNDERSTOOD, NO_SPEECH)
#: fired right after the robot has spoken, with no listening (e.g. "thank you")
NEXT = "next"
#: triggers that are no intent a person says
MACHINE_TRIGGERS = RETRY_TRIGGERS + (NEXT,)

CALLBACKS = ACTION_CALLBACKS + CONDITION_CALLBACKS

DEFAULT_MAX_TURNS = 12
DEFAULT_MAX_TRIES = 3
#: repeat and wait: how often per question, how long a wait lasts (simulated seconds)
DEFAULT_MAX_REPEATS = 3
DEFAULT_MAX_WAITS = 2
DEFAULT_WAIT_S = 5.0
DEFAULT_REPEAT_SAY = "{prompt}"
DEFAULT_WAIT_SAY = "All right, I will wait."
DEFAULT_WAIT_AGAIN = "{question}"
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_TOP_FIELDS = ("issue", "description", "initial", "states", "transitions", "retry", "max_turns", "intents", "repeat", "wait")
_STATE_FIELDS = ("say", "question", "resolution", "on_enter")
_TRANSITION_FIELDS = ("trigger", "source", "dest", "conditions", "unless", "before", "after")
_RETRY_FIELDS = ("max_tries", "fallback") + RETRY_TRIGGERS
_REPEAT_FIELDS = ("max", "say")
_WAIT_FIELDS = ("seconds", "max", "say", "again")
#: names an intent of a config may not take
_RESERVED = MACHINE_TRIGGERS + ("begin", "give_up")


class DialogueConfigError(InputError):
    """A dialogue config that cannot be used; the message says where and what to do."""


@dataclass(frozen=True)
class StateSpec:
    name: str
    say: str
    resolution: str | None = None
    on_enter: tuple[str, ...] = ()   # empty: the machine picks by the state's kind
    question: str | None = None       # what a re-prompt asks again; None: all of `say`


@dataclass(frozen=True)
class TransitionSpec:
    trigger: str
    source: str
    dest: str
    conditions: tuple[str, ...] = ()
    unless: tuple[str, ...] = ()
    before: tuple[str, ...] = ()
    after: tuple[str, ...] = ()


@dataclass(frozen=True)
class RetryPolicy:
    """Answers that do not count re-prompt; after ``max_tries`` of them, ``fallback``."""

    max_tries: int
    fallback: str
    prompts: dict[str, str]


@dataclass(frozen=True)
class RepeatPolicy:
    """On ``repeat`` the robot says ``say`` (default: the question's whole prompt); not a try, ``max`` times a question."""

    max: int = DEFAULT_MAX_REPEATS
    say: str = DEFAULT_REPEAT_SAY


@dataclass(frozen=True)
class WaitPolicy:
    """On ``wait`` the robot says ``say``, waits ``seconds``, says ``again``; not a try, ``max`` times a question."""

    seconds: float = DEFAULT_WAIT_S
    max: int = DEFAULT_MAX_WAITS
    say: str = DEFAULT_WAIT_SAY
    again: str = DEFAULT_WAIT_AGAIN


@dataclass(frozen=True)
class DialogueConfig:
    issue: str
    path: str
    initial: str
    states: dict[str, StateSpec]
    transitions: tuple[TransitionSpec, ...]
    retry: RetryPolicy
    description: str = ""
    max_turns: int = DEFAULT_MAX_TURNS
    #: the dialogue's own intents (intent -> phrases), beside the shipped ones
    own_intents: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    repeat: RepeatPolicy = RepeatPolicy()
    wait: WaitPolicy = WaitPolicy()

    @property
    def intents(self) -> dict[str, tuple[str, ...]]:
        """Every intent this dialogue understands, with its phrases: the shipped ones and its own."""
        return {**SHIPPED_INTENTS, **self.own_intents}

    def answers(self, state: str) -> list[str]:
        """The intents a question state has transitions for, in the config's order."""
        return list(dict.fromkeys(t.trigger for t in self.outgoing(state) if t.trigger not in MACHINE_TRIGGERS))

    def context(self, state: str) -> Context:
        """What the question in ``state`` understands: its answers' intents, repeat and wait."""
        intents = self.intents
        return context(f"{self.issue}.{state}", {name: intents[name] for name in self.answers(state)})

    def outgoing(self, state: str) -> list[TransitionSpec]:
        return [t for t in self.transitions if t.source == state]

    def is_final(self, state: str) -> bool:
        return not self.outgoing(state)

    def listens(self, state: str) -> bool:
        """A question: the robot waits for an answer after saying it."""
        return any(t.trigger != NEXT for t in self.outgoing(state))

    @property
    def final_states(self) -> list[str]:
        return [name for name in self.states if self.is_final(name)]

    @property
    def fallback_resolution(self) -> str:
        return self.states[self.retry.fallback].resolution  # validated to exist


def load_config(path: str | Path, sayable: bool = False) -> DialogueConfig:
    """Read and validate one dialogue file; raise DialogueConfigError on any fault.

    ``sayable`` also asks espeak-ng whether it can say each of the
    dialogue's own phrases (``hrc dialogue check``; a few tenths of a second).
    """
    return parse_config(read_text(path, "dialogue file", DialogueConfigError), str(path), sayable)


def parse_config(text: str, path: str = "<dialogue>", sayable: bool = False) -> DialogueConfig:
    """The fields against :class:`~dialogue.schema.DialogueFile`, then the machine as a whole."""
    data, lines = parse_located(text, path, DialogueConfigError, yes_no_words=True)
    validate(DialogueFile, data, path, lines, DialogueConfigError)
    return _Validator(path, lines, sayable).build(data)


class _Validator:
    """Turns parsed YAML into a DialogueConfig, failing on the first fault found.

    ``at`` is where in the YAML a fault is (a path of keys and list
    indexes); the message then names the file's line.
    """

    def __init__(self, path: str, lines: dict[tuple, int] | None = None, sayable: bool = False) -> None:
        self.path = path
        self.lines = lines or {}
        self.sayable = sayable

    def fail(self, where: str, what: str, at: tuple = ()) -> None:
        while at and at not in self.lines:
            at = at[:-1]
        line = f":{self.lines[at]}" if at else ""
        raise DialogueConfigError(f"{self.path}{line}: {where}: {what}")

    def build(self, data: dict) -> DialogueConfig:
        self._known_fields(data, _TOP_FIELDS, "top level")
        issue = self._name(data.get("issue"), "field 'issue'", "name the fault type, e.g. issue: missed", ("issue",))
        own_intents = self._intents(data.get("intents", {}))
        states = self._states(data.get("states"))
        transitions = self._transitions(data.get("transitions"), states, {**SHIPPED_INTENTS, **own_intents})
        initial = self._state_ref(data.get("initial"), states, "field 'initial'", ("initial",))
        retry = self._retry(data.get("retry"), states)
        config = DialogueConfig(
            issue=issue,
            path=self.path,
            initial=initial,
            states=states,
            transitions=transitions,
            retry=retry,
            description=str(data.get("description", "")).strip(),
            max_turns=self._whole(data.get("max_turns", DEFAULT_MAX_TURNS), "field 'max_turns'", MAX_TURNS, ("max_turns",)),
            own_intents=MappingProxyType(own_intents),
            repeat=self._repeat(data.get("repeat", {})),
            wait=self._wait(data.get("wait", {})),
        )
        self._check_shape(config)
        self._check_reachable(config)
        self._check_intents_used(config)
        return config

    # -- fields -------------------------------------------------------------

    def _known_fields(self, mapping: dict, allowed: tuple[str, ...], where: str, at: tuple = ()) -> None:
        for key in mapping:
            if key not in allowed:
                self.fail(where, f"unknown field {key!r}; expected one of {', '.join(allowed)}", at + (key,))

    def _name(self, value, where: str, hint: str, at: tuple = ()) -> str:
        if not isinstance(value, str) or not _NAME.match(value):
            self.fail(where, f"{value!r} is not a lower-case name (letters, digits, _); {hint}", at)
        return value

    def _whole(self, value, where: str, bounds, at: tuple = ()) -> int:
        problem = bounds.problem(value)
        if problem:
            self.fail(where, problem, at)
        return value

    def _state_ref(self, value, states: dict, where: str, at: tuple = ()) -> str:
        if not isinstance(value, str) or value not in states:
            self.fail(where, f"unknown state {value!r}; use one of the states: {', '.join(states)}", at)
        return value

    def _callbacks(self, value, where: str, allowed: tuple[str, ...], at: tuple = ()) -> tuple[str, ...]:
        names = [value] if isinstance(value, str) else value if isinstance(value, list) else None
        if names is None:
            self.fail(where, f"{value!r} is not a callback name or a list of them", at)
        for name in names:
            if name not in allowed:
                self.fail(where, f"unknown callback {name!r}; use one of {', '.join(allowed)}", at)
        return tuple(names)

    def _template(self, text, where: str, fields: tuple[str, ...], at: tuple = ()) -> str:
        problem = prompt_problem(text, fields)
        if problem:
            self.fail(where, problem, at)
        return text

    def _section(self, raw, key: str, allowed: tuple[str, ...], shape: str) -> dict:
        if not isinstance(raw, dict):
            self.fail(f"field {key!r}", f"needs {shape}", (key,))
        self._known_fields(raw, allowed, key, (key,))
        return raw

    # -- sections -----------------------------------------------------------

    def _intents(self, raw) -> dict[str, tuple[str, ...]]:
        """The dialogue's own intents: new names, each with phrases no other intent has."""
        if not isinstance(raw, dict):
            self.fail("field 'intents'", 'needs a mapping of intent name -> phrases, e.g. pink: ["the pink one", "pink"]', ("intents",))
        intents = {}
        for name, phrases in raw.items():
            where, at = f"intent {name!r}", ("intents", name)
            self._name(name, where, "name the intent, e.g. pink", at)
            if name in SHIPPED_INTENTS:
                self.fail(where, f"is a shipped intent ({SHIPPED_INTENTS_FILE.name}); use it without declaring it, "
                                 f"or give yours another name", at)
            if name in _RESERVED:
                self.fail(where, f"is reserved for the machine ({', '.join(_RESERVED)}); give the intent another name", at)
            if not isinstance(phrases, list) or not phrases:
                self.fail(where, 'needs a list of phrases a person says for it, e.g. ["the pink one", "pink"]', at)
            intents[name] = tuple(self._phrase(p, where, at + (i,)) for i, p in enumerate(phrases))
        _, clash = phrase_owners([("shipped", SHIPPED_INTENTS), ("own", intents)])
        if clash:
            phrase, (first, first_where), (second, _) = clash
            at = ("intents", second, intents[second].index(phrase))
            owner = "listed twice" if first == second else \
                f"also a phrase of {'the shipped ' if first_where == 'shipped' else ''}intent {first!r}"
            self.fail(f"intent {second!r}", f"phrase {phrase!r} is {owner}; a phrase may say one intent only", at)
        if self.sayable:
            self._check_sayable(intents)
        return intents

    def _check_sayable(self, intents: dict[str, tuple[str, ...]]) -> None:
        problems = unsayable(p for phrases in intents.values() for p in phrases)
        for name, phrases in intents.items():
            for index, phrase in enumerate(phrases):
                if phrase in problems:
                    self.fail(f"intent {name!r}", f"phrase {phrase!r}: {problems[phrase]}", ("intents", name, index))

    def _phrase(self, raw, where: str, at: tuple) -> str:
        if not isinstance(raw, str):
            self.fail(where, f"phrase {raw!r} is not text; write the words in quotes", at)
        phrase = normal_phrase(raw)
        problem = phrase_problem(phrase)
        if problem:
            self.fail(where, f"phrase {raw!r} {problem}", at)
        return phrase

    def _states(self, raw) -> dict[str, StateSpec]:
        if not isinstance(raw, dict) or not raw:
            self.fail("field 'states'", "needs a mapping of state name -> {say: ..., resolution: ...}", ("states",))
        states = {}
        for name, body in raw.items():
            where, at = f"state {name!r}", ("states", name)
            self._name(name, where, "rename the state", at)
            if not isinstance(body, dict):
                self.fail(where, "needs a mapping with 'say' and, for a final state, 'resolution'", at)
            self._known_fields(body, _STATE_FIELDS, where, at)
            resolution = body.get("resolution")
            if resolution is not None and resolution not in RESOLUTIONS + TEAM_OUTCOMES:
                self.fail(where, f"resolution {resolution!r} is not one of {', '.join(RESOLUTIONS + TEAM_OUTCOMES)}",
                          at + ("resolution",))
            on_enter = self._callbacks(body["on_enter"], f"{where} on_enter", ACTION_CALLBACKS, at + ("on_enter",)) \
                if "on_enter" in body else ()
            question = self._template(body["question"], f"{where} question", PROMPT_FIELDS, at + ("question",)) \
                if "question" in body else None
            say = self._template(body.get("say"), f"{where} say", PROMPT_FIELDS, at + ("say",))
            states[name] = StateSpec(name, say, resolution, on_enter, question)
        return states

    def _transitions(self, raw, states: dict, intents: dict) -> tuple[TransitionSpec, ...]:
        if not isinstance(raw, list):
            self.fail("field 'transitions'", "needs a list of {trigger, source, dest} (source may be a list of states)", ("transitions",))
        transitions = []
        for index, body in enumerate(raw, start=1):
            where, at = f"transition {index}", ("transitions", index - 1)
            if not isinstance(body, dict):
                self.fail(where, "needs a mapping {trigger: yes, source: STATE, dest: STATE}", at)
            self._known_fields(body, _TRANSITION_FIELDS, where, at)
            trigger = self._trigger(body.get("trigger"), intents, where, at + ("trigger",))
            callbacks = {
                key: self._callbacks(body[key], f"{where} {key}", CONDITION_CALLBACKS if key in ("conditions", "unless") else ACTION_CALLBACKS,
                                     at + (key,))
                for key in ("conditions", "unless", "before", "after") if key in body
            }
            sources = body.get("source") if isinstance(body.get("source"), list) else [body.get("source")]
            dest = self._state_ref(body.get("dest"), states, f"{where} dest", at + ("dest",))
            for source in sources:
                transitions.append(TransitionSpec(trigger, self._state_ref(source, states, f"{where} source", at + ("source",)), dest,
                                                  **callbacks))
        return tuple(transitions)

    def _trigger(self, trigger, intents: dict, where: str, at: tuple) -> str:
        """An intent with phrases, or one of the machine's own triggers."""
        if trigger in COMMON_INTENTS:
            self.fail(where, f"trigger {trigger!r} is understood by every question (the machine handles it); "
                             f"remove this transition, and tune it under '{trigger}:' instead", at)
        if trigger in MACHINE_TRIGGERS or trigger in intents:
            return trigger
        if is_intent_name(trigger):
            self.fail(where, f"trigger {trigger!r} has no phrases (no intent declares it); declare it under intents:, "
                             f"e.g. {trigger}: [\"a phrase\"], or use one of {', '.join(i for i in intents if i not in COMMON_INTENTS)}", at)
        self.fail(where, f"unknown trigger {trigger!r}; use an intent ({', '.join(i for i in intents if i not in COMMON_INTENTS)}) "
                         f"or one of {', '.join(MACHINE_TRIGGERS)}", at)

    def _retry(self, raw, states: dict) -> RetryPolicy:
        raw = self._section(raw, "retry", _RETRY_FIELDS, "{max_tries: N, fallback: STATE, not_understood: PROMPT, no_speech: PROMPT}")
        prompts = {
            trigger: self._template(raw.get(trigger, DEFAULT_REPROMPTS[trigger]), f"retry {trigger}", REPROMPT_FIELDS, ("retry", trigger))
            for trigger in RETRY_TRIGGERS
        }
        return RetryPolicy(
            max_tries=self._whole(raw.get("max_tries", DEFAULT_MAX_TRIES), "retry max_tries", MAX_TRIES, ("retry", "max_tries")),
            fallback=self._state_ref(raw.get("fallback"), states, "retry fallback", ("retry", "fallback")),
            prompts=prompts,
        )

    def _repeat(self, raw) -> RepeatPolicy:
        raw = self._section(raw, "repeat", _REPEAT_FIELDS, "{max: N, say: PROMPT} (or leave it out for the defaults)")
        return RepeatPolicy(
            max=self._whole(raw.get("max", DEFAULT_MAX_REPEATS), "repeat max", MAX_COMMON, ("repeat", "max")),
            say=self._template(raw.get("say", DEFAULT_REPEAT_SAY), "repeat say", REPROMPT_FIELDS, ("repeat", "say")),
        )

    def _wait(self, raw) -> WaitPolicy:
        raw = self._section(raw, "wait", _WAIT_FIELDS, "{seconds: S, max: N, say: PROMPT, again: PROMPT} (or leave it out)")
        seconds = raw.get("seconds", DEFAULT_WAIT_S)
        problem = WAIT_S.problem(seconds)
        if problem:
            self.fail("wait seconds", problem, ("wait", "seconds"))
        return WaitPolicy(
            seconds=float(seconds),
            max=self._whole(raw.get("max", DEFAULT_MAX_WAITS), "wait max", MAX_COMMON, ("wait", "max")),
            say=self._template(raw.get("say", DEFAULT_WAIT_SAY), "wait say", REPROMPT_FIELDS, ("wait", "say")),
            again=self._template(raw.get("again", DEFAULT_WAIT_AGAIN), "wait again", REPROMPT_FIELDS, ("wait", "again")),
        )

    # -- the machine as a whole ----------------------------------------------

    def _check_shape(self, config: DialogueConfig) -> None:
        for name, state in config.states.items():
            where, at = f"state {name!r}", ("states", name)
            triggers = [t.trigger for t in config.outgoing(name) if not t.conditions and not t.unless]
            if config.is_final(name) and state.resolution is None:
                self.fail(where, f"is a final state (no transitions out) without a resolution; add resolution: one of {', '.join(RESOLUTIONS)}", at)
            if not config.is_final(name) and state.resolution is not None:
                self.fail(where, "has a resolution but also transitions out; a final state ends the dialogue, so remove one of them", at)
            if NEXT in triggers and config.listens(name):
                self.fail(where, f"mixes '{NEXT}' (go on without listening) with answer triggers; split it into two states", at)
            duplicates = {t for t in triggers if triggers.count(t) > 1}
            if duplicates:
                self.fail(where, f"has two unconditional transitions for {sorted(duplicates)[0]!r}; keep one", at)
            self._check_on_enter(config, name)
            if state.question is not None and not config.listens(name):
                self.fail(where, "has a 'question' but listens for no answer; only a question state re-asks, so remove it", at)
            if config.listens(name):
                self._check_question(config, name)
        if not config.is_final(config.retry.fallback):
            self.fail("retry fallback", f"state {config.retry.fallback!r} is not a final state; name a state with a resolution and no transitions out",
                      ("retry", "fallback"))
        self._check_no_silent_loop(config)

    def _check_question(self, config: DialogueConfig, name: str) -> None:
        """A question listens for at least one intent, and a yes/no question for both yes and no."""
        answers = config.answers(name)
        if not answers:
            self.fail(f"state {name!r}", "is a question with transitions only for answers that do not count; "
                                         "add one for an intent (yes, no or the dialogue's own)", ("states", name))
        if set(answers) & set(ANSWER_TRIGGERS):
            for answer in ANSWER_TRIGGERS:
                if answer not in answers:
                    self.fail(f"state {name!r}", f"is a question with no transition for {answer!r}; add one (a yes/no question needs both)",
                              ("states", name))

    def _check_on_enter(self, config: DialogueConfig, name: str) -> None:
        """Exactly one callback moves a state on: listen (question), proceed (then), resolve (final)."""
        on_enter = config.states[name].on_enter
        if not on_enter:
            return
        at = ("states", name, "on_enter")
        kind, driver = ("a final state", "resolve") if config.is_final(name) else \
            ("a question", "listen") if config.listens(name) else ("a 'next' state", "proceed")
        if driver not in on_enter:
            self.fail(f"state {name!r} on_enter", f"is {kind}, so it must name {driver!r}; add it after 'say'", at)
        for other in {"listen", "proceed", "resolve"} - {driver}:
            if other in on_enter:
                self.fail(f"state {name!r} on_enter", f"is {kind}, so {other!r} does not belong there; use {driver!r}", at)

    def _check_no_silent_loop(self, config: DialogueConfig) -> None:
        """A loop of 'next' transitions would talk forever without listening."""
        for start in config.states:
            seen, state = set(), start
            while state not in seen:
                seen.add(state)
                nexts = [t.dest for t in config.outgoing(state) if t.trigger == NEXT]
                if not nexts:
                    break
                state = nexts[0]
            else:
                self.fail(f"state {start!r}", f"starts a loop of '{NEXT}' transitions that never listens or ends; break the loop",
                          ("states", start))

    def _check_reachable(self, config: DialogueConfig) -> None:
        reached, frontier = {config.initial}, [config.initial]
        while frontier:
            state = frontier.pop()
            for transition in config.outgoing(state):
                if transition.dest not in reached:
                    reached.add(transition.dest)
                    frontier.append(transition.dest)
        if any(config.listens(s) for s in reached):
            reached.add(config.retry.fallback)
        for name in config.states:
            if name not in reached:
                self.fail(f"state {name!r}", f"is never reached from the initial state {config.initial!r}; add a transition to it or remove it",
                          ("states", name))

    def _check_intents_used(self, config: DialogueConfig) -> None:
        used = {t.trigger for t in config.transitions}
        for name in config.own_intents:
            if name not in used:
                self.fail(f"intent {name!r}", "is declared but no transition triggers on it; use it or remove it", ("intents", name))


@dataclass(frozen=True)
class PromptFields:
    """The words a prompt may use for one object, e.g. pink_bar -> "pink bar", "pink"."""

    object: str
    issue: str = ""
    part: str = field(init=False)
    colour: str = field(init=False)

    def __post_init__(self) -> None:
        words = self.object.replace("-", "_").split("_")
        object.__setattr__(self, "part", " ".join(w for w in words if w))
        object.__setattr__(self, "colour", words[0] if words else "")

    def as_dict(self) -> dict[str, str]:
        return {"object": self.object, "part": self.part, "colour": self.colour, "issue": self.issue}


SHIPPED_DIR = Path(__file__).with_name("configs")


class DialogueLibrary:
    """The dialogues known to a run: the shipped ones, then any extra folders.

    A config in an extra folder with the same ``issue`` replaces the shipped
    one, so a user can change a dialogue, or add a fault type, with no code.
    Two dialogues may declare the same intent (their phrases add up), but a
    phrase says one intent in the whole library: a recogniser that learns
    every intent (:meth:`intents`) must not be taught one phrase twice.
    """

    def __init__(self, extra_dirs: list[str | Path] = (), include_shipped: bool = True) -> None:
        self.configs: dict[str, DialogueConfig] = {}
        self.replaced: list[tuple[DialogueConfig, DialogueConfig]] = []  # (the new one, the one it replaces)
        folders = ([SHIPPED_DIR] if include_shipped else []) + [Path(d) for d in extra_dirs]
        for folder in folders:
            self._load_folder(folder)
        self._check_phrases_across()

    def intents(self) -> dict[str, tuple[str, ...]]:
        """Every intent the library's dialogues use or declare (the shipped yes / no / repeat / wait too) -> its phrases."""
        merged = {name: list(phrases) for name, phrases in SHIPPED_INTENTS.items()}
        for issue in self.issues():
            for name, phrases in self.configs[issue].own_intents.items():
                merged.setdefault(name, []).extend(p for p in phrases if p not in merged[name])
        return {name: tuple(phrases) for name, phrases in merged.items()}

    def contexts(self) -> list[Context]:
        """Each question's context in every dialogue, in issue then state order (what a recogniser will be asked)."""
        return [config.context(state) for config in map(self.require, self.issues()) for state in config.states
                if config.listens(state)]

    def _check_phrases_across(self) -> None:
        owners: dict[str, tuple[str, str]] = {}
        for issue in self.issues():
            config = self.configs[issue]
            for name, phrases in config.own_intents.items():
                for phrase in phrases:
                    intent, path = owners.setdefault(phrase, (name, config.path))
                    if intent != name:
                        raise DialogueConfigError(f"{config.path}: intent {name!r}: phrase {phrase!r} is also a phrase of "
                                                  f"intent {intent!r} in {path}; a phrase may say one intent only")

    def _load_folder(self, folder: Path) -> None:
        if not folder.is_dir():
            raise DialogueConfigError(f"{folder}: no such dialogue folder; give a folder of .yaml dialogue configs")
        found: dict[str, DialogueConfig] = {}
        for path in sorted(folder.glob("*.y*ml")):
            config = load_config(path)
            if config.issue in found:
                raise DialogueConfigError(
                    f"{path}: issue {config.issue!r} is also declared by {found[config.issue].path}; one dialogue per issue in a folder"
                )
            found[config.issue] = config
        self.replaced += [(config, self.configs[issue]) for issue, config in found.items() if issue in self.configs]
        self.configs.update(found)

    def issues(self) -> list[str]:
        return sorted(self.configs)

    def get(self, issue: str) -> DialogueConfig | None:
        return self.configs.get(issue)

    def fallback_for(self, issue: str) -> str:
        """The resolution an issue takes when nobody talks it through: its dialogue's declared
        fallback, else the failure dialogue's, else robot_retry.  The one place that chooses it."""
        config = self.get(issue) or self.get(FAILURE_ISSUE)
        return config.fallback_resolution if config else ROBOT_RETRY

    def require(self, issue: str) -> DialogueConfig:
        config = self.get(issue)
        if config is None:
            raise DialogueConfigError(
                f"no dialogue for issue {issue!r}; known: {', '.join(self.issues())} (add ISSUE.yaml to a --dialogues folder)"
            )
        return config
