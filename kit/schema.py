"""Every file a user writes has a pydantic schema; this module makes their errors one line.

A schema is a pydantic model built on :class:`Schema` (unknown fields
refused, each field typed and described) with the field types below:
:func:`number` (and a field's whole declaration, :meth:`Bounds.typed`) carries its range as ``Field(ge=, le=)``
(so the reference page and the command-line flags state the same range)
and refuse booleans, text, NaN and infinity; :data:`Name` is a name that
is safe as a Zenoh key (no ``#``, ``*``, ``$``, ``/`` or space).

:func:`load` reads a YAML file through the safe loader (kit/yaml_lines.py)
and validates it; the first error becomes one line in today's form::

    data/trees/x.yaml:7: root.children[1].object: 'table' is not a part of the scene; use one of ...

naming the file, the line of the field, the field's path, what is wrong
and what to do, as an :class:`~kit.errors.InputError` (exit code 2).
Validators that need to know more than the file (the scene's parts, the
tree's leaves) read it from the validation ``context``.
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, Optional, Union, get_args, get_origin

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from kit.errors import InputError
from kit.yaml_lines import parse_located, read_text

#: a name that is also safe as part of a Zenoh key expression
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_-]{0,63}$"
_NAME = re.compile(NAME_PATTERN)
#: YAML 1.1 reads 1.0e6 (no sign in the exponent) as text; a person meant the number
_EXPONENT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")
_SHOWN = 48  # characters of a bad value quoted in a message


def shown(value: Any) -> str:
    """A bad value as a message quotes it: repr, on one line, cut short."""
    text = repr(value)
    return text if len(text) <= _SHOWN else text[:_SHOWN - 3] + "..."


def _kind(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    return {bool: "true/false", int: "a whole number", float: "a number", str: "text", list: "a list",
            dict: "a mapping"}.get(type(value), type(value).__name__)


# -- numbers with a range -------------------------------------------------------

@dataclass(frozen=True)
class Bounds:
    """The range of one number, shared by its schema field and its command-line flag."""

    low: float
    high: float
    whole: bool = False
    low_open: bool = False   # low itself is not allowed
    high_open: bool = False

    @property
    def text(self) -> str:
        low, high = (str(int(b)) if self.whole else f"{b:g}" for b in (self.low, self.high))  # 4294967295, not 4.29497e+09
        left, right = ("(" if self.low_open else ""), (")" if self.high_open else "")
        if left or right:
            return f"{left or '['}{low}, {high}{right or ']'}"
        return f"{low}..{high}"

    @property
    def kind(self) -> str:
        return "a whole number" if self.whole else "a number"

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not a number in these bounds, or None."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (self.whole and not isinstance(value, int)):
            return f"{shown(value)} is not {self.kind}; give {self.kind} in {self.text}"
        if not math.isfinite(value):
            return f"{shown(value)} is not a finite number; give {self.kind} in {self.text}"
        below = value <= self.low if self.low_open else value < self.low
        above = value >= self.high if self.high_open else value > self.high
        if below or above:
            return f"{value!r} is outside {self.text}; give {self.kind} in that range"
        return None

    def check(self, value: Any) -> int | float:
        if isinstance(value, str) and _EXPONENT.match(value.strip()):
            value = float(value)
        problem = self.problem(value)
        if problem:
            raise PydanticCustomError("number", problem)
        return value if self.whole else float(value)

    def argtype(self, text: str) -> int | float:
        """An argparse ``type=``: the flag's text as a number in these bounds, or argparse's one-line error."""
        try:
            value: Any = int(text) if self.whole else float(text)
        except ValueError:
            value = text
        problem = self.problem(value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value

    def field(self, **kwargs) -> Any:
        """The pydantic ``Field`` of a number in these bounds (its range shown in the reference)."""
        limits = {("gt" if self.low_open else "ge"): self.low, ("lt" if self.high_open else "le"): self.high}
        return Field(**limits, **kwargs)

    def typed(self, optional: bool = False, **kwargs) -> Any:
        """A schema field of a number in these bounds in one call, ``Field`` arguments and all::

            max_tries: MAX_TRIES.typed(default=3, description="answers that do not count")

        ``optional``: the field may also be null (its default then None unless given).
        """
        kind = number(self)
        if optional:
            kind, kwargs = Optional[kind], {"default": None, **kwargs}
        return Annotated[kind, self.field(**kwargs)]


def number(bounds: Bounds) -> Any:
    """A finite number (a whole number if ``bounds.whole``) in ``bounds``; refuses true/false and text."""
    return Annotated[int if bounds.whole else float, BeforeValidator(bounds.check),
                     bounds.field(strict=True, allow_inf_nan=False)]


FINITE = Bounds(-1e6, 1e6)
#: a random generator's seed (NumPy takes 32-bit seeds)
SEED = Bounds(0, 2**32 - 1, whole=True)


def _check_name(value: Any) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise PydanticCustomError(
            "name", "{value} is not a name; use a letter then letters, digits, _ or - (at most 64; no space, "
            "'#', '*', '$' or '/', which break the bus's key expressions)", {"value": shown(value)})
    return value


def _check_text(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise PydanticCustomError("text", "expected text, got {kind}", {"kind": _kind(value)})
    return str(value)


def _check_flag(value: Any) -> bool:
    if not isinstance(value, bool):
        raise PydanticCustomError("flag", "{value} is not true or false; write true or false", {"value": shown(value)})
    return value


Name = Annotated[str, BeforeValidator(_check_name), Field(pattern=NAME_PATTERN)]
#: free text (a description, a prompt); a bare number is taken as its text
Text = Annotated[str, BeforeValidator(_check_text), Field(max_length=2000)]
Flag = Annotated[bool, BeforeValidator(_check_flag)]


class Schema(BaseModel):
    """The base of every file schema: unknown fields refused with the allowed ones listed."""

    model_config = ConfigDict(extra="forbid", frozen=True, str_max_length=10_000, arbitrary_types_allowed=True)

    @model_validator(mode="before")
    @classmethod
    def _known_fields(cls, data: Any) -> Any:
        if isinstance(data, dict):
            allowed = {info.alias or name for name, info in cls.model_fields.items()}
            unknown = sorted((key for key in data if key not in allowed), key=str)
            if unknown:
                raise PydanticCustomError("unknown_field", "unknown field; allowed: {allowed}",
                                          {"field": unknown[0], "allowed": ", ".join(sorted(allowed))})
        elif not isinstance(data, BaseModel):
            raise PydanticCustomError("mapping", "expected a mapping of fields ({allowed}), got {kind}",
                                      {"allowed": ", ".join(cls.model_fields), "kind": _kind(data)})
        return data


class Problem(ValueError):
    """A validator's error about a field inside what it validates: ``path`` (keys and indices) leads there."""

    def __init__(self, path: tuple, message: str) -> None:
        super().__init__(message)
        self.path = tuple(path)


