"""One spreading cycle of our tree against one py_trees tick, same shape.

The shape: goal levels cycling THEN / AND / OR (py_trees Sequence /
Parallel / Selector) with a fixed branching factor, trivial leaves,
``nodes`` nodes in all.  Each figure is the median of repeats, both trees
timed in the same run on the same machine.
"""

from __future__ import annotations

import json
import sys

from transport.bus import InProcessBus
from architecture.dryrun import FakeBehavior
from architecture.nodes import And, Leaf, Or, Then
from architecture.tree import TaskTree
from benchmarks._timing import median_ms
from hrc.commands.options import OneLineParser
from kit.schema import Bounds

OURS = {0: Then, 1: And, 2: Or}
#: a million nodes take about a minute to build in each library; more is a typing slip
NODES = Bounds(1, 1_000_000, whole=True)
BRANCHING = 10


def level_sizes(nodes: int, branching: int = BRANCHING) -> list[int]:
    """Node counts per depth: full levels, then a partial last level."""
    sizes, total, width = [], 0, 1
    while total + width <= nodes:
        sizes.append(width)
        total += width
        width *= branching
    if nodes - total:
        sizes.append(nodes - total)
    return sizes


def build_shape(nodes: int, make_goal, make_leaf, branching: int = BRANCHING):
    """Build the same shape in either library from two small factories."""
    sizes = level_sizes(nodes, branching)
    counter = iter(range(nodes))
    levels = [[None] * size for size in sizes]
    for depth in range(len(sizes) - 1, -1, -1):
        below = levels[depth + 1] if depth + 1 < len(sizes) else []
        for i in range(sizes[depth]):
            kids = below[i * branching:(i + 1) * branching]
            n = next(counter)
            levels[depth][i] = make_goal(depth % 3, f"g{n}", kids) if kids else make_leaf(f"l{n}")
    return levels[0][0]


def our_tree(nodes: int) -> TaskTree:
    root = build_shape(nodes, lambda kind, name, kids: OURS[kind](name, kids),
                       lambda name: Leaf(name, FakeBehavior(name, steps=10**9), "PickAndPlace", name))
    return TaskTree(root, InProcessBus())


def py_trees_tree(nodes: int):
    import py_trees

    def goal(kind, name, kids):
        if kind == 0:
            node = py_trees.composites.Sequence(name, memory=False)
        elif kind == 1:
            node = py_trees.composites.Parallel(name, policy=py_trees.common.ParallelPolicy.SuccessOnAll())
        else:
            node = py_trees.composites.Selector(name, memory=False)
        node.add_children(kids)
        return node

    return py_trees.trees.BehaviourTree(build_shape(nodes, goal, lambda name: py_trees.behaviours.Running(name)))


def bench_tree(nodes: int, repeats: int | None = None) -> dict:
    repeats = repeats or max(5, min(200, 200_000 // max(nodes, 1)))
    ours = our_tree(nodes)
    theirs = py_trees_tree(nodes)
    theirs.setup()
    ours_ms = median_ms(ours.tick, repeats)
    theirs_ms = median_ms(theirs.tick, repeats)
    return {"nodes": nodes, "ours_ms": round(ours_ms, 4), "py_trees_ms": round(theirs_ms, 4),
            "ratio": round(ours_ms / theirs_ms, 3), "repeats": repeats}


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="hrc bench tree", description=__doc__)
    parser.add_argument("--nodes", type=NODES.argtype, nargs="*", default=[1000, 10_000, 100_000],
                        help=f"tree sizes to time, each {NODES.text} nodes")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv if argv is not None else [])
    for nodes in args.nodes:
        result = bench_tree(nodes)
        print(json.dumps(result) if args.json else
              f"{nodes:>7} nodes: ours {result['ours_ms']:.3f} ms  py_trees {result['py_trees_ms']:.3f} ms  ratio {result['ratio']:.2f}",
              flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
