"""``hrc tree check|show|run``: validate, draw and dry-run task trees."""

from __future__ import annotations

import json

from architecture.display import ascii_tree, draw_tree
from architecture.dryrun import dry_run, parse_faults, parse_potentials
from architecture.loader import load_tree_spec
from kit.outputs import new_file


def register(commands) -> None:
    tree = commands.add_parser("tree", help="validate, show and dry-run task trees",
                               description="Task trees are YAML files of THEN / AND / OR goal nodes and behaviour leaves; see data/trees/eket.yaml.")
    actions = tree.add_subparsers(dest="tree_command", metavar="ACTION", required=True)

    check = actions.add_parser("check", help="validate a tree file (exit 0, or one line and exit 2)",
                               description="Checks the tree's shape and that every leaf's object is a part of the scene "
                               "the tree will run in, as 'hrc run' does.")
    check.add_argument("file")
    check.add_argument("--scene", metavar="FILE", help="the scene whose parts the leaves name (default: the EKET scene)")
    check.add_argument("--any-objects", action="store_true",
                       help="check only the tree's shape, not its objects (a tree for another world, or a dry run)")
    check.set_defaults(func=check_command)

    show = actions.add_parser("show", help="print the tree, or draw it with --out")
    show.add_argument("file")
    show.add_argument("--out", metavar="FILE.png|FILE.svg", help="draw the tree into a new picture instead (never overwrites)")
    show.set_defaults(func=show_command)

    run = actions.add_parser(
        "run",
        help="dry-run the tree with fake behaviours",
        description="Runs the tree with fake behaviours (each completes in 8 steps) and a fake dialogue that "
        "answers each listed fault with its listed resolution. Each fault fires once, on its leaf's first activation.",
        epilog="example: hrc tree run data/trees/eket.yaml --potentials pink_bar=2,yellow_bar=1 "
        "--faults pink_bar:dropped:human_finish,blue_leg:missed:robot_retry --json",
    )
    run.add_argument("file")
    run.add_argument("--potentials", metavar="LEAF=VALUE,...", help="the potential each leaf reports (default 1.0)")
    run.add_argument("--faults", metavar="LEAF:ISSUE:RESOLUTION,...",
                     help="issues: unreachable, missed, dropped, positioning; resolutions: human_finish, robot_finish, collab_finish, robot_retry, give_up")
    run.add_argument("--max-cycles", type=positive_int, default=100_000, help="give up after this many cycles (default 100000)")
    run.add_argument("--json", action="store_true", help="print only the result as JSON")
    run.set_defaults(func=run_command)


def positive_int(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of cycles above 0")
    return value


def check_command(args) -> int:
    objects = None
    if not args.any_objects:
        from sim.scene import load_scene

        objects = load_scene(args.scene).parts
    spec = load_tree_spec(args.file, objects=objects)
    print(f"{args.file}: ok ({len(spec.root.leaves())} leaves)")
    return 0


def show_command(args) -> int:
    spec = load_tree_spec(args.file)
    if args.out:
        print(f"wrote {draw_tree(spec.root, new_file(args.out, ('.png', '.svg')), title=spec.name)}")
    else:
        print(ascii_tree(spec.root))
    return 0


def run_command(args) -> int:
    spec = load_tree_spec(args.file)
    leaves = {leaf.name for leaf in spec.root.leaves()}
    result = dry_run(spec, parse_potentials(args.potentials, leaves), parse_faults(args.faults, leaves), args.max_cycles)
    if args.json:
        print(json.dumps(result.to_json()))
    else:
        for leaf, issue, resolution in result.faults:
            print(f"fault  {leaf}: {issue} -> {resolution}")
        print(f"order  {' -> '.join(result.order)}")
        print(f"done   {result.done} after {result.cycles} cycles; constraint violations: {len(result.violations)}")
        for violation in result.violations:
            print(f"  violation: {violation}")
    return 0 if result.done and not result.violations else 1
