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

import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from kit.errors import InputError
from architecture.loader import load_tree_spec
from architecture.messages import RESOLUTIONS
from kit.validation import Checker
from kit.yaml_lines import fields, line_of, load_yaml_with_lines
from dialogue.answers import SHIPPED_INTENTS, is_intent_name, normal_phrase
from speech.audio_source import read_wav

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "data" / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "paper.yaml"
TOP_FIELDS = {"name", "description", "tree", "scene", "robot_voice", "robot_rate", "cycle_s", "max_sim_s", "max_wall_s",
              "human", "answers", "expect", "dialogues", "needs_human"}
#: the documented range of every number in a scenario file: (low, high, whole number)
RANGES = {
    "cycle_s": (0.01, 0.1, False),      # the tree's cycle: 10-100 Hz (the paper's 20 Hz is 0.05)
    "max_sim_s": (1.0, 3600.0, False),  # the simulated time a run may take
    "max_wall_s": (1.0, 7200.0, False), # the wall-clock time a run may take, whatever happens inside it
    "robot_rate": (80, 450, True),      # words per minute, espeak-ng's useful range
    "rate": (80, 450, True),
    "times": (1, 20, True),             # attempts of one fault these answers cover (a leaf has 4)
}
ANSWER_FIELDS = {"object", "issue", "say", "wav", "voice", "rate", "times"}
#: one spoken answer written out: what is said, by which voice, at what rate, meaning which intent
SPOKEN_FIELDS = {"say", "voice", "rate", "means"}
EXPECT_FIELDS = {"faults", "placed", "given_up", "not_understood"}


class ScenarioError(InputError):
    """A scenario file that cannot be run."""


def occurring_issues() -> list[str]:
    """The issues a run can raise: the faults the monitors watch for, and a failed motion."""
    from architecture.messages import FAILURE_ISSUE
    from sim.monitor import load_faults

    return sorted({fault.name for fault in load_faults().faults} | {FAILURE_ISSUE})


_VOICES_CHECKED: set[str] = set()


def check_voice(voice: str, error: ScenarioError) -> None:
    """Raise ``error`` unless espeak-ng can speak with ``voice``; checked at load, not 9 s into a run."""
    if voice in _VOICES_CHECKED:
        return
    try:
        done = subprocess.run(["espeak-ng", "-v", voice, "-q", "yes"], capture_output=True, timeout=30)
    except FileNotFoundError:
        raise ScenarioError("espeak-ng is not installed; run ./scripts/install.sh (it installs espeak-ng)") from None
    except subprocess.TimeoutExpired:
        raise ScenarioError(f"espeak-ng did not answer within 30 s when checking voice {voice!r}") from None
    if done.returncode != 0:
        raise error
    _VOICES_CHECKED.add(voice)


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
    robot_rate: int | None = None
    cycle_s: float = 0.05
    max_sim_s: float = 900.0
    max_wall_s: float = 1800.0
    human: list[dict] = field(default_factory=list)
    answers: list[FaultAnswers] = field(default_factory=list)
    dialogues: Path | None = None
    needs_human: list[str] | None = None
    expect: dict = field(default_factory=dict)


def load_scenario(path: str | Path | None = None) -> Scenario:
    path = Path(path) if path else DEFAULT_SCENARIO
    data = load_yaml_with_lines(path, "scenario file")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a mapping with at least 'tree'; see {DEFAULT_SCENARIO}")
    return _Parser(path).scenario(data)


