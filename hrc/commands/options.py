"""Option types the commands share, so one option means one thing everywhere.

``--device 99`` is the device with index 99 in every command (as in
``hrc talk --list-devices``), and a name otherwise; a part name is a
non-empty lower-case word, never ``''``.  Numbers are checked as they are
parsed (:func:`whole` and :func:`seconds`): finite, in a stated range, so a
bad flag is one line and exit 2 before any work.  The ranges of flags
that also appear in files are the constants below (one place for both).
"""

from __future__ import annotations

import argparse
import math
import re
from typing import Callable

#: a seed is what numpy's and Python's generators take alike
SEED_RANGE = (0, 2**32 - 1)
#: wall seconds a node waits for the others to join
WAIT_RANGE = (0.1, 3600.0)
#: simulated seconds an issue waits for a lost dialogue (the scenario's max_sim_s is at most 3600)
DIALOGUE_TIMEOUT_RANGE = (1.0, 3600.0)

_PART = re.compile(r"^[a-z][a-z0-9_-]*$")


def device(text: str) -> int | str:
    """An audio device: an index from 'hrc talk --list-devices' when all digits, else a name such as pulse."""
    text = text.strip()
    if not text:
        raise argparse.ArgumentTypeError("an empty device; give a name such as pulse or an index from 'hrc talk --list-devices'")
    return int(text) if text.isdigit() else text


def part(text: str) -> str:
    """A part's name as the scene and the prompts use it, e.g. pink_bar."""
    if not _PART.match(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a part name; give a lower-case name such as pink_bar")
    return text


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad flag is one line (``hrc run: argument --seed: ...``) and exit 2, not the usage."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message}; see '{self.prog} --help'\n")


def _bounded(kind: str, parse: Callable[[str], float], low: float, high: float, unit: str = "") -> Callable[[str], float]:
    span = f"{_shown(low)}..{_shown(high)}{' ' + unit if unit else ''}"

    def check(text: str):
        try:
            value = parse(text.strip())
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}; give {kind} in {span}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text} is not a finite number; give {kind} in {span}")
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text} is outside {span}")
        return value

    check.__name__ = kind.split()[-1]  # argparse names the type in its own messages
    return check


def _shown(bound: float) -> str:
    return f"{bound:g}" if isinstance(bound, float) else str(bound)


def whole(low: int, high: int, unit: str = "") -> Callable[[str], int]:
    """An argparse type: a whole number in ``low..high`` (``-1``, ``1e3``, ``nan`` are one line each)."""
    return _bounded("a whole number", int, low, high, unit)


def number(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """An argparse type: a finite number in ``low..high`` (``nan`` and ``inf`` are refused)."""
    return _bounded("a number", float, low, high, unit)


def seconds(low: float, high: float) -> Callable[[str], float]:
    return number(low, high, "seconds")


seed = whole(*SEED_RANGE)
