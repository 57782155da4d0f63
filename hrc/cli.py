"""``hrc``: the command line.  Each command group lives in hrc/commands/."""

from __future__ import annotations

import errno
import importlib
import os
import sys

from kit.errors import InputError
from hrc.commands.options import OneLineParser
from hrc.stopping import describe, exit_code, stopping_on_signals

COMMAND_MODULES = ["tree", "dialogue", "asr", "talk", "perception", "sim", "bench", "run", "view", "campaign", "node", "formats"]


def build_parser(only: str | None = None) -> OneLineParser:
    """The whole command line, or with ``only`` one command of it: importing
    every command's module takes seconds on a busy machine (the simulator,
    OpenCV, Zenoh), and ``hrc talk`` must be listening before then."""
    parser = OneLineParser(
        prog="hrc",
        description="A PR2 that recovers from faults on a hierarchical task by talking them through with a human.",
        epilog="Run 'hrc COMMAND --help' for the options of each command.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in [only] if only in COMMAND_MODULES else COMMAND_MODULES:
        try:
            module = importlib.import_module(f"hrc.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"hrc.commands.{name}":
                raise
            continue
        module.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    parser = build_parser(only=argv[0] if argv else None)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with stopping_on_signals():
            code = int(args.func(args) or 0)
        sys.stdout.flush()  # a full device shows itself here, not in the interpreter's last flush
        return code
    except InputError as err:
        print(f"hrc: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt as err:  # Ctrl-C, SIGTERM or SIGHUP (hrc.stopping)
        print(f"hrc: {describe(err)}", file=sys.stderr)
        return exit_code(err)
    except BrokenPipeError:  # e.g. 'hrc tree show x | head': the reader has gone, not an error of ours
        _drop_stdout()
        return 0
    except OSError as err:
        if err.errno not in (errno.ENOSPC, errno.EIO, errno.EFBIG, errno.EDQUOT):
            raise
        _drop_stdout()
        print(f"hrc: cannot write the output ({err.strerror}); free space on that device or write elsewhere",
              file=sys.stderr)
        return 2


def _drop_stdout() -> None:
    """Nothing more goes to stdout, not even the interpreter's last flush of what is still buffered."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
    sys.stdout = None


if __name__ == "__main__":
    sys.exit(main())
