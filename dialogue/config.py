"""A fault dialogue as data: load one YAML file and check it completely.

A dialogue config names its states (what the robot says in each, and the
resolution of the final ones), the transitions between them (fired by the
human's answer), and what happens when an answer is not understood or not
heard.  Everything is checked here, before a machine is built, so that a
mistake in a config is reported as one line naming the file, the state or
field, and what to do, instead of surfacing mid-conversation.
"""

from __future__ import annotations

import re
import string
from dataclasses import dataclass, field
from pathlib import Path

from kit.errors import InputError
from architecture.messages import RESOLUTIONS
from kit.validation import number_problem
from kit.yaml_lines import parse_yaml, read_text
from dialogue.answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES

#: the answer triggers a question state listens for
ANSWER_TRIGGERS = (YES, NO)
#: triggers for answers that do not count; the retry policy handles them
RETRY_TRIGGERS = (NOT_UNDERSTOOD, NO_SPEECH)
#: fired right after the robot has spoken, with no listening (e.g. "thank you")
NEXT = "next"
TRIGGERS = ANSWER_TRIGGERS + RETRY_TRIGGERS + (NEXT,)

#: what a prompt template may name; `question` only in a re-prompt
PROMPT_FIELDS = ("object", "part", "colour", "issue")
REPROMPT_FIELDS = PROMPT_FIELDS + ("question",)

#: callbacks a config may name; machine.DialogueSession implements each one
ACTION_CALLBACKS = ("say", "listen", "proceed", "resolve", "reprompt")
CONDITION_CALLBACKS = ("tries_left",)
CALLBACKS = ACTION_CALLBACKS + CONDITION_CALLBACKS

DEFAULT_MAX_TURNS = 12
DEFAULT_MAX_TRIES = 3
#: documented ranges: a dialogue longer than this is a config mistake, not a conversation
MAX_TURNS_RANGE = (1, 100)
MAX_TRIES_RANGE = (1, 10)
DEFAULT_REPROMPTS = {
    NOT_UNDERSTOOD: "Sorry, I did not understand. {question} Please answer yes or no.",
    NO_SPEECH: "I did not hear an answer. {question} Please answer yes or no.",
}
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_TOP_FIELDS = ("issue", "description", "initial", "states", "transitions", "retry", "max_turns")
_STATE_FIELDS = ("say", "question", "resolution", "on_enter")
_TRANSITION_FIELDS = ("trigger", "source", "dest", "conditions", "unless", "before", "after")
_RETRY_FIELDS = ("max_tries", "fallback") + RETRY_TRIGGERS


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
class DialogueConfig:
    issue: str
    path: str
    initial: str
    states: dict[str, StateSpec]
    transitions: tuple[TransitionSpec, ...]
    retry: RetryPolicy
    description: str = ""
    max_turns: int = DEFAULT_MAX_TURNS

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


def load_config(path: str | Path) -> DialogueConfig:
    """Read and validate one dialogue file; raise DialogueConfigError on any fault."""
    return parse_config(read_text(path, "dialogue file", DialogueConfigError), str(path))


def parse_config(text: str, path: str = "<dialogue>") -> DialogueConfig:
    return _Validator(path).build(_parse_yaml(text, path))


def _parse_yaml(text: str, path: str) -> dict:
    data = parse_yaml(text, path, DialogueConfigError, yes_no_words=True)
    if not isinstance(data, dict):
        raise DialogueConfigError(f"{path}: a dialogue config must be a YAML mapping with fields {', '.join(_TOP_FIELDS)}")
    return data


