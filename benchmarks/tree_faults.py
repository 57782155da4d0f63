"""The tree's property test at scale: many random trees, repeated faults, a random seed.

CI runs the same test on a fixed set of 60 examples; this runs
``--examples`` (default 1000) fresh ones and prints how they ended
(completed, or stuck because a needed leaf gave up after its bounded
retries) and how many retries were checked for an exact restore.  Any
broken invariant fails with the example hypothesis shrank it to.

    python -m benchmarks tree_faults --examples 2000
"""

import argparse
import importlib.util
import os
import sys
import time
from pathlib import Path

TEST = Path(__file__).resolve().parents[1] / "tests" / "test_architecture_properties.py"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m benchmarks tree_faults", description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=1000, help="random examples to run (default 1000)")
    args = parser.parse_args(argv or [])
    os.environ["HRC_PROPERTY_EXAMPLES"] = str(args.examples)  # read when the test module loads: random seed
    spec = importlib.util.spec_from_file_location("tree_fault_properties", TEST)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    start = time.perf_counter()
    module.test_random_trees_with_random_faults_always_complete_cleanly()
    seconds = time.perf_counter() - start
    figures = {"examples": sum(module.OUTCOMES[k] for k in ("completed", "stuck")), **dict(module.OUTCOMES),
               "seconds": round(seconds, 1)}
    print(f"{figures['examples']} random trees: {figures.get('completed', 0)} completed, {figures.get('stuck', 0)} stuck "
          f"on a leaf that gave up ({figures.get('leaves gave up', 0)} leaves gave up), "
          f"{figures.get('retries', 0)} retries restored exactly; 0 invariants broken; {seconds:.1f} s")
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
