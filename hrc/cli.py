"""``hrc``: the command line.  Each command group lives in hrc/commands/."""

from __future__ import annotations

import argparse
import importlib
import sys

from kit.errors import InputError

COMMAND_MODULES = ["tree", "dialogue", "asr", "talk", "perception", "sim", "bench", "run", "view", "campaign", "node"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc",
        description="A PR2 that recovers from faults on a hierarchical task by talking them through with a human.",
        epilog="Run 'hrc COMMAND --help' for the options of each command.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"hrc.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"hrc.commands.{name}":
                raise
            continue
        module.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as err:
        print(f"hrc: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("hrc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. 'hrc tree show x | head': the reader has gone, not an error of ours
        sys.stdout = None
        return 0


if __name__ == "__main__":
    sys.exit(main())