class _Validator:
    """Turns parsed YAML into a DialogueConfig, failing on the first fault found."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, where: str, what: str) -> None:
        raise DialogueConfigError(f"{self.path}: {where}: {what}")

    def build(self, data: dict) -> DialogueConfig:
        self._known_fields(data, _TOP_FIELDS, "top level")
        issue = self._name(data.get("issue"), "field 'issue'", "name the fault type, e.g. issue: missed")
        states = self._states(data.get("states"))
        transitions = self._transitions(data.get("transitions"), states)
        initial = self._state_ref(data.get("initial"), states, "field 'initial'")
        retry = self._retry(data.get("retry"), states)
        config = DialogueConfig(
            issue=issue,
            path=self.path,
            initial=initial,
            states=states,
            transitions=transitions,
            retry=retry,
            description=str(data.get("description", "")).strip(),
            max_turns=self._whole(data.get("max_turns", DEFAULT_MAX_TURNS), "field 'max_turns'", MAX_TURNS_RANGE),
        )
        self._check_shape(config)
        self._check_reachable(config)
        return config

    # -- fields -------------------------------------------------------------

    def _known_fields(self, mapping: dict, allowed: tuple[str, ...], where: str) -> None:
        for key in mapping:
            if key not in allowed:
                self.fail(where, f"unknown field {key!r}; expected one of {', '.join(allowed)}")

    def _name(self, value, where: str, hint: str) -> str:
        if not isinstance(value, str) or not _NAME.match(value):
            self.fail(where, f"{value!r} is not a lower-case name (letters, digits, _); {hint}")
        return value

    def _whole(self, value, where: str, bounds: tuple[int, int]) -> int:
        problem = number_problem(value, *bounds, whole=True)
        if problem:
            self.fail(where, problem)
        return value

    def _state_ref(self, value, states: dict, where: str) -> str:
        if not isinstance(value, str) or value not in states:
            self.fail(where, f"unknown state {value!r}; use one of the states: {', '.join(states)}")
        return value

    def _callbacks(self, value, where: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
        names = [value] if isinstance(value, str) else value if isinstance(value, list) else None
        if names is None:
            self.fail(where, f"{value!r} is not a callback name or a list of them")
        for name in names:
            if name not in allowed:
                self.fail(where, f"unknown callback {name!r}; use one of {', '.join(allowed)}")
        return tuple(names)

    def _template(self, text, where: str, fields: tuple[str, ...]) -> str:
        if not isinstance(text, str) or not text.strip():
            self.fail(where, "needs a non-empty prompt text (what the robot says)")
        try:
            named = [name for _, name, _, _ in string.Formatter().parse(text) if name is not None]
        except ValueError as err:
            self.fail(where, f"prompt {text!r} is not a valid template ({err}); write braces only around a field name")
        for name in named:
            if name not in fields:
                self.fail(where, f"prompt names unknown field {{{name}}}; use {', '.join('{' + f + '}' for f in fields)}")
        return text

    # -- sections -----------------------------------------------------------

    def _states(self, raw) -> dict[str, StateSpec]:
        if not isinstance(raw, dict) or not raw:
            self.fail("field 'states'", "needs a mapping of state name -> {say: ..., resolution: ...}")
        states = {}
        for name, body in raw.items():
            where = f"state {name!r}"
            self._name(name, where, "rename the state")
            if not isinstance(body, dict):
                self.fail(where, "needs a mapping with 'say' and, for a final state, 'resolution'")
            self._known_fields(body, _STATE_FIELDS, where)
            resolution = body.get("resolution")
            if resolution is not None and resolution not in RESOLUTIONS:
                self.fail(where, f"resolution {resolution!r} is not one of {', '.join(RESOLUTIONS)}")
            on_enter = self._callbacks(body["on_enter"], f"{where} on_enter", ACTION_CALLBACKS) if "on_enter" in body else ()
            question = self._template(body["question"], f"{where} question", PROMPT_FIELDS) if "question" in body else None
            states[name] = StateSpec(name, self._template(body.get("say"), f"{where} say", PROMPT_FIELDS), resolution, on_enter, question)
        return states

    def _transitions(self, raw, states: dict) -> tuple[TransitionSpec, ...]:
        if not isinstance(raw, list):
            self.fail("field 'transitions'", "needs a list of {trigger, source, dest} (source may be a list of states)")
        transitions = []
        for index, body in enumerate(raw, start=1):
            where = f"transition {index}"
            if not isinstance(body, dict):
                self.fail(where, "needs a mapping {trigger: yes, source: STATE, dest: STATE}")
            self._known_fields(body, _TRANSITION_FIELDS, where)
            trigger = body.get("trigger")
            if trigger not in TRIGGERS:
                self.fail(where, f"unknown trigger {trigger!r}; use one of {', '.join(TRIGGERS)}")
            callbacks = {
                key: self._callbacks(body[key], f"{where} {key}", CONDITION_CALLBACKS if key in ("conditions", "unless") else ACTION_CALLBACKS)
                for key in ("conditions", "unless", "before", "after") if key in body
            }
            sources = body.get("source") if isinstance(body.get("source"), list) else [body.get("source")]
            dest = self._state_ref(body.get("dest"), states, f"{where} dest")
            for source in sources:
                transitions.append(TransitionSpec(trigger, self._state_ref(source, states, f"{where} source"), dest, **callbacks))
        return tuple(transitions)

    def _retry(self, raw, states: dict) -> RetryPolicy:
        if not isinstance(raw, dict):
            self.fail("field 'retry'", "needs {max_tries: N, fallback: STATE, not_understood: PROMPT, no_speech: PROMPT}")
        self._known_fields(raw, _RETRY_FIELDS, "retry")
        prompts = {
            trigger: self._template(raw.get(trigger, DEFAULT_REPROMPTS[trigger]), f"retry {trigger}", REPROMPT_FIELDS)
            for trigger in RETRY_TRIGGERS
        }
        return RetryPolicy(
            max_tries=self._whole(raw.get("max_tries", DEFAULT_MAX_TRIES), "retry max_tries", MAX_TRIES_RANGE),
            fallback=self._state_ref(raw.get("fallback"), states, "retry fallback"),
            prompts=prompts,
        )

    # -- the machine as a whole ----------------------------------------------

    def _check_shape(self, config: DialogueConfig) -> None:
        for name, state in config.states.items():
            where = f"state {name!r}"
            triggers = [t.trigger for t in config.outgoing(name) if not t.conditions and not t.unless]
            if config.is_final(name) and state.resolution is None:
                self.fail(where, f"is a final state (no transitions out) without a resolution; add resolution: one of {', '.join(RESOLUTIONS)}")
            if not config.is_final(name) and state.resolution is not None:
                self.fail(where, "has a resolution but also transitions out; a final state ends the dialogue, so remove one of them")
            if NEXT in triggers and config.listens(name):
                self.fail(where, f"mixes '{NEXT}' (go on without listening) with answer triggers; split it into two states")
            duplicates = {t for t in triggers if triggers.count(t) > 1}
            if duplicates:
                self.fail(where, f"has two unconditional transitions for {sorted(duplicates)[0]!r}; keep one")
            self._check_on_enter(config, name)
            if state.question is not None and not config.listens(name):
                self.fail(where, "has a 'question' but listens for no answer; only a question state re-asks, so remove it")
            if config.listens(name):
                for answer in ANSWER_TRIGGERS:
                    if answer not in (t.trigger for t in config.outgoing(name)):
                        self.fail(where, f"is a question with no transition for {answer!r}; add one (every question needs yes and no)")
        if not config.is_final(config.retry.fallback):
            self.fail("retry fallback", f"state {config.retry.fallback!r} is not a final state; name a state with a resolution and no transitions out")
        self._check_no_silent_loop(config)

    def _check_on_enter(self, config: DialogueConfig, name: str) -> None:
        """Exactly one callback moves a state on: listen (question), proceed (then), resolve (final)."""
        on_enter = config.states[name].on_enter
        if not on_enter:
            return
        kind, driver = ("a final state", "resolve") if config.is_final(name) else \
            ("a question", "listen") if config.listens(name) else ("a 'next' state", "proceed")
        if driver not in on_enter:
            self.fail(f"state {name!r} on_enter", f"is {kind}, so it must name {driver!r}; add it after 'say'")
        for other in {"listen", "proceed", "resolve"} - {driver}:
            if other in on_enter:
                self.fail(f"state {name!r} on_enter", f"is {kind}, so {other!r} does not belong there; use {driver!r}")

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
                self.fail(f"state {start!r}", f"starts a loop of '{NEXT}' transitions that never listens or ends; break the loop")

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
                self.fail(f"state {name!r}", f"is never reached from the initial state {config.initial!r}; add a transition to it or remove it")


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
    """

    def __init__(self, extra_dirs: list[str | Path] = (), include_shipped: bool = True) -> None:
        self.configs: dict[str, DialogueConfig] = {}
        folders = ([SHIPPED_DIR] if include_shipped else []) + [Path(d) for d in extra_dirs]
        for folder in folders:
            self._load_folder(folder)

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
        self.configs.update(found)

    def issues(self) -> list[str]:
        return sorted(self.configs)

    def get(self, issue: str) -> DialogueConfig | None:
        return self.configs.get(issue)

    def require(self, issue: str) -> DialogueConfig:
        config = self.get(issue)
        if config is None:
            raise DialogueConfigError(
                f"no dialogue for issue {issue!r}; known: {', '.join(self.issues())} (add ISSUE.yaml to a --dialogues folder)"
            )
        return config
