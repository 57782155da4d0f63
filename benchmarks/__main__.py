"""``python -m benchmarks [NAME [OPTIONS...]]``: one benchmark with its options, or all with defaults."""

import importlib
import inspect
import pkgutil
import sys

import benchmarks


def run(name: str, options: list[str]) -> None:
    print(f"== benchmark {name}", flush=True)
    main = importlib.import_module(f"benchmarks.{name}").main
    main(options) if inspect.signature(main).parameters else main()


def main(argv: list[str]) -> int:
    if argv:
        run(argv[0], argv[1:])
        return 0
    for name in sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if not m.name.startswith("_")):
        run(name, [])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
