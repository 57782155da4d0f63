"""Bad files and flags for every command, drawn by Hypothesis from the schemas, and how each fared.

Each file target starts from a shipped file (a tree, a scene, a scenario,
a faults file, a dialogue, the intents), picks a place in it and breaks it the way the
schema says it must not be broken: a number field gets NaN, infinity or a
value just outside its ``Field(ge=, le=)`` range, a name field a name that
would break a Zenoh key, a prompt a format spec, a model an unknown field
or loses a required one, a field the wrong shape or a huge string; or the
whole file is an alias bomb, deep nesting, binary, empty.  Those are
*must refuse* cases.  Random values and random edits of the YAML text may
be fine or not; they only must not crash.  Flag targets do the same for
the numbers and names command lines take.

:func:`run_case` runs the command in this process (``hrc.cli.main``)
under a time bound in a scratch folder and sorts the outcome into
:data:`CLASSES`: a traceback, a hang, a silent accept (exit 0 on a must
refuse case), a user file changed, a clean refusal (exit 2 and one line)
or a valid accept (exit 0).  tests/test_fuzz.py keeps a fixed-seed slice;
``python -m benchmarks fuzz --examples 5000`` is the long run.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import os
import signal
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from types import UnionType
from typing import Any, Callable, Literal, Union, get_args, get_origin

import yaml
from hypothesis import strategies as st
from pydantic import BaseModel

from kit.schema import NAME_PATTERN, _unwrap

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "data" / "trees" / "eket.yaml"
CLASSES = ("traceback", "hang", "silent_accept", "file_changed", "other_exit", "refused", "accepted")
BAD_CLASSES = CLASSES[:5]
HOSTILE_NAMES = ["a#b", "a b", "$x", "x*", "a/b", "", "x" * 65, "ünïcode", "a?b", "-a", "a\nb", "0start"]
FORMAT_SPECS = ["{part!z}", "{part:d}", "{part:>999999999}", "{0}", "{", "}", "{part.x}", "{part[0]}", "{part!r:^9}", "{}"]
HUGE = "x" * 20_000
SHAPES = ["[1, 2, 3]\n", "42\n", "", "---\n...\n", "just text\n", "a: &a [x]\nb: *a\n", "[" * 200 + "]" * 200 + "\n",
          "{a: 1, a: 2}\n", "? [a, b]\n: 1\n", "\t- tab\n", "key: [unclosed\n"]
BINARY = b"\xff\xfe\x00\x01binary\x00\x9c" * 40


# -- where a value is in a schema ---------------------------------------------------

def kind_at(model: type[BaseModel], path: tuple, data: Any = None) -> Any:
    """The annotation (with its metadata) of the value at ``path`` of document ``data`` of ``model``, or None."""
    kind: Any = model
    for index, element in enumerate(path):
        kind = _plain(kind, _get(data, path[:index]) if data is not None else None)
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            info = kind.model_fields.get(element)
            if info is None:
                return None
            kind = _annotated(info)
        elif get_origin(kind) in (list, tuple) and get_args(kind):
            args = [a for a in get_args(kind) if a is not Ellipsis]
            kind = args[element] if get_origin(kind) is tuple and len(args) > 1 and isinstance(element, int) \
                and element < len(args) else args[0]
        elif get_origin(kind) is dict and get_args(kind):
            kind = get_args(kind)[1]
        else:
            return None
    return kind


def _annotated(info) -> Any:
    from typing import Annotated

    return Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation


def _members(kind: Any) -> list:
    kind = _unwrap(kind)
    if get_origin(kind) in (Union, UnionType):
        return [m for member in get_args(kind) for m in _members(member)]
    return [kind]


def _plain(kind: Any, value: Any = None) -> Any:
    """A union of one model or container and None as that model or container; of models, the one ``value`` fits."""
    members = [m for m in _members(kind) if m is not type(None)]
    models = [m for m in members if isinstance(m, type) and issubclass(m, BaseModel)]
    if len(models) > 1:
        keys = set(value) if isinstance(value, dict) else set()
        fitting = [m for m in models if keys <= set(m.model_fields)]
        return (fitting or models)[0]
    return _unwrap(members[0]) if len(members) == 1 else (models[0] if models else _unwrap(kind))


def _limits(kind: Any) -> dict:
    from typing import Annotated

    limits: dict = {}
    while get_origin(kind) is Annotated:
        args = get_args(kind)
        for item in args[1:]:
            for attribute in ("ge", "gt", "le", "lt", "pattern"):
                value = getattr(item, attribute, None)
                if value is not None and not isinstance(item, type):
                    limits[attribute] = value
            for sub in getattr(item, "metadata", []):
                for attribute in ("ge", "gt", "le", "lt", "pattern"):
                    value = getattr(sub, attribute, None)
                    if value is not None:
                        limits[attribute] = value
        kind = args[0]
    return limits


def role(kind: Any) -> str:
    """What a value of ``kind`` is, for choosing how to break it."""
    members = [m for m in _members(kind) if m is not type(None)]
    if not members:
        return "other"
    first = members[0]
    limits = _limits(kind) or _limits(first)
    base = _unwrap(first)
    if isinstance(base, type) and issubclass(base, BaseModel):
        return "model"
    if get_origin(base) is dict:
        return "mapping"
    if get_origin(base) in (list, tuple):
        return "list" if len(members) == 1 else "other"
    if base in (int, float) and ("ge" in limits or "gt" in limits):
        return "number"
    if base is str and limits.get("pattern") in (NAME_PATTERN, r"^[a-z][a-z0-9_]*$"):
        return "name"
    if base is bool:
        return "flag"
    if get_origin(base) is Literal:
        return "choice"
    return "text" if base is str else "other"


def _is_prompt(model: type[BaseModel], path: tuple) -> bool:
    return model.__name__ == "DialogueFile" and bool(path) and path[-1] in (
        "say", "question", "not_understood", "no_speech", "again")


def _optional(kind: Any) -> bool:
    return type(None) in _members(kind)


# -- the documents ---------------------------------------------------------------------

def _paths(data: Any, path: tuple = ()) -> list[tuple]:
    found = [path]
    if isinstance(data, dict):
        for key, value in data.items():
            found += _paths(value, path + (key,))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            found += _paths(value, path + (index,))
    return found


def _get(data: Any, path: tuple) -> Any:
    for element in path:
        data = data[element]
    return data


def _set(data: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    _get(data, path[:-1])[path[-1]] = value
    return data


@dataclass
class Case:
    """One generated input: the command, the file's text (if any), and whether it must be refused."""

    target: str
    argv: list[str]
    text: str | bytes | None = None
    must_refuse: bool = False
    what: str = ""
    allowed_exits: tuple[int, ...] = (0, 2)


