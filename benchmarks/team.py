"""The paper's scenario with two robots against one robot, measured in the same run.

Plays ``paper`` (one PR2) and ``paper_team`` (two PR2s across the table,
sim/scenes/eket_team.yaml) one after the other, in one process each, no
recording, and prints the issue's targets for the team run:

- completed, 0 constraint violations, no leaf done twice, no leaf
  claimed by two robots at once;
- the purple top (beyond robot A's reach) placed by robot B with no human
  turn about it;
- fewer human turns than the one-robot run;
- simulated time at most 0.75x the one-robot run (the AND in parallel);
- wall time per simulated second at most 2x the one-robot run.

Timings are noisy on a shared machine: the ratios are of two runs made
back to back, and the load average is printed beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

GOALS = {"sim_ratio": 0.75, "wall_per_sim_ratio": 2.0}


def play(name: str) -> tuple[dict, float]:
    from hrc.commands.run import resolve_scenario
    from hrc.recording.run_recording import RecordingOptions
    from hrc.run import RunOptions, run_scenario

    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = run_scenario(resolve_scenario(name), RunOptions(out=f"{out}/r", quiet=True,
                                                                 recording=RecordingOptions(enabled=False)))
        wall = time.perf_counter() - start
    print(f"  {name}: {wall:6.1f} s wall, {result.summary['sim_s']} s simulated, {result.summary['outcome']}",
          file=sys.stderr, flush=True)
    return result.summary, wall


def figures_of(one: dict, one_wall: float, team: dict, team_wall: float) -> dict:
    purple_turns = sum(f.get("turns") or 0 for f in team["faults"] if f["object"] == "purple_top" and f.get("robot") != "B")
    by_b = team.get("robots", {}).get("B", {}).get("done", [])
    return {
        "load_average": [round(x, 1) for x in os.getloadavg()],
        "one_robot": {"completed": one["completed"], "sim_s": one["sim_s"], "wall_s": round(one_wall, 1),
                      "human_turns": one["human_turns"], "violations": one["constraint_violations"]},
        "team": {"completed": team["completed"], "sim_s": team["sim_s"], "wall_s": round(team_wall, 1),
                 "human_turns": team["human_turns"], "robot_turns": team.get("robot_turns", 0),
                 "violations": team["constraint_violations"], "double_claims": team.get("double_claims"),
                 "done_twice": sum("done twice" in v for v in team["violation_details"]),
                 "robots": team.get("robots", {}), "robots_closest_m": team.get("robots_closest_m"),
                 "robot_contacts": team.get("robot_contacts")},
        "purple_top_by_B_without_human": "purple_top" in by_b and purple_turns == 0,
        "fewer_human_turns": team["human_turns"] < one["human_turns"],
        "sim_ratio": round(team["sim_s"] / one["sim_s"], 3),
        "wall_per_sim_ratio": round((team_wall / team["sim_s"]) / (one_wall / one["sim_s"]), 3),
        "goals": GOALS,
    }


def measure() -> dict:
    one, one_wall = play("paper")
    team, team_wall = play("paper_team")
    return figures_of(one, one_wall, team, team_wall)


def report(f: dict) -> str:
    t, o = f["team"], f["one_robot"]
    lines = [
        f"load average {f['load_average']}",
        f"one robot: completed {o['completed']}, {o['sim_s']} s simulated, {o['wall_s']} s wall, {o['human_turns']} human turns",
        f"two robots: completed {t['completed']}, {t['sim_s']} s simulated, {t['wall_s']} s wall, {t['human_turns']} human turns, "
        f"{t['robot_turns']} robot-robot turns",
        f"  violations {t['violations']}, leaves done twice {t['done_twice']}, double claims {t['double_claims']}, "
        f"robots closest {t['robots_closest_m'] if t['robots_closest_m'] is not None else '> 0.3'} m, contacts {t['robot_contacts']}",
        f"  by robot: " + "; ".join(f"{r}: {', '.join(v['done'])}" for r, v in t["robots"].items()),
        f"purple top by B with no human turn: {f['purple_top_by_B_without_human']}",
        f"fewer human turns: {f['fewer_human_turns']} ({t['human_turns']} against {o['human_turns']})",
        f"simulated time ratio {f['sim_ratio']} (goal <= {GOALS['sim_ratio']})",
        f"wall per simulated second ratio {f['wall_per_sim_ratio']} (goal <= {GOALS['wall_per_sim_ratio']})",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="hrc bench team", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv if argv is not None else [])
    figures = measure()
    print(json.dumps(figures, indent=2) if args.json else report(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
