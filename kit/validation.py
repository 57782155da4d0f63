"""The small kit the file validators share (tree, scenario, scene, faults, human rules, dialogue).

Each validator still knows its own fields; this kit makes the common
checks say the same thing the same way, and get the awkward cases right
once: a YAML key may be a number (``1:``) beside words, a bool is not a
number, NaN and infinity are not numbers a robot can use, and every
number has a range that the message states.
"""

from __future__ import annotations

import math
from typing import Iterable

from kit.errors import InputError


def unknown_field(mapping: dict, allowed: Iterable[str], ignore: Iterable[str] = ()) -> str | None:
    """The first key (in text order) that is not allowed, as text; keys of any type compare."""
    allowed, ignore = set(allowed), set(ignore)
    unknown = sorted(str(key) for key in mapping if key not in allowed and key not in ignore)
    return unknown[0] if unknown else None


def number_problem(value, low: float, high: float, whole: bool = False) -> str | None:
    """Why ``value`` is not a number in ``low..high`` (a whole number if ``whole``), or None."""
    kind = "a whole number" if whole else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (whole and not isinstance(value, int)):
        return f"{value!r} is not {kind}; give {kind} in {low:g}..{high:g}"
    if not math.isfinite(value) or not low <= value <= high:
        return f"{value!r} is outside {low:g}..{high:g}; give {kind} in that range"
    return None


def _yaml11_number(value):
    """YAML 1.1 reads 1.0e6 (no sign in the exponent) as text; a person meant the number."""
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value
        return int(number) if number.is_integer() and "." not in value and "e" not in value.lower() else number
    return value


class Checker:
    """Checks for one file: every failure is an ``error`` naming the file, the line if known, and the field."""

    def __init__(self, source, error: type[InputError] = InputError) -> None:
        self.source = str(source)
        self.error = error

    def fail(self, where: str, what: str, line: int | None = None) -> InputError:
        at = f"{self.source}:{line}" if line else self.source
        return self.error(f"{at}: {where}: {what}" if where else f"{at}: {what}")

    def known_fields(self, mapping: dict, allowed: Iterable[str], where: str = "", line: int | None = None,
                     ignore: Iterable[str] = ()) -> None:
        allowed = tuple(allowed)
        bad = unknown_field(mapping, allowed, ignore)
        if bad is not None:
            field = f"{where}.{bad}" if where else bad
            raise self.fail(field, f"unknown field; allowed: {', '.join(sorted(allowed))}", line)

    def number(self, value, where: str, low: float, high: float, whole: bool = False, line: int | None = None):
        value = _yaml11_number(value)
        problem = number_problem(value, low, high, whole)
        if problem:
            raise self.fail(where, problem, line)
        return value if whole else float(value)