@dataclass
class FileTarget:
    name: str
    model: Callable[[], type[BaseModel]]
    base: Path
    argv: Callable[[str], list[str]]
    relocate: bool = False   # make the base file's relative paths absolute (it is written elsewhere)

    def document(self) -> Any:
        text = self.base.read_text()
        if self.relocate:
            text = text.replace("../../", f"{ROOT}/").replace("../", f"{ROOT}/data/")
        return yaml.load(text, Loader=_words_loader())


def _words_loader():
    from kit.yaml_lines import _WordLoader

    return _WordLoader


def _file_targets() -> list[FileTarget]:
    def tree_model():
        from architecture.loader import TreeFile
        return TreeFile

    def scene_model():
        from sim.scene import SceneFile
        return SceneFile

    def scenario_model():
        from hrc.scenario import ScenarioFile
        return ScenarioFile

    def faults_model():
        from sim.monitor import FaultsFile
        return FaultsFile

    def dialogue_model():
        from dialogue.schema import DialogueFile
        return DialogueFile

    def intents_model():
        from dialogue.answers import IntentPhrasesFile
        return IntentPhrasesFile

    def calibration_model():
        from speech.calibration_schema import CalibrationFile
        return CalibrationFile

    return [
        FileTarget("calibration", calibration_model, ROOT / "speech/asr_calibration.yaml",
                   lambda p: ["asr", "decode", str(ROOT / "audio_fixtures/yes_us_150.wav"), "--calibration", p]),
        FileTarget("tree", tree_model, TREE, lambda p: ["tree", "check", p]),
        FileTarget("scene", scene_model, ROOT / "sim/scenes/eket.yaml", lambda p: ["tree", "check", str(TREE), "--scene", p]),
        FileTarget("scenario", scenario_model, ROOT / "data/scenarios/paper.yaml", lambda p: ["run", p, "--check"], True),
        FileTarget("faults", faults_model, ROOT / "data/extensions/slipped/faults.yaml",
                   lambda p: ["run", "paper", "--faults", p, "--dialogues", str(ROOT / "data/extensions/slipped/dialogues"),
                              "--check"]),
        FileTarget("dialogue", dialogue_model, ROOT / "dialogue/configs/dropped.yaml", lambda p: ["dialogue", "check", p]),
        FileTarget("intents", intents_model, ROOT / "dialogue/intents.yaml", lambda p: ["dialogue", "intents", p]),
    ]


