"""What the Rerun recording costs, in one process and over Zenoh: the paper's scenario with run.rrd
off and on, on both transports, in one benchmark run (alternating, so machine load falls on all
alike).  Wall-time ratios: recording on / off in one process (goal <= 1.10) and over Zenoh (goal <=
1.15), Zenoh / in-process without recording (goal <= 1.3); the recording's size (goal under 50 MB)
and the media channel's bandwidth per camera.  The runs must end alike: the same outcome, faults,
steps, resolutions and placed parts.  CPU seconds (this process and the nodes it waited for) are
given too: on a shared machine they show the cost when wall times swing with the load."""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import tempfile
import time

from hrc.commands.run import resolve_scenario
from hrc.recording.run_recording import RecordingOptions
from hrc.run import RunOptions, run_scenario

GOALS = {"inprocess": 1.10, "zenoh": 1.15, "zenoh_over_inprocess": 1.3}
GOAL_MB = 50.0
TRANSPORTS = ("inprocess", "zenoh")


def cpu_s() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def one_run(transport: str, record: bool, out: str, camera_hz: float) -> tuple[float, float, dict]:
    options = RunOptions(out=out, quiet=True, transport=transport,
                         recording=RecordingOptions(enabled=record, camera_hz=camera_hz))
    start, cpu0 = time.perf_counter(), cpu_s()
    summary = run_scenario(resolve_scenario("paper"), options).summary
    return time.perf_counter() - start, cpu_s() - cpu0, summary


def outcome(summary: dict) -> tuple:
    """What must not change with the recording or the transport.  Simulated end time may move by a cycle: a
    dialogue's clock includes the recogniser's measured latency."""
    return (summary["outcome"], [(f["object"], f["issue"], f["resolution"], f["step"]) for f in summary["faults"]],
            summary["order"], sorted(summary["placed"]))


def bandwidth(summary: dict) -> dict:
    """The media channel's camera bytes per simulated second and per wall second, each camera (kB/s)."""
    recording, sim_s, wall_s = summary["recording"], summary["sim_s"], summary["wall_s"]
    return {camera: {"kB_per_sim_s": round(n / 1e3 / sim_s, 1), "kB_per_wall_s": round(n / 1e3 / wall_s, 1),
                     "frames": recording["images"][camera], "kB_per_frame": round(n / 1e3 / recording["images"][camera], 1)}
            for camera, n in recording["media_bytes"].items()}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks recording", description=__doc__)
    parser.add_argument("--repeats", type=int, default=2, help="rounds of the four runs (each transport, off and on)")
    parser.add_argument("--camera-hz", type=float, default=RecordingOptions.camera_hz)
    parser.add_argument("--transport", choices=TRANSPORTS, action="append", help="only this one (default both)")
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    parser.add_argument("--quick", action="store_true", help="one round")
    args = parser.parse_args(argv if argv is not None else [])
    transports = tuple(args.transport or TRANSPORTS)
    rounds = 1 if args.quick else args.repeats
    load_before = os.getloadavg()[0]
    walls = {(t, r): [] for t in transports for r in (False, True)}
    cpus = {key: [] for key in walls}
    sizes, media, ends = [], {}, set()
    for i in range(rounds):
        for transport in transports:
            for record in (False, True):
                with tempfile.TemporaryDirectory() as out:
                    wall, cpu, summary = one_run(transport, record, f"{out}/r", args.camera_hz)
                walls[(transport, record)].append(wall)
                cpus[(transport, record)].append(cpu)
                ends.add(json.dumps(outcome(summary)))
                extra = ""
                if record:
                    sizes.append(summary["recording"]["mb"])
                    media[transport] = bandwidth(summary)
                    extra = f", run.rrd {summary['recording']['mb']:.1f} MB, {summary['recording']['images']} images"
                if not args.json:
                    print(f"round {i + 1}: {transport:<9} recording {'on ' if record else 'off'} {wall:6.1f} s wall, "
                          f"{cpu:6.1f} s CPU{extra}", flush=True)
    wall = {key: statistics.median(v) for key, v in walls.items()}
    cpu = {key: statistics.median(v) for key, v in cpus.items()}
    figures = {"scenario": "paper", "rounds": rounds, "camera_hz": args.camera_hz, "load_before": load_before,
               "wall_s": {f"{t}_{'on' if r else 'off'}": round(w, 1) for (t, r), w in wall.items()},
               "cpu_s": {f"{t}_{'on' if r else 'off'}": round(c, 1) for (t, r), c in cpu.items()},
               "ratio": {t: round(wall[(t, True)] / wall[(t, False)], 3) for t in transports},
               "cpu_ratio": {t: round(cpu[(t, True)] / cpu[(t, False)], 3) for t in transports},
               "goals": GOALS, "rrd_mb": max(sizes), "goal_mb": GOAL_MB, "media": media, "same_outcome": len(ends) == 1}
    if set(transports) == set(TRANSPORTS):
        figures["ratio"]["zenoh_over_inprocess"] = round(wall[("zenoh", False)] / wall[("inprocess", False)], 3)
        figures["cpu_ratio"]["zenoh_over_inprocess"] = round(cpu[("zenoh", False)] / cpu[("inprocess", False)], 3)
    figures["load_after"] = os.getloadavg()[0]
    if not args.json:
        print(f"  load average {figures['load_before']:.1f} before, {figures['load_after']:.1f} after")
        for name, ratio in figures["ratio"].items():
            print(f"  {name:<21} {ratio:.3f}x wall, {figures['cpu_ratio'][name]:.3f}x CPU (goal <= {GOALS[name]})")
        for transport, cameras in media.items():
            for camera, b in cameras.items():
                print(f"  media, {transport:<9} {camera:<15} {b['kB_per_sim_s']:7.1f} kB per simulated s, "
                      f"{b['kB_per_wall_s']:7.1f} kB per wall s ({b['frames']} frames, {b['kB_per_frame']} kB each)")
        print(f"  same outcome in every run: {figures['same_outcome']}; run.rrd at most {figures['rrd_mb']} MB")
    print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
