"""The randomized fault campaign as a benchmark, on a local Ray instance.

Targets: a fixed-seed campaign of at least 500 runs with 0 constraint
violations, 0 crashes, 0 hangs, 0 drawn faults that never fired (or fired
as another type), every give-up with the reason the robot declared, the
table by fault type; scaling from 1 to 2 workers; campaign throughput
against today's (the code at ``--baseline``, the commit this work started
from), both measured in this run on this machine.

1. Today's: the first ``--today-runs`` scenarios of the campaign played by
   the baseline code (its ``hrc run``, from ``git archive``), two at a
   time, as the campaign ran them before.
2. The campaign's first ``--scaling-runs`` runs on a 1-worker Ray
   instance, then the rest on ``--workers`` (2).  Runs differ in length,
   so each rate is given per run and per simulated second.

SIGTERM (or Ctrl-C) stops it: the runs that finished are tallied and the
figures printed; ``--resume DIR`` goes on later.

``--compare N`` measures throughput alone, and fairly on a shared machine:
today's code and this code each play the campaign's first N scenarios,
two at a time in the same way (threads, an ``hrc run`` process each, this
code's as the campaign plays it now), one after the other in this run.
Besides runs per hour it gives the CPU seconds the runs took (their
processes and everything they waited for, from ``getrusage``): the share
of a loaded machine a run gets varies, the CPU it needs much less.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from hrc.campaign import Campaign
from hrc.campaign_draw import PARTS, draw_scenario
from hrc.campaign_play import DEFAULT_WALL_BOUND_S, PLAY_FLAGS
from hrc.campaign_progress import CampaignProgress
from hrc.campaign_tally import format_table
from hrc.scenario import REPO

#: the commit before this day's campaign and speed work: "today's" throughput is this code's
BASELINE = "150a325"
WALL_BOUND_S = DEFAULT_WALL_BOUND_S


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks campaign", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--workers", type=int, default=2, help="Ray workers after the scaling runs (default 2)")
    parser.add_argument("--scaling-runs", type=int, default=4, help="runs on 1 worker first (default 4; 0: none)")
    parser.add_argument("--today-runs", type=int, default=4, help="scenarios the baseline code plays (default 4; 0: none)")
    parser.add_argument("--baseline", default=BASELINE, help=f"the commit whose throughput is today's (default {BASELINE})")
    parser.add_argument("--parts", default=None, help="draw only these parts (P,Q; a quick look, not the benchmark)")
    parser.add_argument("--out", default=None, help="campaign folder (default campaigns/bench-<time>)")
    parser.add_argument("--resume", metavar="DIR", help="go on with the benchmark's campaign in DIR")
    parser.add_argument("--compare", type=int, metavar="N", help="only today's code against this code on the first N "
                        "scenarios, two at a time each (runs/h and CPU per run); no campaign")
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv if argv is not None else [])
    out = Path(args.resume or args.out or f"campaigns/bench-{time.strftime('%Y%m%d-%H%M%S')}").resolve()
    signal.signal(signal.SIGTERM, _interrupt)  # 'as many runs as time allows': stop it, and the finished runs count
    say = (lambda line: None) if args.json else (lambda line: print(line, flush=True))
    args.parts = tuple(args.parts.split(",")) if args.parts else PARTS
    figures = {"seed": args.seed, "planned_runs": args.runs, "parts": list(args.parts), "load_before": os.getloadavg()[0]}
    if args.compare:
        compare(args.baseline, args.seed, args.compare, args.parts, out, say, figures)
        return
    try:
        if args.today_runs and not args.resume:
            figures["today"] = today(args.baseline, args.seed, args.today_runs, args.parts, out / "today", say)
        play(args, out, say, figures.setdefault("phases", []))
    except KeyboardInterrupt:
        say("benchmark: stopped; tallying what finished")
    result = json.loads((out / "campaign" / "campaign.json").read_text()) if (out / "campaign" / "campaign.json").is_file() else None
    report(figures, result, say)


def today(baseline: str, seed: int, runs: int, parts: tuple[str, ...], out: Path, say) -> dict:
    """The baseline code plays the campaign's first ``runs`` scenarios two at a time: runs per hour, CPU per run."""
    code = out / "code"
    code.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", baseline], capture_output=True, check=True)
    with tempfile.TemporaryFile() as tar:
        tar.write(archive.stdout)
        tar.seek(0)
        tarfile.open(fileobj=tar).extractall(code, filter="data")
    scenarios = [draw_scenario(seed, i, out / "scenarios", parts)[0] for i in range(runs)]
    say(f"today's code ({baseline}): {runs} runs, two at a time")
    rates = two_at_a_time(scenarios, out / "reports", {**os.environ, "PYTHONPATH": str(code)}, ("--json", "--no-record"),
                          cwd=code)
    say(f"today's code: {runs} runs in {rates['wall_s']:.0f} s wall, {rates['sim_s']:.0f} s simulated, "
        f"{rates['cpu_s_per_run']} s CPU a run")
    return {**rates, "baseline": baseline}