FILE_TARGETS = {target.name: target for target in _file_targets()}
PLACEHOLDER = "@FILE@"


def _dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10_000)


_ANY_VALUE = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
                       st.text(max_size=30), st.lists(st.integers(-5, 5), max_size=4),
                       st.dictionaries(st.text(max_size=5), st.integers(), max_size=2))


@st.composite
def file_case(draw, targets: tuple[str, ...] | None = None) -> Case:
    """A broken (or randomly changed) file for one of the file commands (of ``targets``, default all)."""
    target = FILE_TARGETS[draw(st.sampled_from(sorted(targets or FILE_TARGETS)))]
    model = target.model()
    data = target.document()
    how = draw(st.sampled_from(["shape", "binary", "unknown_field", "drop_field", "break_value", "break_value",
                                "break_value", "rename_key", "random_value", "edit_text"]))
    argv = target.argv(PLACEHOLDER)
    if how == "shape":
        return Case(target.name, argv, draw(st.sampled_from(SHAPES)), True, "shape")
    if how == "binary":
        return Case(target.name, argv, BINARY, True, "binary")
    if how == "edit_text":
        text = _dump(data)
        at = draw(st.integers(0, len(text)))
        junk = draw(st.text(alphabet=st.sampled_from(list(":-[]{}#&*!|>'\"%@`,? \n\tx1.")), min_size=1, max_size=6))
        return Case(target.name, argv, text[:at] + junk + text[at:], False, "edit_text")
    paths = _paths(data)
    if how == "unknown_field":
        models = [p for p in paths if isinstance(_get(data, p), dict) and role(kind_at(model, p, data) if p else model) == "model"]
        path = draw(st.sampled_from(models))
        key = "zz_" + draw(st.text(alphabet="abcdefgh_#$ *", min_size=1, max_size=8))
        _get(data, path)[key] = draw(_ANY_VALUE)
        return Case(target.name, argv, _dump(data), True, f"unknown field {key!r} at {path}")
    if how == "drop_field":
        keyed = [p for p in paths if p and isinstance(_get(data, p[:-1]), dict)
                 and role(kind_at(model, p[:-1], data) if p[:-1] else model) == "model"]
        path = draw(st.sampled_from(keyed))
        parent = kind_at(model, path[:-1], data) if path[:-1] else model
        info = _plain(parent, _get(data, path[:-1])).model_fields.get(path[-1])
        del _get(data, path[:-1])[path[-1]]
        return Case(target.name, argv, _dump(data), bool(info and info.is_required()), f"dropped {path}")
    if how == "rename_key":
        keyed = [p for p in paths if p and isinstance(_get(data, p[:-1]), dict)
                 and role(kind_at(model, p[:-1], data) if p[:-1] else model) == "mapping"]
        if not keyed:
            return Case(target.name, argv, _dump(data), False, "no mapping to rename in")
        path = draw(st.sampled_from(keyed))
        parent = _get(data, path[:-1])
        new = draw(st.sampled_from(HOSTILE_NAMES))
        if new in parent:
            return Case(target.name, argv, _dump(data), False, "rename onto itself")
        parent[new] = parent.pop(path[-1])
        return Case(target.name, argv, _dump(data), True, f"renamed {path} to {new!r}")
    leaves = [p for p in paths if p and kind_at(model, p, data) is not None]
    path = draw(st.sampled_from(leaves))
    kind = kind_at(model, path, data)
    if how == "random_value":
        return Case(target.name, argv, _dump(_set(data, path, draw(_ANY_VALUE))), False, f"random value at {path}")
    value, must = draw(_broken_value(kind, _is_prompt(model, path)))
    return Case(target.name, argv, _dump(_set(data, path, value)), must, f"{value!r:.40} at {path}")


