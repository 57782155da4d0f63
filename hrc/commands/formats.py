"""``hrc formats``: the reference of every file format (docs/formats.md), from the schemas."""

from __future__ import annotations

import sys


def register(commands) -> None:
    formats = commands.add_parser(
        "formats", help="print the reference of every file a user writes (docs/formats.md)",
        description="Prints every field of every file type (scenario, tree, scene, faults, dialogue, intents, "
        "calibration, campaign options): its type, range, default and meaning, generated from the schemas the "
        "files are checked against. The same page is docs/formats.md.")
    formats.set_defaults(func=formats_command)


def formats_command(args) -> int:
    from hrc.formats import page

    sys.stdout.write(page())
    return 0
