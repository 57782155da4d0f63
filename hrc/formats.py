"""docs/formats.md, generated from the schemas: every field of every file a user writes.

``python -m hrc.formats`` (or ``hrc formats``) prints the page;
``hrc formats --write`` rewrites docs/formats.md, and a test fails when
the page in the repository is not what the schemas say.
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from dialogue.intents import LOWER_NAME_PATTERN
from kit.schema import NAME_PATTERN

PAGE = Path(__file__).resolve().parents[1] / "docs" / "formats.md"


def formats() -> list[tuple[str, type[BaseModel], str]]:
    """(title, schema, what it is) of every file type, in the page's order."""
    from architecture.loader import TreeFile
    from hrc.scenario import ScenarioFile
    from sim.monitor import FaultsFile
    from sim.scene import SceneFile

    found = [
        ("Scenario", ScenarioFile, "`hrc run FILE`; shipped: `data/scenarios/*.yaml`"),
        ("Task tree", TreeFile, "`hrc tree check / show / run FILE`, a scenario's `tree:`; shipped: `data/trees/eket.yaml`"),
        ("Scene", SceneFile, "a scenario's `scene:`, `hrc tree check --scene`; shipped: `sim/scenes/eket.yaml`"),
        ("Faults", FaultsFile, "a scenario's `faults:`, `hrc run --faults FILE`; shipped: `sim/faults.yaml`, "
         "`data/extensions/slipped/faults.yaml`"),
    ]
    found += _optional_formats()
    return found


def _optional_formats() -> list[tuple[str, type[BaseModel], str]]:
    """The schemas that live with other packages' formats, where they exist."""
    found = []
    for title, module, name, what in (
        ("Dialogue", "dialogue.config", "DialogueFile", "`hrc dialogue check FILE`, a `--dialogues` folder; shipped: "
         "`dialogue/configs/*.yaml`"),
        ("Intents", "dialogue.answers", "IntentPhrasesFile", "the answers every question may hear and their phrases, `hrc dialogue intents [FILE]`; shipped: `dialogue/intents.yaml`"),
        ("Recogniser calibration", "speech.asr_params", "CalibrationFile", "`--calibration FILE`; shipped: "
         "`speech/asr_calibration.yaml`, written by `hrc asr calibrate`"),
        ("Campaign options", "hrc.campaign_options", "CampaignOptions", "`hrc campaign` flags"),
    ):
        try:
            schema = getattr(__import__(module, fromlist=[name]), name)
        except (ImportError, AttributeError):
            continue
        found.append((title, schema, what))
    return found


# -- describing one field ----------------------------------------------------------

def _unwrap(kind: Any) -> tuple[Any, list]:
    metadata: list = []
    while get_origin(kind) is Annotated:
        args = get_args(kind)
        kind, metadata = args[0], metadata + list(args[1:])
    return kind, metadata


def _limits(metadata: list) -> dict[str, Any]:
    limits: dict[str, Any] = {}
    for item in metadata:
        for attribute in ("ge", "gt", "le", "lt", "min_length", "max_length", "pattern"):
            value = getattr(item, attribute, None)
            if value is not None and not isinstance(item, type):
                limits[attribute] = value
        if isinstance(item, FieldInfo):
            limits.update(_limits(item.metadata))
    return limits