@st.composite
def _broken_value(draw, kind: Any, prompt: bool) -> tuple[Any, bool]:
    """A value that ``kind`` must refuse (True), or, where no such value is known, any value (False)."""
    kind_role = role(kind)
    if prompt:
        return draw(st.sampled_from(FORMAT_SPECS + [HUGE])), True
    if kind_role == "number":
        limits = _limits(kind) or _limits([m for m in _members(kind) if m is not type(None)][0])
        low = limits.get("ge", limits.get("gt"))
        high = limits.get("le", limits.get("lt"))
        choices = [math.nan, math.inf, -math.inf, "many", [1], {"a": 1}, True]
        choices += [low - max(1, abs(low)) * 0.5 - 1] if low is not None else []
        choices += [high + max(1, abs(high)) * 0.5 + 1] if high is not None else []
        return draw(st.sampled_from(choices)), True
    if kind_role == "name":
        return draw(st.sampled_from(HOSTILE_NAMES + [7, [1], {"a": 1}])), True
    if kind_role in ("model", "mapping"):
        return draw(st.sampled_from([7, "text", [1, 2], 1.5])), True
    if kind_role == "list":
        return draw(st.sampled_from([7, 1.5, {"a": 1}] + ([] if _optional(kind) else []))), True
    if kind_role == "flag":
        return draw(st.sampled_from(["maybe", 2, [True], 0.5])), True
    if kind_role == "choice":
        return draw(st.sampled_from(["no_such_choice", 7, [1], HUGE])), True
    if kind_role == "text":
        return draw(st.sampled_from([HUGE, {"a": 1}, [["x"]]])), True
    return draw(_ANY_VALUE), False


# -- flags ------------------------------------------------------------------------------

_BAD_NUMBERS = ["nan", "inf", "-inf", "-1", "1e400", "x", "", "0x10", "1e9", "99999999999999999999"]


@st.composite
def flag_case(draw) -> Case:
    """A command line with a bad number or name (must refuse), or a random one for the cheap commands."""
    tree = str(TREE)
    builders = [
        lambda: (["tree", "run", tree, "--potentials", f"pink_bar={draw(st.sampled_from(_BAD_NUMBERS))}"], True),
        lambda: (["tree", "run", tree, "--max-cycles", draw(st.sampled_from(["0", "-5", "x", "nan", "1e9"]))], True),
        lambda: (["tree", "run", tree, "--faults", draw(st.text(alphabet="abcdefgh_:,=#$ ", max_size=30))], False),
        lambda: (["tree", "run", tree, "--potentials", draw(st.text(alphabet="pinkbar_=0123456789.,-e", max_size=30))], False),
        lambda: (["campaign", "--runs", draw(st.sampled_from(["0", "-1", "10001", "x", "nan"])), "--out", PLACEHOLDER + "_new"], True),
        lambda: (["campaign", "--seed", draw(st.sampled_from(["-1", "x", "nan", "1e30", "4294967296"])), "--out",
                  PLACEHOLDER + "_new"], True),
        lambda: (["campaign", "--jobs", draw(st.sampled_from(["0", "17", "x", "-3"])), "--out", PLACEHOLDER + "_new"], True),
        lambda: (["campaign", "--wall-bound", draw(st.sampled_from(["0", "nan", "inf", "-1", "x"])), "--out",
                  PLACEHOLDER + "_new"], True),
        lambda: (["sim", "view", "--noise", draw(st.sampled_from(["nan", "inf", "-1", "101", "x"])), "--out",
                  PLACEHOLDER + "_view"], True),
        lambda: (["sim", "view", "--hold", draw(st.sampled_from(HOSTILE_NAMES[:5] + ["table"])), "--out",
                  PLACEHOLDER + "_view"], True),
        lambda: (["dialogue", "run", "missed", "--object", draw(st.sampled_from(HOSTILE_NAMES[:6] + ["table", "red_chair"])),
                  "--answers", str(ROOT / "audio_fixtures/yes_us_150.wav")], True),
        lambda: (["dialogue", "run", "missed", "--object", "green_leg"], True),  # a question with neither --answers nor --mic
        lambda: (["dialogue", "run", "missed", "--object", "green_leg", "--rate", draw(st.sampled_from(_BAD_NUMBERS[:7]))],
                 True),
        lambda: (["node", "tree", "--run", "r1", "--wait", draw(st.sampled_from(["nan", "inf", "-1", "x"]))], True),
        lambda: (["node", "tree", "--run", draw(st.sampled_from(HOSTILE_NAMES[:6]))], True),
        lambda: (["run", "paper", "--check", "--camera-hz", draw(st.sampled_from(["nan", "inf", "-1", "0", "x"]))], True),
        lambda: (["run", draw(st.sampled_from(["no_such_scenario", "/", "/dev/null", "-"])), "--check"], True),
        lambda: (["run", "paper", "--check", "--faults", draw(st.sampled_from(["/nonexistent.yaml", "/", "/dev/null"]))], True),
        lambda: (["run", "paper", "--check", "--dialogues", draw(st.sampled_from(["/nonexistent", "/dev/null"]))], True),
        lambda: (["dialogue", "check", draw(st.sampled_from(["/nonexistent.yaml", "/", "/dev/null"]))], True),
        lambda: (["tree", "check", draw(st.sampled_from(["/nonexistent.yaml", "/", "/dev/null"]))], True),
        lambda: ([draw(st.sampled_from(["tree", "dialogue", "formats"])),
                  *draw(st.lists(st.sampled_from(["--json", "--out", "x", "--bogus", "-h9", "check", "--", "=", "nan"]),
                                 max_size=3))], False),
    ]
    index = draw(st.integers(0, len(builders) - 1))
    argv, must = builders[index]()
    exits = (0, 1, 2) if argv[:2] == ["tree", "run"] else (0, 2)
    return Case("flags", argv, None, must, " ".join(argv)[:80], exits)


