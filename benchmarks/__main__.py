"""``python -m benchmarks [NAME [OPTIONS...]]``: one benchmark with its options, or all with defaults.

The one entry point of the benchmarks (``hrc bench NAME`` runs this in a process of its own): every
module here has one ``main(argv)``, given the options after the name.
"""

import ast
import importlib
import pkgutil
import sys
from pathlib import Path

import benchmarks


def names() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if not m.name.startswith("_"))


def summary(name: str) -> str:
    """The first sentence of the benchmark's docstring, read without importing it (some imports are heavy)."""
    source = Path(benchmarks.__path__[0], f"{name}.py").read_text()
    paragraph = " ".join((ast.get_docstring(ast.parse(source)) or "").split("\n\n")[0].split())
    return paragraph.split(". ")[0].rstrip(".") + "."


def usage() -> str:
    width = max(map(len, names()))
    return "\n".join(["usage: python -m benchmarks [NAME [OPTIONS...]]   (or: hrc bench NAME ...)", "",
                      "With no NAME every benchmark runs with its defaults; 'NAME --help' gives its options.", "",
                      "benchmarks:"] + [f"  {name:<{width}}  {summary(name)}" for name in names()])


def run(name: str, options: list[str], header: bool = False) -> int:
    if header:  # only when all of them run one after another
        print(f"== benchmark {name}", file=sys.stderr, flush=True)
    outcome = importlib.import_module(f"benchmarks.{name}").main(options)
    return outcome if isinstance(outcome, int) else 0


def main(argv: list[str]) -> int:
    if argv and argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    if argv and argv[0] == "--list":
        print("\n".join(names()))
        return 0
    if argv:
        if argv[0] not in names():
            print(f"benchmarks: {argv[0]!r}: no such benchmark; choose one of {', '.join(names())} "
                  "('python -m benchmarks --help' says what each measures)", file=sys.stderr)
            return 2
        return run(argv[0], argv[1:])
    return max([run(name, [], header=True) for name in names()], default=0)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
