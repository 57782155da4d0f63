"""A fault dialogue as data: load one YAML file, checked completely by its schema.

A dialogue config names its states (what the robot says in each, and the
resolution of the final ones), the transitions between them (fired by the
intent of the human's answer: ``yes``, ``no``, or one of the dialogue's own
``intents`` with their phrases), and what happens when an answer is not
understood or not heard.  ``repeat`` and ``wait`` are understood by every
question; the machine generates their transitions, bounded by ``repeat``
and ``wait``.  Everything is checked by :class:`~dialogue.schema.DialogueFile`,
the fields and the machine as a whole, before a machine is built, so that a
mistake in a config is reported as one line naming the file and line,
the field, and what to do, instead of surfacing mid-conversation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from kit.errors import InputError
from architecture.messages import FAILURE_ISSUE, ROBOT_RETRY
from kit.schema import parse
from kit.yaml_lines import read_text
from dialogue.answers import SHIPPED_INTENTS, Context, context
from dialogue.schema import (ACTION_CALLBACKS, ANSWER_TRIGGERS, CONDITION_CALLBACKS, MACHINE_TRIGGERS,  # noqa: F401
                             NEXT, PROMPT_FIELDS, REPROMPT_FIELDS, RETRY_TRIGGERS, DialogueFile, MachineShape,
                             RepeatFile, TransitionSpec, WaitFile)

CALLBACKS = ACTION_CALLBACKS + CONDITION_CALLBACKS


class DialogueConfigError(InputError):
    """A dialogue config that cannot be used; the message says where and what to do."""


@dataclass(frozen=True)
class StateSpec:
    """One state as the machine reads it (from a checked :class:`~dialogue.schema.StateFile`)."""

    name: str
    say: str
    resolution: str | None = None
    on_enter: tuple[str, ...] = ()   # empty: the machine picks by the state's kind
    question: str | None = None       # what a re-prompt asks again; None: all of `say`


@dataclass(frozen=True)
class RetryPolicy:
    """Answers that do not count re-prompt; after ``max_tries`` of them, ``fallback``."""

    max_tries: int
    fallback: str
    prompts: dict[str, str]


@dataclass(frozen=True)
class DialogueConfig(MachineShape):
    issue: str
    path: str
    initial: str
    states: dict[str, StateSpec]
    transitions: tuple[TransitionSpec, ...]
    retry: RetryPolicy
    description: str = ""
    max_turns: int = DialogueFile.model_fields["max_turns"].default
    #: the dialogue's own intents (intent -> phrases), beside the shipped ones
    own_intents: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    repeat: RepeatFile = RepeatFile()
    wait: WaitFile = WaitFile()

    @property
    def edges(self) -> tuple[TransitionSpec, ...]:
        return self.transitions

    @property
    def intents(self) -> dict[str, tuple[str, ...]]:
        """Every intent this dialogue understands, with its phrases: the shipped ones and its own."""
        return {**SHIPPED_INTENTS, **self.own_intents}

    def context(self, state: str) -> Context:
        """What the question in ``state`` understands: its answers' intents, repeat and wait."""
        intents = self.intents
        return context(f"{self.issue}.{state}", {name: intents[name] for name in self.answers(state)})

    @property
    def final_states(self) -> list[str]:
        return [name for name in self.states if self.is_final(name)]

    @property
    def fallback_resolution(self) -> str:
        return self.states[self.retry.fallback].resolution  # validated to exist

    @classmethod
    def of(cls, file: DialogueFile, path: str) -> "DialogueConfig":
        """The config a checked file declares."""
        return cls(
            issue=file.issue,
            path=path,
            initial=file.initial,
            states={name: StateSpec(name, state.say, state.resolution, tuple(state.on_enter or ()), state.question)
                    for name, state in file.states.items()},
            transitions=file.edges,
            retry=RetryPolicy(file.retry.max_tries, file.retry.fallback,
                              {trigger: getattr(file.retry, trigger) for trigger in RETRY_TRIGGERS}),
            description=file.description.strip(),
            max_turns=file.max_turns,
            own_intents=MappingProxyType({name: tuple(phrases) for name, phrases in file.intents.items()}),
            repeat=file.repeat,
            wait=file.wait,
        )


def load_config(path: str | Path, sayable: bool = False) -> DialogueConfig:
    """Read and validate one dialogue file; raise DialogueConfigError on any fault.

    ``sayable`` also asks espeak-ng whether it can say each of the
    dialogue's own phrases (``hrc dialogue check``; a few tenths of a second).
    """
    return parse_config(read_text(path, "dialogue file", DialogueConfigError), str(path), sayable)


def parse_config(text: str, path: str = "<dialogue>", sayable: bool = False) -> DialogueConfig:
    """The file against :class:`~dialogue.schema.DialogueFile` (its fields, then the machine as a whole)."""
    file = parse(DialogueFile, text, path, DialogueConfigError, context={"sayable": sayable}, yes_no_words=True)
    return DialogueConfig.of(file, path)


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
