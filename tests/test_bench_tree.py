"""``hrc bench tree``: both trees have the asked shape and the figures are printed."""

import json

from benchmarks.tree import level_sizes, our_tree, py_trees_tree
from hrc.cli import main


def count_ours(node):
    return 1 + sum(count_ours(c) for c in node.children)


def count_theirs(node):
    return 1 + sum(count_theirs(c) for c in node.children)


def test_both_trees_have_the_same_number_of_nodes():
    for nodes in (1, 11, 345, 1000):
        assert sum(level_sizes(nodes)) == nodes
        assert count_ours(our_tree(nodes).root) == nodes
        assert count_theirs(py_trees_tree(nodes).root) == nodes


def test_bench_tree_prints_figures(capfd):
    """hrc bench runs the benchmark's one entry point in a process of its own (so its output is the process's)."""
    assert main(["bench", "tree", "--nodes", "300", "--json"]) == 0
    figures = json.loads(capfd.readouterr().out.strip().splitlines()[-1])
    assert figures["nodes"] == 300 and figures["ours_ms"] > 0 and figures["py_trees_ms"] > 0
    assert abs(figures["ratio"] - figures["ours_ms"] / figures["py_trees_ms"]) < 0.01