def _num(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _range(limits: dict[str, Any]) -> str:
    if "gt" in limits or "lt" in limits:
        low = f"{_num(limits['gt'])} <" if "gt" in limits else f"{_num(limits['ge'])} <=" if "ge" in limits else ""
        high = f"< {_num(limits['lt'])}" if "lt" in limits else f"<= {_num(limits['le'])}" if "le" in limits else ""
        return f"{low} x {high}".strip()
    low = _num(limits["ge"]) if "ge" in limits else ""
    high = _num(limits["le"]) if "le" in limits else ""
    return f"{low}..{high}" if low or high else ""


def type_name(kind: Any, links: dict[type, str]) -> str:
    """A field's type as a reader says it: `number`, `list of name`, a link to a nested section."""
    kind, metadata = _unwrap(kind)
    limits = _limits(metadata)
    if get_origin(kind) in (Union, UnionType):
        members = [m for m in get_args(kind) if m is not type(None)]
        return " or ".join(dict.fromkeys(type_name(m, links) for m in members))
    if get_origin(kind) is Literal:
        return "one of " + ", ".join(f"`{value}`" for value in get_args(kind))
    if get_origin(kind) in (list, tuple):
        args = [a for a in get_args(kind) if a is not Ellipsis]
        if get_origin(kind) is tuple and len(args) > 1:
            return "[" + ", ".join(type_name(a, links) for a in args) + "]"
        return f"list of {type_name(args[0], links)}" if args else "list"
    if get_origin(kind) is dict:
        key, value = get_args(kind)
        return f"mapping of {type_name(key, links)} to {type_name(value, links)}"
    if isinstance(kind, type) and issubclass(kind, BaseModel):
        return f"[{kind.__name__}](#{links.get(kind, kind.__name__.lower())})"
    if limits.get("pattern") == NAME_PATTERN:
        return "name"
    if limits.get("pattern") == LOWER_NAME_PATTERN:
        return "lower-case name"
    number_range = _range(limits)
    base = {str: "text", int: "whole number", float: "number", bool: "true / false"}.get(kind, getattr(kind, "__name__", str(kind)))
    return f"{base}, {number_range}" if " x " in number_range else f"{base} in {number_range}" if number_range else base


def _default(info: FieldInfo) -> str:
    if info.default_factory is not None:
        value = info.default_factory()
    elif info.default is PydanticUndefined:
        return "**required**"
    else:
        value = info.default
    if isinstance(value, BaseModel):
        return "(its defaults)"
    if value is None:
        return "none"
    if value in ("", [], {}):
        return f"`{value!r}`".replace("'", '"')
    return f"`{value}`" if not isinstance(value, bool) else f"`{str(value).lower()}`"


def _sizes(info: FieldInfo) -> str:
    limits = _limits(info.metadata)
    unit = " characters" if _unwrap(info.annotation)[0] is str else ""
    if "min_length" in limits and "max_length" in limits and limits["min_length"] == limits["max_length"]:
        return f" (exactly {limits['min_length']})"
    parts = [f"at least {limits['min_length']}" for _ in [0] if limits.get("min_length")]
    parts += [f"at most {limits['max_length']}{unit}" for _ in [0] if "max_length" in limits and limits["max_length"] < 10_000]
    return f" ({', '.join(parts)})" if parts else ""


def _table_of(model: type[BaseModel], links: dict[type, str]) -> list[str]:
    rows = ["| field | type | default | what |", "|---|---|---|---|"]
    for name, info in model.model_fields.items():
        annotation = Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
        kind = type_name(annotation, links)
        description = (info.description or "").replace("|", "\\|").replace("\n", " ")
        rows.append(f"| `{info.alias or name}` | {kind}{_sizes(info)} | {_default(info)} | {description} |")
    return rows


def _nested(model: type[BaseModel], seen: list[type[BaseModel]]) -> None:
    for info in model.model_fields.values():
        for kind in _models_in(info.annotation):
            if kind not in seen:
                seen.append(kind)
                _nested(kind, seen)


def _models_in(kind: Any) -> list[type[BaseModel]]:
    kind, _ = _unwrap(kind)
    if isinstance(kind, type) and issubclass(kind, BaseModel):
        return [kind]
    return [model for arg in get_args(kind) for model in _models_in(arg)]


def _doc(model: type[BaseModel]) -> str:
    return " ".join((model.__doc__ or "").split())


# -- the page ------------------------------------------------------------------------

def page() -> str:
    sections = formats()
    lines = [
        "# File formats",
        "",
        "Every file a user writes, field by field: its type, range, default and meaning.  This page is generated",
        "from the pydantic schemas the files are checked against (`hrc formats --write` remakes it; a test fails",
        "when it is stale).  A file that breaks any rule here is refused before any work with one line naming the",
        "file, the line, the field, what is wrong and what to do, and exit code 2.  Everywhere: unknown fields are",
        "refused, numbers must be finite (no `.nan`, `.inf`) and in their range, true / false is not a number, and",
        "a *name* is a letter then letters, digits, `_` or `-`, at most 64 (no space, `#`, `*`, `$` or `/`: names",
        "become parts of the bus's key expressions).  YAML files are read by one safe loader: no aliases, at most",
        "64 levels deep and 1 MB, no key given twice.",
        "",
    ]
    lines += ["| file | used by |", "|---|---|"]
    lines += [f"| [{title}](#{_anchor(title)}) | {what} |" for title, _, what in sections]
    lines.append("")
    for title, model, _ in sections:
        models = [model]
        _nested(model, models)
        links = {kind: kind.__name__.lower() for kind in models}
        lines += [f"## {title}", "", _doc(model), ""]
        lines += _table_of(model, links) + [""]
        for kind in models[1:]:
            lines += [f"### {kind.__name__}", "", _doc(kind), ""] if _doc(kind) else [f"### {kind.__name__}", ""]
            lines += _table_of(kind, links) + [""]
        lines += _extra(title)
    return "\n".join(lines).rstrip() + "\n"


def _anchor(title: str) -> str:
    return title.lower().replace(" ", "-")


def _extra(title: str) -> list[str]:
    """What a table cannot say: the steps, the checks, the resolutions, the prompt placeholders."""
    from architecture.messages import RESOLUTION_MEANINGS

    if title == "Faults":
        from sim.monitor import CHECK_DESCRIPTIONS

        lines = ["The steps of a PickAndPlace: 0 started, 1 above pick, 2 to pick, 3 close gripper, 4 back above pick,",
                 "5 above place, 6 to place, 7 open gripper, 8 back above place.  A fault fires at most once per",
                 "attempt of a leaf.  What each `check` observes:", ""]
        lines += [f"- `{name}`: {text}" for name, text in CHECK_DESCRIPTIONS.items()]
        lines += ["", "A new fault type needs a dialogue whose `issue` is its name (or its `dialogue:`), in a "
                  "`--dialogues` folder or the scenario's `dialogues:`; `hrc run` refuses a fault type without one.", ""]
        return lines
    if title == "Dialogue":
        from dialogue.config import PROMPT_FIELDS

        placeholders = ", ".join(f"`{{{name}}}`" for name in PROMPT_FIELDS)
        lines = [f"Prompts (`say`, `question`, the retry prompts) may name {placeholders}: for `pink_bar`, `{{object}}` is",
                 "`pink_bar`, `{part}` is `pink bar`, `{colour}` is `pink`, `{issue}` is the fault's name.  A re-prompt",
                 "may also name `{question}` (the state's `question`, or its `say`).  Only a plain `{name}` is allowed:",
                 "no format spec or conversion (`{part:>9}`, `{part!r}`); write `{{` and `}}` for braces.",
                 "", "Resolutions of a final state:", ""]
        lines += [f"- `{name}`: {meaning}" for name, meaning in RESOLUTION_MEANINGS.items()]
        lines += ["", "A dialogue in a `--dialogues` folder whose `issue` a shipped dialogue also has replaces it; "
                  "`hrc run` says so in a warning line.", ""]
        return lines
    if title == "Scenario":
        return ["Answers: each fault's entry is used for the faults in the order they come; `say:` items are spoken by",
                "espeak-ng with `voice` at `rate` (`hrc dialogue voices`), `wav:` files are replayed; both go through",
                "the real endpointer and recogniser.  A bare `yes` / `no` in YAML is read as the word.", ""]
    return []


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = page()
    if "--write" in argv:
        PAGE.write_text(text)
        print(f"wrote {PAGE}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
