"""Option types the commands share, so one option means one thing everywhere.

``--device 99`` is the device with index 99 in every command (as in
``hrc talk --list-devices``), and a name otherwise; a part name is a
non-empty lower-case word, never ``''``.
"""

from __future__ import annotations

import argparse
import re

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
