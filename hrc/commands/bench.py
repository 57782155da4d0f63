"""``hrc bench NAME [--json]``: run one benchmark of benchmarks/ and print its figures."""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import pkgutil

from kit.errors import InputError


def available() -> list[str]:
    import benchmarks

    return sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if not m.name.startswith("_"))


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
    module = importlib.import_module(f"benchmarks.{args.name}")
    if hasattr(module, "measure"):
        figures = module.measure(quick=args.quick) if "quick" in inspect.signature(module.measure).parameters else module.measure()
        if args.json:
            print(json.dumps(figures, indent=2))
        elif hasattr(module, "report"):
            print(module.report(figures))
        else:
            print(json.dumps(figures, indent=2))
        return 0
    if inspect.signature(module.main).parameters:
        argv = (["--json"] if args.json else []) + (["--quick"] if args.quick else []) + args.options
        module.main(argv)
    else:
        module.main()
    return 0