# -- running a case ----------------------------------------------------------------------

class Hang(BaseException):
    """Raised by the alarm when a case runs past its bound (a BaseException: no handler swallows it)."""


@dataclass
class Outcome:
    case: Case
    kind: str
    exit_code: int | None = None
    stderr: str = ""
    detail: str = ""


@dataclass
class Tally:
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CLASSES, 0))
    bad: list[Outcome] = field(default_factory=list)
    by_target: dict[str, dict[str, int]] = field(default_factory=dict)

    def add(self, outcome: Outcome) -> None:
        self.counts[outcome.kind] += 1
        self.by_target.setdefault(outcome.case.target, dict.fromkeys(CLASSES, 0))[outcome.kind] += 1
        if outcome.kind in BAD_CLASSES:
            self.bad.append(outcome)

    @property
    def total(self) -> int:
        return sum(self.counts.values())


def _snapshot(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def run_case(case: Case, scratch: Path, bound_s: float = 60.0) -> Outcome:
    """Run ``case`` with ``hrc.cli.main`` in ``scratch`` (its file written there) and sort the outcome."""
    from hrc.cli import main

    scratch.mkdir(parents=True, exist_ok=True)
    path = scratch / f"{case.target}.yaml"
    if case.text is not None:
        path.write_bytes(case.text if isinstance(case.text, bytes) else case.text.encode("utf-8"))
    argv = [arg.replace(PLACEHOLDER, str(path)) for arg in case.argv]
    before = _snapshot(scratch)
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, bound_s)
    cwd = os.getcwd()
    try:
        os.chdir(scratch)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 2)
    except Hang:
        return Outcome(case, "hang", detail=f"still running after {bound_s:g} s")
    except BaseException:  # noqa: BLE001 - anything that escapes main is a traceback for the user
        return Outcome(case, "traceback", stderr=err.getvalue()[-2000:], detail=traceback.format_exc()[-3000:])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        os.chdir(cwd)
    return _judge(case, code, err.getvalue(), before, _snapshot(scratch))


def _on_alarm(signum, frame) -> None:
    raise Hang()


def _judge(case: Case, code: int, stderr: str, before: dict, after: dict) -> Outcome:
    changed = [name for name, digest in before.items() if after.get(name) != digest]
    lines = [line for line in stderr.splitlines() if line.strip() and not line.startswith("hrc: warning:")]
    if "Traceback (most recent call last)" in stderr:
        return Outcome(case, "traceback", code, stderr[-2000:])
    if changed:
        return Outcome(case, "file_changed", code, stderr, f"changed: {changed}")
    if code == 2:
        if len(lines) == 1:
            return Outcome(case, "refused", code, stderr)
        return Outcome(case, "other_exit", code, stderr, f"{len(lines)} lines on stderr")
    if code in case.allowed_exits:
        return Outcome(case, "silent_accept" if case.must_refuse else "accepted", code, stderr)
    return Outcome(case, "other_exit", code, stderr, f"exit {code}")


def format_tally(tally: Tally) -> str:
    rows = [f"{'target':<10} " + " ".join(f"{name:>13}" for name in CLASSES)]
    for target, counts in sorted(tally.by_target.items()):
        rows.append(f"{target:<10} " + " ".join(f"{counts[name]:>13}" for name in CLASSES))
    rows.append(f"{'all':<10} " + " ".join(f"{tally.counts[name]:>13}" for name in CLASSES))
    return "\n".join(rows)