# -- from a ValidationError to one line -----------------------------------------

_MESSAGES = {
    "missing": "missing; add it",
    "dict_type": "expected a mapping, got {kind}",
    "model_type": "expected a mapping, got {kind}",
    "model_attributes_type": "expected a mapping, got {kind}",
    "list_type": "expected a list, got {kind}",
    "tuple_type": "expected a list, got {kind}",
    "string_type": "expected text, got {kind}",
    "bool_type": "{value} is not true or false; write true or false",
    "literal_error": "{value} is not one of {expected}",
    "enum": "{value} is not one of {expected}",
    "too_short": "{value} has too few items; give at least {min_length}",
    "too_long": "{value} has too many items; give at most {max_length}",
    "string_too_long": "text longer than {max_length} characters; shorten it",
    "string_too_short": "empty; give a value",
    "string_pattern_mismatch": "{value} does not have the form {pattern}",
    "union_tag_invalid": "{tag!r} is not one of {expected_tags}",
    "union_tag_not_found": "missing {discriminator}; add it",
}


def _unwrap(kind: Any) -> Any:
    while get_origin(kind) is Annotated:
        kind = get_args(kind)[0]
    return kind


def _member(kind: Any, element: Any) -> Any:
    """The member of a union that a location element names (by tag or class name), or None."""
    for member in get_args(kind):
        member = _unwrap(member)
        if isinstance(member, type) and issubclass(member, BaseModel):
            tags = [get_args(info.annotation) for info in member.model_fields.values()
                    if get_origin(info.annotation) is Literal]
            if member.__name__ == element or any(element in values for values in tags):
                return member
    return None


def field_at(model: type[BaseModel], loc: tuple):
    """The pydantic FieldInfo a location ends on, or None (used to explain a missing field)."""
    kind, info = model, None
    for element in loc:
        kind = _unwrap(kind)
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            info = kind.model_fields.get(element)
            if info is None:
                return None
            kind = info.annotation
        elif get_origin(kind) in (Union, UnionType):
            member = _member(kind, element)
            kind = member if member is not None else kind
        elif get_origin(kind) in (list, tuple, set) and get_args(kind):
            kind = get_args(kind)[0]
        elif get_origin(kind) is dict and get_args(kind):
            kind = get_args(kind)[1]
    return info


