"""``hrc bench NAME [--json] [--quick] [OPTIONS...]``: one benchmark of benchmarks/, in a process of its own.

The benchmarks sit above everything (they time hrc's parts), so this command runs their one entry
point, ``python -m benchmarks NAME OPTIONS``, rather than importing them.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

from kit.errors import InputError


def available() -> list[str]:
    """The benchmarks' names, found without importing them."""
    spec = importlib.util.find_spec("benchmarks")
    if spec is None or not spec.submodule_search_locations:
        return []
    folder = Path(next(iter(spec.submodule_search_locations)))
    return sorted(p.stem for p in folder.glob("*.py") if not p.stem.startswith("_"))


def register(commands) -> None:
    bench = commands.add_parser("bench", help="run a benchmark and print its figures",
                                description="Benchmarks print measured figures; each times a peer in the same run. "
                                "Also: python -m benchmarks NAME.",
                                epilog="example: hrc bench perception --json")
    bench.add_argument("name", nargs="?", help="benchmark name (see --list)")
    bench.add_argument("--json", action="store_true", help="print the figures as JSON only")
    bench.add_argument("--quick", action="store_true", help="fewer repeats, where the benchmark supports it")
    bench.add_argument("--list", action="store_true", help="list the benchmarks")
    bench.add_argument("options", nargs=argparse.REMAINDER,
                       help="further options for the benchmark itself, e.g. 'hrc bench tree --nodes 10000 --json'")
    bench.set_defaults(func=bench_command)


def bench_command(args) -> int:
    for flag in ("--json", "--quick"):  # given after the name, they land among the options
        if flag in args.options:
            args.options.remove(flag)
            setattr(args, flag[2:], True)
    names = available()
    if args.list or not args.name:
        print("\n".join(names))
        return 0 if args.list else 2
    if args.name not in names:
        raise InputError(f"benchmark {args.name!r}: no such benchmark; choose one of {', '.join(names)}")
    argv = (["--json"] if args.json else []) + (["--quick"] if args.quick else []) + args.options
    return subprocess.run([sys.executable, "-m", "benchmarks", args.name, *argv]).returncode