def two_at_a_time(scenarios: list[Path], reports: Path, env: dict, flags: tuple[str, ...], cwd: Path = REPO) -> dict:
    """``hrc run`` on each scenario, two at a time (threads), in ``cwd`` (``python -m`` imports from there first:
    the baseline's folder for today's code); rates, and the CPU of the runs' processes."""
    began = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        played = list(pool.map(lambda s: _timed_run(s, reports / s.stem, env, flags, cwd), scenarios))
    wall = time.perf_counter() - began
    summaries = [summary for summary, _ in played]
    cpu = sum(seconds for _, seconds in played)
    sim = sum(s.get("sim_s", 0.0) for s in summaries)
    runs = len(scenarios)
    return {**_rates(runs, wall, sim), "cpu_s": round(cpu, 1), "cpu_s_per_run": round(cpu / runs, 1),
            "cpu_s_per_sim_s": round(cpu / sim, 3) if sim else None,
            "outcomes": [s.get("outcome", "no summary") for s in summaries]}


def _timed_run(scenario: Path, report: Path, env: dict, flags: tuple[str, ...], cwd: Path) -> tuple[dict, float]:
    """``hrc run`` in a process of its own: its summary, and the CPU seconds of that process and of every
    process it waited for (``wait4``'s account of that one child)."""
    report.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile("w+") as out:
        process = subprocess.Popen([sys.executable, "-m", "hrc.cli", "run", str(scenario), *flags, "--out", str(report)],
                                   stdout=out, stderr=subprocess.DEVNULL, text=True, env=env, cwd=cwd)
        bound = threading.Timer(WALL_BOUND_S, process.kill)   # a hang ends at the campaign's wall bound
        bound.start()
        _, _, usage = os.wait4(process.pid, 0)
        bound.cancel()
        process.returncode = 0                            # reaped here; Popen must not wait again
        out.seek(0)
        try:
            summary = json.loads(out.read())
        except ValueError:
            summary = {}
    return summary, usage.ru_utime + usage.ru_stime


def compare(baseline: str, seed: int, runs: int, parts: tuple[str, ...], out: Path, say, figures: dict) -> None:
    """Today's code, then this code, on the same ``runs`` scenarios, two at a time each: the throughput ratios."""
    figures["today"] = today(baseline, seed, runs, parts, out / "today", say)
    scenarios = sorted((out / "today" / "scenarios").glob("run_*.yaml"))
    say(f"this code: the same {runs} runs, two at a time, as the campaign plays them")
    now = figures["now"] = two_at_a_time(scenarios, out / "now", dict(os.environ), PLAY_FLAGS)  # the code imported here
    say(f"this code: {runs} runs in {now['wall_s']:.0f} s wall, {now['sim_s']:.0f} s simulated, "
        f"{now['cpu_s_per_run']} s CPU a run")
    before = figures["today"]
    figures["throughput_vs_today"] = ratio = {
        **(_ratio(before, now) or {"by_runs": None, "by_sim": None}),
        "by_cpu_per_run": round(before["cpu_s_per_run"] / now["cpu_s_per_run"], 2) if now["cpu_s_per_run"] else None,
        "by_cpu_per_sim_s": round(before["cpu_s_per_sim_s"] / now["cpu_s_per_sim_s"], 2)
        if before["cpu_s_per_sim_s"] and now["cpu_s_per_sim_s"] else None}
    say(f"throughput against today's ({baseline}), same {runs} scenarios: {ratio['by_runs']}x runs/h "
        f"({before['runs_per_hour']} -> {now['runs_per_hour']}), {ratio['by_cpu_per_run']}x less CPU a run "
        f"({before['cpu_s_per_run']} -> {now['cpu_s_per_run']} s), {ratio['by_cpu_per_sim_s']}x less CPU a simulated s "
        f"(load {figures['load_before']:.1f} before, {os.getloadavg()[0]:.1f} after)")
    print(json.dumps({**figures, "goal_met": bool(ratio["by_runs"] and ratio["by_runs"] >= 4), "load_after": os.getloadavg()[0]}))


