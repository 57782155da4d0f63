"""``hrc campaign``: many random fault scenarios through the real stack, and a table of what became of them."""

from __future__ import annotations

import json
import time
from pathlib import Path

from kit.errors import InputError
from hrc.campaign_options import JOBS, RUNS, WALL_BOUND_S
from hrc.commands import options

EXIT_CODES = "exit status: 0 every run completed or gave up for a declared reason; 1 some run is a finding " \
             "(listed in failing.txt); 2 bad input; 128 + the signal when stopped by Ctrl-C or SIGTERM (the finished runs are kept: --resume DIR)"


def register(commands) -> None:
    campaign = commands.add_parser(
        "campaign", help="run random fault scenarios end to end and count completed / gave up / findings",
        description="Draws N scenarios at random (which parts fault and how, repeated faults, parts taken away, "
        "the robot's voice, the human's answers as yes / no / another word / silence in espeak-ng voices and rates "
        "the fixtures do not use, in a quiet room, white noise, babble or over the robot's own voice) and runs each "
        "with 'hrc run' in a process of its own under a wall-clock bound. Progress goes to stderr (a live line on a "
        "terminal, a line per run elsewhere); the table by fault type (faults drawn beside those the robot "
        "reported) goes to stdout. Under --out: every scenario, its audio and its report, campaign.json (rewritten "
        "as each run finishes), failing.txt (the 'hrc run FILE' of each failing run) and campaign.png.",
        epilog="The same --seed draws the same runs whatever --jobs or --ray is: run i depends only on (seed, i). "
        "Ray: each run is a task of one CPU; a worker lost to the cluster is retried (3 times), a run that crashes "
        f"is a crash. Paths are taken from the folder you are in. {EXIT_CODES}",
    )
    campaign.add_argument("--runs", type=RUNS.argtype, default=None, metavar="N", help="how many scenarios (1-10000, default 10)")
    campaign.add_argument("--seed", type=options.SEED.argtype, default=None, metavar="S",
                          help=f"the draw's seed, {options.SEED.text} (default 0)")
    campaign.add_argument("--jobs", type=JOBS.argtype, default=None, metavar="J",
                          help="runs at a time (1-16; default 1, with --ray the machine's CPUs)")
    campaign.add_argument("--out", metavar="DIR", help="campaign folder (default campaigns/<time>/ here); must not exist")
    campaign.add_argument("--resume", metavar="DIR", help="go on with the campaign in DIR: its seed and parts, its "
                          "finished runs kept, the others played (--runs may raise the count)")
    campaign.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                          help="run each scenario as a Ray task: on a new local Ray instance, or on the cluster at "
                          "ADDRESS (e.g. 10.0.0.5:6379, or 'auto' for the one 'ray start' made here)")
    campaign.add_argument("--parts", metavar="P,Q", help="draw only these parts, with the tree cut down to them "
                          "(e.g. green_leg for short runs; default all six)")
    campaign.add_argument("--wall-bound", type=WALL_BOUND_S.argtype, default=None, metavar="S",
                          help="seconds of wall time a run may take before it is killed and counts as a hang (default 2000: "
                          "past a scenario's own max_wall_s, 1800, which stops a slow run as not done)")
    campaign.add_argument("--team", action="store_true", help="two PR2s across the table (sim/scenes/eket_team.yaml): the "
                          "same draw, each fault met by the robot on whose side its part lies; a part claimed by two "
                          "robots fails the run (see hrc/campaign_team.py)")
    campaign.add_argument("--json", action="store_true", help="print only the result as JSON (progress on stderr)")
    campaign.set_defaults(func=campaign_command)


def campaign_command(args) -> int:
    from hrc.campaign import Campaign
    from hrc.campaign_play import DEFAULT_WALL_BOUND_S
    from hrc.campaign_progress import CampaignProgress
    from hrc.campaign_tally import format_table

    runs = 10 if args.runs is None else args.runs
    if not 1 <= runs <= 10000:
        raise InputError(f"--runs {runs}: give 1-10000 runs")
    if args.resume and args.runs is None:
        runs = None                                           # as many as the campaign planned
    jobs = args.jobs if args.jobs is not None else (_cpus() if args.ray else 1)
    if not 1 <= jobs <= 16:
        raise InputError(f"--jobs {jobs}: give 1-16 runs at a time")
    bound = DEFAULT_WALL_BOUND_S if args.wall_bound is None else args.wall_bound
    if not 1 <= bound <= 86400:
        raise InputError(f"--wall-bound {args.wall_bound}: give 1-86400 seconds")
    if args.ray is not None and not args.ray.strip():
        raise InputError("--ray '': give a cluster's address (host:port, or auto), or leave it out for a local instance")
    parts = _parts(args.parts)
    out = _out_folder(args)
    progress = CampaignProgress(runs or 0)
    campaign = Campaign(runs, 0 if args.seed is None else args.seed, out, jobs=jobs, wall_bound_s=bound, parts=parts,
                        ray=args.ray, progress=progress, resume=bool(args.resume), team=args.team)
    with progress:                      # Ctrl-C / SIGTERM (hrc.stopping) end it early, keeping what finished
        result = campaign.run()
    if args.json:
        print(json.dumps(result))
    else:
        print(format_table(result))
        print(f"\nfailing runs: {len(result['failing'])}" + "".join(f"\n  hrc run {p}" for p in result["failing"]))
        print(f"chart:  {result['chart']}\nresult: {campaign.out / 'campaign.json'}")
    if campaign.stopped_by is not None:
        from hrc.stopping import exit_code

        return exit_code(campaign.stopped_by)
    return 1 if result["failing"] else 0


def _out_folder(args) -> Path:
    """The campaign's folder, absolute, from the folder the command was given in."""
    if args.resume:
        if args.out or args.seed is not None or args.parts or args.team:
            raise InputError("--resume: the campaign keeps its folder, seed, parts and robots; leave out --out, --seed, "
                             "--parts and --team")
        out = Path(args.resume).resolve()
        if not out.is_dir():
            raise InputError(f"--resume {args.resume}: no such folder; name the folder of a campaign that started")
        return out
    out = (Path(args.out) if args.out else Path("campaigns") / time.strftime("%Y%m%d-%H%M%S")).resolve()
    if out.exists():
        raise InputError(f"--out {out}: already exists; name a new folder (a campaign never overwrites one), "
                         "or go on with it: --resume")
    try:
        out.mkdir(parents=True)
    except OSError as err:
        raise InputError(f"--out {out}: cannot create it ({err.strerror}); name a folder you can write") from None
    return out


def _parts(text: str | None) -> tuple[str, ...]:
    from hrc.campaign_draw import PARTS

    if not text:
        return PARTS
    parts = tuple(p.strip() for p in text.split(",") if p.strip())
    unknown = [p for p in parts if p not in PARTS]
    if unknown or not parts:
        raise InputError(f"--parts {text}: {unknown[0] if unknown else 'nothing'} is not a part; "
                         f"name some of {', '.join(PARTS)}")
    return parts


def _cpus() -> int:
    import os

    return max(1, min(16, os.cpu_count() or 1))

