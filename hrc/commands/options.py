"""Option types the commands share, so one option means one thing everywhere.

``--device 99`` is the device with index 99 in every command (as in
``hrc talk --list-devices``), and a name otherwise; a part name is a
non-empty lower-case word, never ``''``.  Numbers are checked as they are
parsed, by the ``argtype`` of the same :class:`kit.schema.Bounds` the
files' fields use (the flags' own are below): finite, in a stated range,
so a bad flag is one line and exit 2 before any work.
"""

from __future__ import annotations

import argparse
import re

from kit.schema import SEED, Bounds  # noqa: F401  (SEED: the flags' seed range)

#: wall seconds a node waits for the others to join
WAIT_S = Bounds(0.1, 3600.0)
#: simulated seconds an issue waits for a lost dialogue (a scenario's max_sim_s is at most 3600)
DIALOGUE_TIMEOUT_S = Bounds(1.0, 3600.0)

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