def play(args, out: Path, say, phases: list[dict]) -> None:
    """The campaign: the scaling runs on one worker, then the rest on ``workers``; each phase's rates."""
    folder = out / "campaign"
    first = 0 if args.resume else min(args.scaling_runs, args.runs)
    plan = ([(first, 1)] if first else []) + [(args.runs, args.workers)]
    for runs, workers in plan:
        resume = folder.is_dir()
        progress = CampaignProgress(runs, stream=sys.stderr)
        campaign = Campaign(runs, args.seed, folder, jobs=workers, wall_bound_s=WALL_BOUND_S, ray="local", parts=args.parts,
                            progress=progress, resume=resume)
        before = {r.index for r in campaign.records}
        with progress:
            result = campaign.run()
        played = [r for r in result["runs"] if r["index"] not in before]
        wall = time.perf_counter() - campaign.playing_since          # Ray's start-up left out
        phase = _rates(len(played), wall, sum(r["sim_s"] for r in played), workers=workers)
        phases.append(phase)
        say(f"{workers} worker(s): {phase['runs']} runs, {phase['runs_per_hour']} runs/h, "
            f"{phase['sim_s_per_wall_s']} simulated s per wall s")
        if campaign.stopped_by is not None:
            raise campaign.stopped_by


def _rates(runs: int, wall: float, sim: float, **extra) -> dict:
    return {**extra, "runs": runs, "wall_s": round(wall, 1), "sim_s": round(sim, 1),
            "runs_per_hour": round(runs * 3600 / wall, 1) if wall > 0 and runs else None,
            "sim_s_per_wall_s": round(sim / wall, 3) if wall > 0 and runs else None}


def report(figures: dict, result: dict | None, say) -> None:
    if result is None:
        print(json.dumps({**figures, "runs": 0, "goal_met": False}))
        return
    say(format_table(result))
    totals = result["totals"]
    phases = figures.get("phases", [])
    one = next((p for p in phases if p["workers"] == 1), None)
    many = next((p for p in reversed(phases) if p["workers"] > 1), None)
    scaling = _ratio(one, many)
    throughput = _ratio(figures.get("today"), many)
    declared = all(r["reason"] for r in result["runs"] if r["outcome"] == "gave_up")
    goals = {"runs >= 500": totals["runs"] >= 500, "0 violations": totals["constraint_violations"] == 0,
             "0 crashes": totals["crashes"] == 0, "0 hangs": totals["hangs"] == 0,
             "0 drawn faults not fired": totals["not_fired"] == 0 and totals["not_as_drawn"] == 0,
             "every give-up declared": declared,
             "throughput >= 4x today's": bool(throughput and throughput["by_runs"] and throughput["by_runs"] >= 4)}
    if one and many:
        say(f"scaling 1 -> {many['workers']} workers: {scaling['by_runs']}x runs/h, {scaling['by_sim']}x simulated s/s")
    if figures.get("today") and many:
        say(f"throughput against today's ({figures['today']['baseline']}): {throughput['by_runs']}x runs/h "
            f"({figures['today']['runs_per_hour']} -> {many['runs_per_hour']}), {throughput['by_sim']}x simulated s/s")
    for goal, met in goals.items():
        say(f"  {'met    ' if met else 'NOT met'}  {goal}")
    print(json.dumps({**figures, "runs": totals["runs"], "totals": totals, "by_fault": result["by_fault"],
                      "gave_up_reasons": result["gave_up_reasons"], "failing": result["failing"],
                      "scaling": scaling, "throughput_vs_today": throughput, "goals": goals,
                      "goal_met": all(goals.values()), "load_after": os.getloadavg()[0], "chart": result["chart"]}))


def _ratio(before: dict | None, after: dict | None) -> dict | None:
    if not before or not after or not before["runs_per_hour"] or not after["runs_per_hour"]:
        return None
    return {"by_runs": round(after["runs_per_hour"] / before["runs_per_hour"], 2),
            "by_sim": round(after["sim_s_per_wall_s"] / before["sim_s_per_wall_s"], 2)
            if before["sim_s_per_wall_s"] else None}


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
