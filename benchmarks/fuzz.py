"""Fuzzing every command with bad files and flags drawn from the schemas (hrc/fuzzing.py).

    python -m benchmarks fuzz --examples 5000 [--seed 1] [--subprocess 20]

Prints the count of each outcome by target: tracebacks, hangs, silent
accepts (exit 0 on an input the schema must refuse), user files changed,
other exits (not 0, or 2 with more than one line), clean refusals and
valid accepts; then the first bad outcomes in full.  The goal is 0 in
each of the first five classes.  ``--subprocess N`` also runs N cases
through the real console script (``python -m hrc.cli``) to show the
in-process runs stand for it.
"""

from __future__ import annotations

import argparse
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from hrc.fuzzing import BAD_CLASSES, FILE_TARGETS, PLACEHOLDER, ROOT, Tally, file_case, flag_case, format_tally, run_case


def fuzz(examples: int, seed: int, scratch: Path, files: tuple[str, ...], flags: bool = True) -> Tally:
    tally = Tally()
    count = [0]
    started = time.perf_counter()

    cases = [file_case(files)] if files else []
    cases += [flag_case()] if flags else []

    @settings(max_examples=examples, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(st.one_of(cases))
    def one(case):
        count[0] += 1
        tally.add(run_case(case, scratch / f"case{count[0]:05d}"))
        if count[0] % 250 == 0:
            rate = count[0] / (time.perf_counter() - started)
            print(f"  {count[0]} cases, {rate:.1f}/s, bad so far {sum(tally.counts[c] for c in BAD_CLASSES)}", flush=True)

    random.seed(seed)
    from hypothesis import seed as hypothesis_seed

    hypothesis_seed(seed)(one)()
    return tally


def through_the_console_script(cases: int, seed: int, scratch: Path) -> list[str]:
    """A few cases as a user runs them: one process each; the same classes are expected."""
    problems = []
    drawn = []

    @settings(max_examples=cases, database=None, deadline=None, phases=[Phase.generate], suppress_health_check=list(HealthCheck))
    @given(file_case())
    def collect(case):
        drawn.append(case)

    from hypothesis import seed as hypothesis_seed

    hypothesis_seed(seed)(collect)()
    for index, case in enumerate(drawn):
        folder = scratch / f"sub{index:03d}"
        folder.mkdir(parents=True)
        path = folder / f"{case.target}.yaml"
        path.write_bytes(case.text if isinstance(case.text, bytes) else (case.text or "").encode())
        argv = [a.replace(PLACEHOLDER, str(path)) for a in case.argv]
        done = subprocess.run([sys.executable, "-m", "hrc.cli", *argv], capture_output=True, text=True, cwd=folder,
                              timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
        lines = [line for line in done.stderr.splitlines() if line.strip() and not line.startswith("hrc: warning:")]
        if done.returncode not in (0, 2) or (done.returncode == 2 and len(lines) != 1) or "Traceback" in done.stderr \
                or (case.must_refuse and done.returncode == 0):
            problems.append(f"{case.target} {case.what}: exit {done.returncode}: {done.stderr[-300:]}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks fuzz", description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=1000, help="generated inputs (default 1000)")
    parser.add_argument("--seed", type=int, default=1, help="Hypothesis seed (default 1)")
    parser.add_argument("--targets", default="", help="comma-separated: calibration, dialogue, faults, intents, scenario, scene, "
                        "tree, flags (default all)")
    parser.add_argument("--subprocess", type=int, default=10, help="cases also run through the console script (default 10)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="hrc-fuzz-") as folder:
        started = time.perf_counter()
        chosen = [t for t in args.targets.split(",") if t] or [*FILE_TARGETS, "flags"]
        tally = fuzz(args.examples, args.seed, Path(folder), tuple(t for t in chosen if t in FILE_TARGETS), "flags" in chosen)
        wall = time.perf_counter() - started
        print(f"\n{tally.total} generated inputs in {wall:.0f} s ({tally.total / wall:.1f}/s), seed {args.seed}\n")
        print(format_tally(tally))
        for outcome in tally.bad[:20]:
            print(f"\nBAD {outcome.kind}: {outcome.case.target}: {outcome.case.what}\n  argv {outcome.case.argv}\n"
                  f"  exit {outcome.exit_code}: {outcome.stderr[-500:]}\n  {outcome.detail[-1500:]}")
        problems = through_the_console_script(args.subprocess, args.seed, Path(folder)) if args.subprocess else []
        print(f"\nthrough the console script: {args.subprocess} cases, {len(problems)} bad")
        for problem in problems:
            print(f"  {problem}")
    bad = sum(tally.counts[c] for c in BAD_CLASSES) + len(problems)
    print(f"bad outcomes: {bad} (goal 0)")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
