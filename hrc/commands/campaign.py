"""``hrc campaign``: many random fault scenarios through the real stack, and a table of what became of them."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from kit.errors import InputError
from hrc.commands import options


def register(commands) -> None:
    campaign = commands.add_parser(
        "campaign", help="run random fault scenarios end to end and count completed / gave up / findings",
        description="Draws N scenarios at random (which parts fault and how, repeated faults, parts taken away, "
        "the human's answers as yes / no / another word / silence in espeak-ng voices and rates the fixtures do "
        "not use, with and without noise) and runs each with 'hrc run' in a process of its own under a wall-clock "
        "bound. Prints a line per run and then a table by fault type; writes every scenario, its audio and its "
        "report under --out, campaign.json, failing.txt (the 'hrc run FILE' of each failing run) and campaign.png.",
        epilog="The same --seed draws the same runs whatever --jobs is: run i depends only on (seed, i).",
    )
    campaign.add_argument("--runs", type=int, default=10, metavar="N", help="how many scenarios (1-10000, default 10)")
    campaign.add_argument("--seed", type=options.SEED.argtype, default=0, metavar="S",
                          help=f"the draw's seed, {options.SEED.text} (default 0)")
    campaign.add_argument("--jobs", type=int, default=1, metavar="J", help="runs at a time (1-16, default 1)")
    campaign.add_argument("--out", metavar="DIR", help="campaign folder (default campaigns/<time>/); must not exist")
    campaign.add_argument("--wall-bound", type=float, default=None, metavar="S",
                          help="seconds of wall time a run may take before it counts as a hang (default 600)")
    campaign.add_argument("--json", action="store_true", help="print only the result as JSON (progress on stderr)")
    campaign.set_defaults(func=campaign_command)


def campaign_command(args) -> int:
    from hrc.campaign import DEFAULT_WALL_BOUND_S, Campaign, format_table

    if not 1 <= args.runs <= 10000:
        raise InputError(f"--runs {args.runs}: give 1-10000 runs")
    if not 1 <= args.jobs <= 16:
        raise InputError(f"--jobs {args.jobs}: give 1-16 runs at a time")
    bound = DEFAULT_WALL_BOUND_S if args.wall_bound is None else args.wall_bound
    if not 1 <= bound <= 86400:
        raise InputError(f"--wall-bound {args.wall_bound}: give 1-86400 seconds")
    out = Path(args.out) if args.out else Path("campaigns") / time.strftime("%Y%m%d-%H%M%S")
    if out.exists():
        raise InputError(f"--out {out}: already exists; name a new folder (a campaign never overwrites one)")
    try:
        out.mkdir(parents=True)
    except OSError as err:
        raise InputError(f"--out {out}: cannot create it ({err.strerror}); name a folder you can write") from None
    stream = sys.stderr if args.json else sys.stdout
    result = Campaign(args.runs, args.seed, out, jobs=args.jobs, wall_bound_s=bound,
                      progress=lambda line: print(line, file=stream, flush=True)).run()
    if args.json:
        print(json.dumps(result))
    else:
        print()
        print(format_table(result))
        print(f"\nfailing runs: {len(result['failing'])}" + "".join(f"\n  hrc run {p}" for p in result["failing"]))
        print(f"chart:  {result['chart']}\nresult: {out / 'campaign.json'}")
    return 1 if result["failing"] else 0
