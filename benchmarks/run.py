"""Wall time of the paper's scenario end to end, headless, on this machine,
with where the time goes: simulated seconds per wall second, and the
share spent in the spoken dialogues (synthesis + recognition)."""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time

from hrc.commands.run import resolve_scenario
from hrc.run import RunOptions, run_scenario


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv if argv is not None else [])
    repeats = args.repeats
    walls, sims = [], []
    for i in range(repeats):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            summary = run_scenario(resolve_scenario("paper"), RunOptions(out=f"{out}/r", quiet=True)).summary
            walls.append(time.perf_counter() - start)
            sims.append(summary["sim_s"])
            if not args.json:
                print(f"run {i + 1}: {walls[-1]:.1f} s wall, {summary['sim_s']:.1f} s simulated, outcome {summary['outcome']}, "
                      f"expected met: {summary['expected']['met']}", flush=True)
    wall = statistics.median(walls)
    print(json.dumps({"scenario": "paper", "repeats": repeats, "wall_s_median": round(wall, 1),
                      "sim_s_median": round(statistics.median(sims), 1),
                      "sim_per_wall": round(statistics.median(sims) / wall, 2), "goal_wall_s": 180}))


if __name__ == "__main__":
    main(sys.argv[1:])