def _path_in(data: Any, loc: tuple, missing: bool) -> tuple:
    """The part of a pydantic location that is a path in the data (tags of unions left out)."""
    path: list = []
    current = data
    for index, element in enumerate(loc):
        if isinstance(current, dict) and element in current:
            current = current[element]
        elif isinstance(current, list) and isinstance(element, int) and 0 <= element < len(current):
            current = current[element]
        elif missing and index == len(loc) - 1 and isinstance(current, dict):
            pass  # a missing field: named, though not in the data
        else:
            continue
        path.append(element)
    return tuple(path)


def dotted(path: tuple, data: Any = None) -> str:
    """``("parts", "green_leg", "size", 1)`` as ``parts.green_leg.size[1]`` (a list index in brackets)."""
    text, current = "", data
    for element in path:
        in_list = isinstance(current, list) if data is not None else isinstance(element, int)
        text += f"[{element}]" if in_list else (f".{element}" if text else str(element))
        current = current[element] if isinstance(current, (dict, list)) and (in_list or element in current) else None
    return text


def _line(lines: dict[tuple, int], path: tuple) -> int | None:
    for end in range(len(path), -1, -1):
        if path[:end] in lines:
            return lines[path[:end]]
    return None


def _what(error: dict) -> str:
    context = dict(error.get("ctx") or {})
    kind = error["type"]
    if kind == "value_error":
        return str(context.get("error", error["msg"]))
    if kind == "missing" and error["msg"].startswith("missing"):
        return error["msg"]
    if kind not in _MESSAGES:
        message = error["msg"]
        return message[:1].lower() + message[1:] if kind not in _MESSAGES and message[:5] == "Input" else message
    value = error.get("input")
    context.setdefault("value", shown(value))
    context.setdefault("kind", _kind(value))
    try:
        return _MESSAGES[kind].format(**context)
    except (KeyError, IndexError):
        return error["msg"]


def one_line(err: ValidationError, data: Any, lines: dict[tuple, int], source: str,
             model: type[BaseModel] | None = None) -> str:
    """The first error (in text order) as ``file:line: field: what is wrong; what to do``."""
    found = []
    for error in err.errors(include_url=False):
        loc = tuple(error["loc"])
        problem = (error.get("ctx") or {}).get("error")
        if isinstance(problem, Problem):
            loc += problem.path
        path = _path_in(data, loc, error["type"] == "missing" or isinstance(problem, Problem))
        if error["type"] == "unknown_field":
            path += (error["ctx"]["field"],)
        elif error["type"] in ("union_tag_invalid", "union_tag_not_found"):
            path += (str(error["ctx"]["discriminator"]).strip("'"),)
        elif error["type"] == "missing" and model is not None:
            info = field_at(model, tuple(error["loc"]))
            if info is not None and info.description:
                error = {**error, "msg": f"missing; add it ({info.description})"}
        line = _line(lines, path)
        found.append((line or 0, path, error))
    line, path, error = min(found, key=lambda item: item[0])
    where = f"{source}:{line}" if line else source
    field = dotted(path, data)
    text = f"{where}: {field}: {_what(error)}" if field else f"{where}: {_what(error)}"
    return " ".join(text.split())


def validate(model: type[BaseModel] | TypeAdapter, data: Any, source: str, lines: dict[tuple, int] | None = None,
             error: type[InputError] = InputError, context: dict | None = None):
    """``data`` as ``model`` (a schema or a TypeAdapter), or ``error`` with one line naming ``source``, the line and the field."""
    try:
        if isinstance(model, TypeAdapter):
            return model.validate_python(data, context=context)
        return model.model_validate(data, context=context)
    except ValidationError as err:
        schema = model if isinstance(model, type) else None
        raise error(one_line(err, data, lines or {}, source, schema)) from None
    except RecursionError:
        raise error(f"{source}: nested too deeply; flatten the YAML") from None


def parse(model: type[BaseModel], text: str, source: str, error: type[InputError] = InputError,
          context: dict | None = None, yes_no_words: bool = False):
    """YAML text through the safe loader, then ``model``."""
    data, lines = parse_located(text, source, error, yes_no_words=yes_no_words)
    return validate(model, data, source, lines, error, context)


def load(model: type[BaseModel], path: str | Path, what: str = "file", error: type[InputError] = InputError,
         context: dict | None = None, yes_no_words: bool = False):
    """A YAML file a user wrote, read safely and checked against ``model``."""
    return parse(model, read_text(path, what, error), str(path), error, context, yes_no_words)
