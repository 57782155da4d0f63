"""The randomized fault campaign as a benchmark: the goal is 100 runs with
0 constraint violations, 0 crashes, 0 hangs, every run completed or given
up with a declared reason.  Prints the table and the JSON line; the chart
is campaign.png in the campaign folder."""

from __future__ import annotations

import argparse
import json
import signal
import time
from pathlib import Path

from hrc.campaign import Campaign
from hrc.campaign_tally import format_table


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default=None, help="campaign folder (default campaigns/bench-<time>)")
    parser.add_argument("--json", action="store_true", help="print only the JSON line")
    args = parser.parse_args(argv if argv is not None else [])
    out = Path(args.out or f"campaigns/bench-{time.strftime('%Y%m%d-%H%M%S')}")
    signal.signal(signal.SIGTERM, _interrupt)  # 'as many runs as time allows': stop it, and the finished runs count
    from hrc.campaign_progress import CampaignProgress

    with CampaignProgress(args.runs) as progress:
        result = Campaign(args.runs, args.seed, out, jobs=args.jobs, progress=progress).run()
    if not args.json:
        print(format_table(result))
    goal_met = not result["interrupted"] and (result["totals"]["constraint_violations"] == 0 and not result["failing"])
    print(json.dumps({"runs": result["totals"]["runs"], "planned_runs": args.runs, "seed": args.seed, "jobs": args.jobs, "wall_s": result["wall_s"],
                      "totals": result["totals"], "failing": result["failing"], "goal_met": goal_met,
                      "chart": result["chart"]}))


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
