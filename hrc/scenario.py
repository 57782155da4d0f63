"""Scenario files: which tree, which scene, what the simulated human does,
and what the human answers.  Validated with errors naming file and field.

    name: paper
    tree: ../trees/eket.yaml              # paths are relative to this file
    scene: ../../sim/scenes/eket.yaml
    robot_voice: en-us
    human:                                # the human's physical actions
      - {when: {object: pink_bar, step: 5}, do: take_from_gripper}
    answers:                              # spoken answers, per fault, in order
      - {object: pink_bar, issue: dropped, say: [no, yes], voice: en-us+f3}
      - {object: yellow_bar, issue: dropped, say: [{say: "sure, go ahead", voice: en-gb-scotland, rate: 140, means: yes}]}
      - {object: blue_leg, issue: missed, wav: [../../audio_fixtures/yes_us_150.wav]}
      - {object: purple_top, issue: unreachable, say: [no, no], times: 4}   # each of 4 attempts
    expect:                               # optional: what a correct run shows
      faults: [[pink_bar, dropped, human_finish], ...]
      placed: [green_leg, pink_bar]

An answer's ``means`` is the intent it should be heard as; a run with
``expect`` lists every answer heard as another intent as a difference.
A plain text answer that is one of an intent's phrases ("no thanks")
means that intent without saying so.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import BeforeValidator, Discriminator, Field, Tag, ValidationInfo, field_validator, model_validator

from kit.errors import InputError
from kit.schema import Bounds, Name, Problem, Schema, Text, load
from architecture.loader import load_tree_spec
from architecture.messages import FAILURE_ISSUE, RESOLUTIONS
from dialogue.answers import INTENT_NAME, SHIPPED_INTENTS, normal_phrase
from sim.human_rules import HumanRuleFile
from speech.audio_source import read_wav

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "data" / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "paper.yaml"

#: the documented range of every number in a scenario file
CYCLE_S = Bounds(0.01, 0.1)        # the tree's cycle: 10-100 Hz (the paper's 20 Hz is 0.05)
MAX_SIM_S = Bounds(1.0, 3600.0)    # the simulated time a run may take
MAX_WALL_S = Bounds(1.0, 7200.0)   # the wall-clock time a run may take, whatever happens inside it
RATE = Bounds(80, 450, whole=True)  # words per minute, espeak-ng's useful range
TIMES = Bounds(1, 20, whole=True)  # attempts of one fault these answers cover (a leaf has 4)
NOT_UNDERSTOOD = Bounds(0, 1000, whole=True)


class ScenarioError(InputError):
    """A scenario file that cannot be run."""


def occurring_issues(faults_file: str | Path | None = None) -> list[str]:
    """The issues a run can raise: the faults the monitors watch for, and a failed motion."""
    from sim.monitor import load_faults

    return sorted(set(load_faults(faults_file).names()) | {FAILURE_ISSUE})


_VOICES_CHECKED: set[str] = set()


def voice_problem(voice: str) -> str | None:
    """Why espeak-ng cannot speak with ``voice``, or None; checked at load, not 9 s into a run."""
    if voice in _VOICES_CHECKED:
        return None
    try:
        done = subprocess.run(["espeak-ng", "-v", voice, "-q", "yes"], capture_output=True, timeout=30)
    except FileNotFoundError:
        raise ScenarioError("espeak-ng is not installed; run ./scripts/install.sh (it installs espeak-ng)") from None
    except subprocess.TimeoutExpired:
        raise ScenarioError(f"espeak-ng did not answer within 30 s when checking voice {voice!r}") from None
    if done.returncode != 0:
        return f"espeak-ng has no voice {voice!r}; list them with 'espeak-ng --voices'"
    _VOICES_CHECKED.add(voice)
    return None


@dataclass(frozen=True)
class SpokenAnswer:
    """One answer the human gives: a recorded WAV, or text spoken by a voice."""

    wav: Path | None = None
    text: str | None = None
    voice: str = "en-us"
    rate: int = 150
    means: str | None = None   # the intent it should be heard as; None: not checked


@dataclass
class FaultAnswers:
    object: str
    issue: str
    answers: list[SpokenAnswer]


@dataclass
class Scenario:
    name: str
    path: Path
    tree: Path
    scene: Path | None
    description: str = ""
    robot_voice: str | None = None
    #: a team's robots each speak in a voice of their own (robot name -> espeak-ng voice)
    robot_voices: dict[str, str] = field(default_factory=dict)
    robot_rate: int | None = None
    cycle_s: float = 0.05
    max_sim_s: float = 900.0
    max_wall_s: float = 1800.0
    human: list = field(default_factory=list)
    answers: list[FaultAnswers] = field(default_factory=list)
    dialogues: Path | None = None
    needs_human: list[str] | None = None
    expect: dict = field(default_factory=dict)
    faults: Path | None = None


# -- the schema -------------------------------------------------------------------

def _listed(value: Any) -> Any:
    """One value where a list goes is a list of one."""
    return value if isinstance(value, list) or value is None else [value]


def _word(value: Any) -> Any:
    """YAML reads a bare yes / no as a boolean: take it back as the word."""
    return ("yes" if value else "no") if isinstance(value, bool) else value


def _said(value: Any) -> str:
    value = _word(value)
    if not isinstance(value, str) or not value.strip():
        raise ValueError('must be the words the human says, e.g. "sure, go ahead"')
    return value


Said = Annotated[str, BeforeValidator(_said), Field(min_length=1, max_length=200)]
def _named(check, what: str):
    def validate(value: Any) -> str:
        value = _word(value)
        if not isinstance(value, str) or not check(value):
            raise ValueError(f"{value!r} is not {what}")
        return value
    return BeforeValidator(validate)


VOICE_NAME = r"^[A-Za-z0-9_+-]{1,40}$"
Voice = Annotated[str, _named(lambda v: re.match(VOICE_NAME, v), "an espeak-ng voice name; list them with "
                              "'espeak-ng --voices'"), Field(pattern=VOICE_NAME)]
Intent = Annotated[str, _named(INTENT_NAME.match, "an intent name, e.g. yes, no, repeat"), Field(pattern=INTENT_NAME.pattern)]


class SpokenFile(Schema):
    """One answer written out: what is said, by which voice, at what rate, meaning which intent."""

    say: Said = Field(description="the words the human says, e.g. \"sure, go ahead\"")
    voice: Voice | None = Field(None, description="the espeak-ng voice (default: the answer's `voice`)")
    rate: RATE.typed(optional=True, description="words per minute (default: the answer's `rate`)")
    means: Intent | None = Field(None, description="the intent it should be heard as (`yes`, `no`, `repeat`, a "
                                 "dialogue's own); default: the shipped intent whose phrase it is, if any")

    @model_validator(mode="after")
    def _voice_exists(self) -> "SpokenFile":
        problem = voice_problem(self.voice) if self.voice else None
        if problem:
            raise Problem(("voice",), problem)
        return self


def _context(info: ValidationInfo) -> dict:
    return info.context if info.context is not None else {}


def _file(value: str, info: ValidationInfo, folder: bool = False) -> Path:
    path = (_context(info)["base"] / value).resolve()
    if not (path.is_dir() if folder else path.is_file()):
        kind = "folder" if folder else "file"
        raise ValueError(f"{value} is no {kind} (paths are relative to the scenario file); check the path")
    return path


class AnswerFile(Schema):
    """What the human says to one fault, in order: recorded WAVs, or text spoken by an espeak-ng voice."""

    object: Name = Field(description="the part the fault is about (a leaf's object in the tree)")
    issue: Name = Field(description="the fault's name (one the faults file declares, or `failure`)")
    say: Annotated[list[Annotated[Union[Annotated[Said, Tag("text")], Annotated[SpokenFile, Tag("spoken")]],
                                  Discriminator(lambda item: "spoken" if isinstance(item, dict) else "text")]],
                   BeforeValidator(_listed)] | None = Field(
        None, max_length=20, description="answers as text (`yes`, `no`, `yeah`, any words) spoken by `voice` at "
        "`rate`, each a plain text or `{say, voice, rate, means}`")
    wav: Annotated[list[Annotated[str, Field(min_length=1, max_length=4096)]], BeforeValidator(_listed)] | None = Field(
        None, max_length=20, description="answers as mono 16-bit PCM WAV files (relative to the scenario)")
    voice: Voice = Field("en-us", description="the espeak-ng voice of `say` (see `espeak-ng --voices`)")
    rate: RATE.typed(default=150, description="words per minute of `say`")
    times: TIMES.typed(default=1, description="how many attempts of this fault these answers cover, each in turn")

    @field_validator("object", "issue")
    @classmethod
    def _used_in_this_run(cls, name: str, info: ValidationInfo) -> str:
        key, why = {"object": ("objects", "is no leaf's object in the tree"),
                    "issue": ("issues", "is not a fault the robot can report")}[info.field_name]
        known = _context(info).get(key)
        if known is not None and name not in known:
            hint = " (or declare it in a faults file: faults:)" if key == "issues" else ""
            raise ValueError(f"{name!r} {why}, so these answers would never be used; use one of {', '.join(known)}{hint}")
        return name

    @field_validator("wav")
    @classmethod
    def _readable(cls, wavs: list[str] | None, info: ValidationInfo) -> list[str] | None:
        for index, wav in enumerate(wavs or ()):
            try:
                read_wav(_file(wav, info))
            except (InputError, ValueError) as err:
                raise Problem((index,), str(err)) from None
        return wavs

    @model_validator(mode="after")
    def _one_kind(self) -> "AnswerFile":
        if self.say is not None and self.wav is not None:
            raise ValueError("give either wav or say, not both")
        if self.say is not None:
            problem = voice_problem(self.voice)
            if problem:
                raise Problem(("voice",), problem)
        return self


class ExpectFile(Schema):
    """What a correct run of the scenario shows; `hrc run` compares (summary `expected`)."""

    faults: list[tuple[Name, Name, Literal[RESOLUTIONS]]] | None = Field(
        None, max_length=1000, description="every fault in order, as [object, issue, resolution]")
    placed: list[Name] | None = Field(None, max_length=1000, description="the parts at their places at the end")
    given_up: list[Name] | None = Field(None, max_length=1000, description="the leaves given up")
    not_understood: NOT_UNDERSTOOD.typed(optional=True, description="how many answers were not understood")

    @model_validator(mode="after")
    def _names_of_this_run(self, info: ValidationInfo) -> "ExpectFile":
        objects, leaves = _context(info).get("objects"), _context(info).get("leaves")
        issues = _context(info).get("issues")
        checks = [(("faults", i, 0), f[0], objects, "is no leaf's object in the tree") for i, f in enumerate(self.faults or ())]
        checks += [(("faults", i, 1), f[1], issues, "is not a fault the robot can report") for i, f in enumerate(self.faults or ())]
        checks += [(("placed", i), name, objects, "is no leaf's object in the tree") for i, name in enumerate(self.placed or ())]
        checks += [(("given_up", i), name, leaves, "is not a leaf of the tree") for i, name in enumerate(self.given_up or ())]
        for path, name, known, what in checks:
            if known is not None and name not in known:
                raise Problem(path, f"{name!r} {what}, so this can never be met; use one of {', '.join(known)}")
        return self


class ScenarioFile(Schema):
    """A scenario (`data/scenarios/paper.yaml`): which tree and scene, what the simulated human does and says.

    Paths are relative to the scenario file."""

    name: Name | None = Field(None, description="the scenario's name, also part of its run id on the bus (default: the file's name)")
    description: Text = Field("", description="what the scenario shows, for people")
    tree: str = Field(description="the task tree file")
    scene: str | None = Field(None, validate_default=True, description="the scene file (default: sim/scenes/eket.yaml)")
    faults: str | None = Field(None, validate_default=True, description="a faults file declaring the fault types the monitors watch for "
                               "(default: sim/faults.yaml); `hrc run --faults` overrides it")
    dialogues: str | None = Field(None, description="a folder of extra dialogue configs, one per issue; a dialogue for an "
                                  "issue the shipped ones handle replaces it (with a warning)")
    robot_voice: Voice | None = Field(None, description="the espeak-ng voice the robot speaks with (default en-us)")
    robot_voices: dict[Name, Voice] = Field({}, max_length=4, description="a team (a scene with robots): each robot's own "
                                            "voice, e.g. {A: en-us, B: en-gb}; a robot not named speaks with robot_voice")
    robot_rate: RATE.typed(optional=True, description="the robot's words per minute (default 150)")
    cycle_s: CYCLE_S.typed(default=0.05, description="the tree's cycle, simulated s (20 Hz = 0.05)")
    max_sim_s: MAX_SIM_S.typed(default=900.0, description="simulated s a run may take; past it the run stops, exit 1")
    max_wall_s: MAX_WALL_S.typed(default=1800.0, description="wall-clock s a run may take; past it the run stops, exit 1")
    needs_human: list[Name] | None = Field(None, max_length=100, description="parts a human aligns while the robot places "
                                           "them (`positioning`); default: the faults file's list")
    human: list[HumanRuleFile] = Field([], max_length=1000, description="what the simulated human does, rule by rule")
    answers: list[AnswerFile] = Field([], max_length=1000, description="what the human says, per fault, in the order the faults come")
    expect: ExpectFile | None = Field(None, description="what a correct run shows")

    @field_validator("tree")
    @classmethod
    def _tree(cls, value: str, info: ValidationInfo) -> str:
        spec = load_tree_spec(_file(value, info))
        _context(info).update(objects=sorted({leaf.object for leaf in spec.root.leaves()}),
                              leaves=sorted(leaf.name for leaf in spec.root.leaves()))
        return value

    @field_validator("scene")
    @classmethod
    def _scene(cls, value: str | None, info: ValidationInfo) -> str | None:
        from sim.scene import load_scene

        parts = list(load_scene(_file(value, info) if value else None).parts)
        _context(info)["parts"] = parts
        objects = _context(info).get("objects")
        missing = sorted(set(objects or ()) - set(parts))
        if missing:
            raise ValueError(f"the tree's leaves act on {missing[0]!r}, which this scene has not; use a scene with it")
        return value

    @field_validator("faults")
    @classmethod
    def _faults(cls, value: str | None, info: ValidationInfo) -> str | None:
        given = _context(info).get("faults_file")  # hrc run --faults: over the scenario's own
        _context(info)["issues"] = occurring_issues(given or (_file(value, info) if value else None))
        return value

    @field_validator("dialogues")
    @classmethod
    def _dialogues(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is not None:
            _file(value, info, folder=True)
        return value

    @field_validator("robot_voice")
    @classmethod
    def _robot_voice_exists(cls, voice: str | None) -> str | None:
        problem = voice_problem(voice) if voice else None
        if problem:
            raise ValueError(problem)
        return voice

    @field_validator("robot_voices")
    @classmethod
    def _robot_voices_exist(cls, voices: dict[str, str]) -> dict[str, str]:
        for name, voice in voices.items():
            problem = voice_problem(voice)
            if problem:
                raise Problem((name,), problem)
        return voices

    @field_validator("needs_human")
    @classmethod
    def _parts_of_the_scene(cls, names: list[str] | None, info: ValidationInfo) -> list[str] | None:
        parts = _context(info).get("parts")
        for index, name in enumerate(names or ()):
            if parts is not None and name not in parts:
                raise Problem((index,), f"{name!r} is not a part of the scene; use one of {', '.join(parts)}")
        return names


def load_scenario(path: str | Path | None = None, faults: str | Path | None = None) -> Scenario:
    """A scenario file checked against :class:`ScenarioFile` (and its tree, scene and faults)."""
    path = Path(path) if path else DEFAULT_SCENARIO
    base = path.resolve().parent
    context: dict = {"base": base, "faults_file": faults}
    data = load(ScenarioFile, path, "scenario file", ScenarioError, context)
    return _scenario(path, base, data, faults)


def _scenario(path: Path, base: Path, data: ScenarioFile, faults: str | Path | None) -> Scenario:
    resolved = lambda value: (base / value).resolve() if value else None  # noqa: E731
    return Scenario(
        name=data.name or path.stem, path=path, tree=resolved(data.tree), scene=resolved(data.scene),
        description=data.description.strip(), robot_voice=data.robot_voice, robot_voices=dict(data.robot_voices),
        robot_rate=data.robot_rate,
        cycle_s=data.cycle_s, max_sim_s=data.max_sim_s, max_wall_s=data.max_wall_s, human=list(data.human),
        answers=[fault for answer in data.answers for fault in _fault_answers(answer, base)],
        dialogues=resolved(data.dialogues), needs_human=data.needs_human,
        expect=data.expect.model_dump(exclude_none=True) if data.expect else {},
        faults=Path(faults) if faults else resolved(data.faults))


#: phrase -> intent, of the shipped intents: what a plain text answer means
_SHIPPED_PHRASES = {phrase: intent for intent, phrases in SHIPPED_INTENTS.items() for phrase in phrases}


def _fault_answers(answer: AnswerFile, base: Path) -> list[FaultAnswers]:
    spoken = [SpokenAnswer(wav=(base / wav).resolve()) for wav in answer.wav or ()]
    for item in answer.say or ():
        item = item if isinstance(item, SpokenFile) else SpokenFile.model_construct(say=item, voice=None, rate=None, means=None)
        spoken.append(SpokenAnswer(text=item.say, voice=item.voice or answer.voice, rate=item.rate or answer.rate,
                                   means=item.means or _SHIPPED_PHRASES.get(normal_phrase(item.say))))
    return [FaultAnswers(answer.object, answer.issue, spoken) for _ in range(answer.times)]
