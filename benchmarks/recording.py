"""What the Rerun recording costs: the paper's scenario with run.rrd on and off, in the same
benchmark run (alternating, so machine load falls on both alike), wall time ratio (goal <= 1.15)
and the recording's size (goal under 50 MB); the two runs must end alike.  The CPU seconds of the
run (this process and the helpers it waited for) are given too: on a machine shared with other
work they show the cost when wall times swing with the load."""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import sys
import tempfile
import time

from hrc.commands.run import resolve_scenario
from hrc.recording.run_recording import RecordingOptions
from hrc.run import RunOptions, run_scenario

GOAL_RATIO = 1.15
GOAL_MB = 50.0


def cpu_s() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def one_run(record: bool, out: str, camera_hz: float) -> tuple[float, float, dict]:
    options = RunOptions(out=out, quiet=True, recording=RecordingOptions(enabled=record, camera_hz=camera_hz))
    start, cpu0 = time.perf_counter(), cpu_s()
    summary = run_scenario(resolve_scenario("paper"), options).summary
    return time.perf_counter() - start, cpu_s() - cpu0, summary


def outcome(summary: dict) -> tuple:
    """What must not change with the recording.  Simulated end time may move by a cycle either way: a
    dialogue's clock includes the recogniser's measured latency, recorded or not."""
    return (summary["outcome"], [(f["object"], f["issue"], f["resolution"], f["step"]) for f in summary["faults"]],
            sorted(summary["placed"]))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=2, help="pairs of runs (off, on)")
    parser.add_argument("--camera-hz", type=float, default=RecordingOptions.camera_hz)
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    parser.add_argument("--quick", action="store_true", help="one pair of runs")
    args = parser.parse_args(argv if argv is not None else [])
    pairs = 1 if args.quick else args.repeats
    walls, cpus = {False: [], True: []}, {False: [], True: []}
    sizes, same = [], True
    for i in range(pairs):
        ends = {}
        for record in (False, True):
            with tempfile.TemporaryDirectory() as out:
                wall, cpu, summary = one_run(record, f"{out}/r", args.camera_hz)
            walls[record].append(wall)
            cpus[record].append(cpu)
            ends[record] = outcome(summary)
            if record:
                sizes.append(summary["recording"]["mb"])
            if not args.json:
                extra = f", run.rrd {summary['recording']['mb']:.1f} MB, {summary['recording']['images']} images" if record else ""
                print(f"pair {i + 1}: recording {'on ' if record else 'off'} {wall:5.1f} s wall, {cpu:5.1f} s CPU{extra}", flush=True)
        same = same and ends[False] == ends[True]
    off, on = statistics.median(walls[False]), statistics.median(walls[True])
    cpu_off, cpu_on = statistics.median(cpus[False]), statistics.median(cpus[True])
    figures = {"scenario": "paper", "pairs": pairs, "camera_hz": args.camera_hz, "wall_s_off": round(off, 1),
               "wall_s_on": round(on, 1), "ratio": round(on / off, 3), "goal_ratio": GOAL_RATIO,
               "cpu_s_off": round(cpu_off, 1), "cpu_s_on": round(cpu_on, 1), "cpu_ratio": round(cpu_on / cpu_off, 3),
               "rrd_mb": max(sizes), "goal_mb": GOAL_MB, "same_outcome": same}
    print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
