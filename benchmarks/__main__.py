"""``python -m benchmarks [NAME [OPTIONS...]]``: one benchmark with its options, or all with defaults.

The one entry point of the benchmarks (``hrc bench NAME`` runs this in a process of its own): every
module here has one ``main(argv)``, given the options after the name.
"""

import importlib
import pkgutil
import sys

import benchmarks


def names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if not m.name.startswith("_"))


def run(name: str, options: list[str], header: bool = False) -> int:
    if header:  # only when all of them run one after another
        print(f"== benchmark {name}", file=sys.stderr, flush=True)
    outcome = importlib.import_module(f"benchmarks.{name}").main(options)
    return outcome if isinstance(outcome, int) else 0


def main(argv: list[str]) -> int:
    if argv and argv[0] == "--list":
        print("\n".join(names()))
        return 0
    if argv:
        if argv[0] not in names():
            print(f"benchmarks: {argv[0]!r}: no such benchmark; choose one of {', '.join(names())}", file=sys.stderr)
            return 2
        return run(argv[0], argv[1:])
    return max([run(name, [], header=True) for name in names()], default=0)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
