"""Wall time of the paper's scenario end to end, headless, against physics alone, in one run.

Each repeat, in this process, one after the other (so a loaded machine
weighs on all of them alike):

- run: the paper's scenario as ``hrc run`` runs it in process (tree, PR2
  world, cameras, fault monitors, simulated human, spoken dialogue,
  report; the recording too unless ``--no-record``);
- physics only: a fresh world of the same scene stepped as many physics
  steps as the run took, with no cameras, no tree and no dialogue: the
  floor under the run's wall time;
- with ``--baseline``, before: the same run as before the speed-ups (head
  frames re-rendered at every age, the floor drawn first, every PR2 link
  colliding, no fixed links merged, the posture held by motors, no shape
  culled), the peer the speed-up is measured against;
- with ``--campaign``, one campaign run (``hrc campaign``'s draw ``i`` of
  ``--seed``), now and (with ``--baseline``) before.

Each run must still meet its scenario's expectations (same faults, steps
and resolutions): a run that does not is printed as such.  Wall and CPU
seconds are both given; on a loaded machine CPU seconds say more.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from contextlib import contextmanager, nullcontext
from pathlib import Path

from hrc.commands.options import SEED, OneLineParser
from hrc.commands.run import resolve_scenario
from hrc.recording.run_recording import RecordingOptions
from hrc.run import RunOptions, run_scenario
from kit.schema import Bounds

GOAL_WALL_S = 15.0
#: each repeat is one to four whole runs (minutes each on a loaded machine): more is a typing slip
REPEATS = Bounds(1, 20, whole=True)


@contextmanager
def before_the_speedups():
    """The run as it was before: no reuse of still head frames, the floor drawn first, every link colliding,
    no fixed links merged, the posture held by motors, every shape rendered for every frame."""
    from sim import cameras, culling, posture, pr2
    from sim.sensing import Sensing

    switches = ((Sensing, "REUSE_STILL_FRAMES"), (cameras, "DRAW_FLOOR_LAST"), (pr2, "DROP_UNTOUCHED_COLLISIONS"),
                (pr2, "MERGE_FIXED_LINKS"), (posture, "RIGID_POSTURE"), (culling, "CULL_OUT_OF_VIEW"))
    saved = [getattr(owner, name) for owner, name in switches]
    for owner, name in switches:
        setattr(owner, name, False)
    try:
        yield
    finally:
        for (owner, name), value in zip(switches, saved):
            setattr(owner, name, value)


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def scenario_run(scenario, record: bool) -> dict:
    with tempfile.TemporaryDirectory() as out:
        options = RunOptions(out=f"{out}/r", quiet=True, recording=RecordingOptions(enabled=record))
        summary, wall, cpu = _timed(lambda: run_scenario(scenario, options).summary)
    expected = summary.get("expected", {})
    return {"wall_s": wall, "cpu_s": cpu, "sim_s": summary["sim_s"], "outcome": summary["outcome"],
            "expected_met": expected.get("met") if expected.get("checked") else None}


def physics_only(scenario, sim_s: float) -> dict:
    """The same number of physics steps in a fresh world of the scenario's scene, nothing else."""
    from sim.world import World

    with World.load(scenario.scene, cycle_s=scenario.cycle_s) as world:
        steps = round(sim_s / world.dt)
        _, wall, cpu = _timed(lambda: world.step(steps))
    return {"wall_s": wall, "cpu_s": cpu, "steps": steps}


def campaign_scenario(seed: int, index: int, folder: Path):
    from hrc.campaign_draw import draw_scenario

    path, _ = draw_scenario(seed, index, folder)
    return resolve_scenario(str(path))


def _line(label: str, figures: dict) -> str:
    met = {True: "expected met", False: "expected NOT met", None: "no expectations"}[figures.get("expected_met")]
    return (f"  {label:13s} {figures['wall_s']:6.1f} s wall {figures['cpu_s']:6.1f} s CPU"
            + (f"  {figures['sim_s']:.1f} s simulated, {figures['outcome']}, {met}" if "sim_s" in figures else
               f"  ({figures['steps']} physics steps)"))


def _median(runs: list[dict], key: str) -> float:
    return round(statistics.median(r[key] for r in runs), 1)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="hrc bench run", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=REPEATS.argtype, default=3, help=f"repeats, {REPEATS.text} (default 3)")
    parser.add_argument("--quick", action="store_true", help="one repeat")
    parser.add_argument("--baseline", action="store_true", help="also run each as before the speed-ups")
    parser.add_argument("--campaign", action="store_true", help="also time one campaign run (draw --index of --seed)")
    parser.add_argument("--seed", type=SEED.argtype, default=2026, help=f"campaign seed, {SEED.text} (default 2026)")
    parser.add_argument("--index", type=SEED.argtype, default=0, help="campaign run index (default 0)")
    parser.add_argument("--no-record", action="store_true", help="runs without the recording (run.rrd)")
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv if argv is not None else [])
    if args.quick:
        args.repeats = 1
    say = (lambda line: None) if args.json else (lambda line: print(line, flush=True))
    record = not args.no_record
    paper = resolve_scenario("paper")
    results: dict[str, list[dict]] = {}
    with tempfile.TemporaryDirectory() as folder:
        drawn = campaign_scenario(args.seed, args.index, Path(folder)) if args.campaign else None
        for i in range(args.repeats):
            say(f"repeat {i + 1} of {args.repeats}:")
            plan = [("run", paper, False)] + ([("before", paper, True)] if args.baseline else [])
            if drawn is not None:
                plan += [("campaign run", drawn, False)] + ([("campaign before", drawn, True)] if args.baseline else [])
            for label, scenario, before in plan:
                with before_the_speedups() if before else nullcontext():
                    figures = scenario_run(scenario, record)
                results.setdefault(label, []).append(figures)
                say(_line(label, figures))
                if label == "run":
                    floor = physics_only(scenario, figures["sim_s"])
                    results.setdefault("physics only", []).append(floor)
                    say(_line("physics only", floor))
    out = {"scenario": "paper", "repeats": args.repeats, "recorded": record, "goal_wall_s": GOAL_WALL_S}
    for label, runs in results.items():
        key = label.replace(" ", "_")
        out[f"{key}_wall_s"] = _median(runs, "wall_s")
        out[f"{key}_cpu_s"] = _median(runs, "cpu_s")
        if "expected_met" in runs[0]:
            out[f"{key}_expected_met"] = all(r["expected_met"] is not False for r in runs)
    out["sim_s"] = _median(results["run"], "sim_s")
    out["run_over_physics_wall"] = round(out["run_wall_s"] / max(out["physics_only_wall_s"], 1e-9), 2)
    if args.baseline:
        out["speedup_wall"] = round(out["before_wall_s"] / out["run_wall_s"], 2)
        out["speedup_cpu"] = round(out["before_cpu_s"] / out["run_cpu_s"], 2)
    if drawn is not None and args.baseline:
        out["campaign_speedup_wall"] = round(out["campaign_before_wall_s"] / out["campaign_run_wall_s"], 2)
        out["campaign_speedup_cpu"] = round(out["campaign_before_cpu_s"] / out["campaign_run_cpu_s"], 2)
    out["goal_met"] = out["run_wall_s"] <= GOAL_WALL_S
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