def _plain(value):
    """Drop the line marks the loader adds, recursively."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in fields(value).items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


class _Parser:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.base = path.resolve().parent

        self.check = Checker(path, ScenarioError)
        self.fail = self.check.fail

    def scenario(self, data: dict) -> Scenario:
        values = fields(data)
        self.check.known_fields(values, TOP_FIELDS)
        if "tree" not in values:
            raise self.fail("tree", "missing; name the task tree file")
        tree = self.file(values["tree"], "tree")
        self.objects = sorted({leaf.object for leaf in load_tree_spec(tree).root.leaves()})
        scenario = Scenario(
            name=str(values.get("name", self.path.stem)),
            path=self.path,
            tree=tree,
            scene=self.file(values["scene"], "scene") if values.get("scene") else None,
            description=str(values.get("description", "")).strip(),
            robot_voice=values.get("robot_voice"),
            robot_rate=self.number(values, "robot_rate", int, None),
            cycle_s=self.number(values, "cycle_s", float, 0.05),
            max_sim_s=self.number(values, "max_sim_s", float, 900.0),
            max_wall_s=self.number(values, "max_wall_s", float, 1800.0),
            human=self.human(values.get("human", [])),
            answers=[fault for i, item in enumerate(self.listed(values, "answers")) for fault in self.fault_answers(item, i)],
            dialogues=self.file(values["dialogues"], "dialogues", folder=True) if values.get("dialogues") else None,
            needs_human=self.names(values, "needs_human") if "needs_human" in values else None,
            expect=self.expect(values.get("expect")),
        )
        return scenario

    def listed(self, values: dict, key: str) -> list:
        items = values.get(key) or []
        if not isinstance(items, list):
            raise self.fail(key, f"must be a list, not a {type(items).__name__}")
        return items

    def names(self, values: dict, key: str) -> list[str]:
        items = self.listed(values, key)
        if not all(isinstance(item, str) for item in items):
            raise self.fail(key, "must be a list of part names")
        return items

    def file(self, value, where: str, folder: bool = False) -> Path:
        if not isinstance(value, str):
            raise self.fail(where, "must be a path")
        path = (self.base / value).resolve()
        if not (path.is_dir() if folder else path.is_file()):
            raise self.fail(where, f"{value} does not exist (paths are relative to the scenario file)")
        return path

    def number(self, values: dict, key: str, kind, default, where: str | None = None, line=None):
        """A number in its documented range (RANGES); an int where a float is wanted is fine."""
        if key not in values:
            return default
        low, high, whole = RANGES[key]
        return kind(self.check.number(values[key], where or key, low, high, whole=whole, line=line))

    def human(self, rules) -> list[dict]:
        rules = rules or []
        if not isinstance(rules, list) or not all(isinstance(rule, dict) for rule in rules):
            raise self.fail("human", "must be a list of rules like {when: {object: ..., step: ...}, do: ...}")
        return [_plain(rule) for rule in rules]

    def fault_answers(self, item, index: int) -> list[FaultAnswers]:
        where = f"answers[{index}]"
        if not isinstance(item, dict):
            raise self.fail(where, "must be a mapping with object, issue and say or wav")
        line = line_of(item)
        values = fields(item)
        self.check.known_fields(values, ANSWER_FIELDS, where, line)
        for key in ("object", "issue"):
            if not isinstance(values.get(key), str):
                raise self.fail(f"{where}.{key}", "missing; name the fault these answers are for", line)
        if values["object"] not in self.objects:
            raise self.fail(f"{where}.object", f"{values['object']!r} is no leaf's object in the tree, so these answers "
                            f"would never be used; use one of {', '.join(self.objects)}", line)
        issues = occurring_issues()
        if values["issue"] not in issues:
            raise self.fail(f"{where}.issue", f"{values['issue']!r} is not a fault the robot can report, so these answers "
                            f"would never be used; use one of {', '.join(issues)}", line)
        voice = str(values.get("voice", "en-us"))
        if "say" in values:
            self.voice(voice, f"{where}.voice", line)
        rate = self.number(values, "rate", int, 150, f"{where}.rate", line)
        answers: list[SpokenAnswer] = []
        for wav in self.strings(values.get("wav", []), f"{where}.wav", line):
            path = (self.base / wav).resolve()
            if not path.is_file():
                raise self.fail(f"{where}.wav", f"{wav} does not exist (paths are relative to the scenario file)", line)
            try:
                read_wav(path)
            except InputError as err:
                raise self.fail(f"{where}.wav", str(err), line) from None
            answers.append(SpokenAnswer(wav=path))
        for index, item in enumerate(values.get("say", []) if isinstance(values.get("say"), list) else [values.get("say")]
                                     if "say" in values else []):
            answers.append(self.spoken(item, f"{where}.say[{index}]", line, voice, rate))
        if "wav" in values and "say" in values:
            raise self.fail(where, "give either wav or say, not both", line)
        times = self.number(values, "times", int, 1, f"{where}.times", line)
        return [FaultAnswers(values["object"], values["issue"], answers) for _ in range(times)]

    def voice(self, voice: str, where: str, line) -> str:
        check_voice(voice, self.fail(where, f"espeak-ng has no voice {voice!r}; list them with 'espeak-ng --voices'", line))
        return voice

    def spoken(self, item, where: str, line, voice: str, rate: int) -> SpokenAnswer:
        """A text answer: a string, or {say, voice, rate, means} overriding the fault's voice and rate."""
        if isinstance(item, dict):
            line = line_of(item) or line
            values = fields(item)
            self.check.known_fields(values, SPOKEN_FIELDS, where, line)
            if "voice" in values:
                voice = self.voice(str(values["voice"]), f"{where}.voice", line)
            rate = self.number(values, "rate", int, rate, f"{where}.rate", line)
            text, means = values.get("say"), values.get("means")
        else:
            text, means = item, None
        if isinstance(text, bool):  # YAML reads a bare yes/no as a boolean: take it back as the word
            text = "yes" if text else "no"
        if not isinstance(text, str) or not text.strip():
            raise self.fail(where, "must be the words the human says, e.g. \"sure, go ahead\"", line)
        if isinstance(means, bool):
            means = "yes" if means else "no"
        if means is not None and not is_intent_name(means):
            raise self.fail(f"{where}.means", f"{means!r} is not an intent name, e.g. yes, no, repeat", line)
        return SpokenAnswer(text=text, voice=voice, rate=rate, means=means or self.intents.get(normal_phrase(text)))

    @property
    def intents(self) -> dict[str, str]:
        """Phrase -> intent, of the shipped intents: what a plain text answer means."""
        return {phrase: intent for intent, phrases in SHIPPED_INTENTS.items() for phrase in phrases}

    def strings(self, value, where: str, line) -> list[str]:
        items = value if isinstance(value, list) else [value]
        if not all(isinstance(item, (str, bool)) for item in items):
            raise self.fail(where, "must be a list of strings", line)
        # YAML reads a bare yes/no as a boolean: take it back as the word.
        return [("yes" if item else "no") if isinstance(item, bool) else item for item in items]

    def expect(self, raw) -> dict:
        if raw is None:
            return {}
        if not isinstance(raw, dict):
            raise self.fail("expect", "must be a mapping (faults, placed, given_up, not_understood)")
        expect = _plain(raw)
        self.check.known_fields(expect, EXPECT_FIELDS, "expect")
        for item in self.listed(expect, "faults") if "faults" in expect else []:
            if not (isinstance(item, list) and len(item) == 3 and item[2] in RESOLUTIONS):
                raise self.fail("expect.faults", f"{item!r} is not [object, issue, resolution]")
        for key in ("placed", "given_up"):
            if key in expect:
                self.names(expect, key)
        if "not_understood" in expect and (not isinstance(expect["not_understood"], int) or isinstance(expect["not_understood"], bool)):
            raise self.fail("expect.not_understood", "must be a whole number")
        return expect
