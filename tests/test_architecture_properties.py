"""Property tests: random trees, drifting potentials, faults that repeat, and resolutions.

Always: the task completes, or it is stuck because a leaf it needs gave up
after its bounded retries; the independent checker finds no violation; a
retry restores exactly the pre-activation state of the leaf and a fresh
behaviour; and while a fault is being discussed nothing in the tree
changes, although the potentials keep drifting underneath.

CI runs a fixed set of examples (derandomized); ``python -m benchmarks
tree_faults`` runs many more, with a random seed, through the same test.
"""

import os
from collections import Counter

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from transport.bus import InProcessBus
from architecture.checker import check_run, events_from_messages
from architecture.dryrun import FAULT_STEPS, MINOR_ISSUES, FakeBehavior, watch_fakes
from architecture.loader import NodeSpec, TreeSpec, build_tree
from architecture.messages import COLLAB_FINISH, DIALOGUE_TOPIC, RESOLUTIONS, Issue, resolution_topic
from architecture.tree import TaskTree

MAX_LEAVES = 50
EXAMPLES = int(os.environ.get("HRC_PROPERTY_EXAMPLES", "60"))
#: how the examples ended, for the benchmark: completed / stuck, and how many leaves gave up
OUTCOMES: Counter = Counter()


@st.composite
def tree_specs(draw, depth=0, counter=None):
    counter = counter if counter is not None else [0]
    make_leaf = depth >= 4 or counter[0] >= MAX_LEAVES - 6 or draw(st.booleans())
    if make_leaf and depth > 0:
        counter[0] += 1
        name = f"leaf{counter[0]}"
        return NodeSpec("leaf", name, behavior="PickAndPlace", object=name)
    kind = draw(st.sampled_from(["THEN", "AND", "OR"]))
    width = draw(st.integers(1, 5))
    children = [draw(tree_specs(depth + 1, counter)) for _ in range(width)]
    counter[0] += 1
    return NodeSpec(kind, f"{kind.lower()}{counter[0]}", children=children)


class DelayedFakeDialogue:
    """Fake dialogue that answers after a number of cycles, so pauses last."""

    def __init__(self, bus, resolutions, delay):
        self.bus, self.resolutions, self.delay = bus, resolutions, delay
        self.waiting = []
        bus.subscribe(DIALOGUE_TOPIC, lambda m: self.waiting.append([Issue.from_payload(m.payload), delay]))

    def tick(self):
        for entry in list(self.waiting):
            entry[1] -= 1
            if entry[1] <= 0:
                issue = entry[0]
                resolution = COLLAB_FINISH if issue.issue in MINOR_ISSUES else self.resolutions[issue.node]
                self.bus.publish(resolution_topic(issue.node), {"node": issue.node, "resolution": resolution})
                self.waiting.remove(entry)


@settings(max_examples=EXAMPLES, deadline=None, derandomize="HRC_PROPERTY_EXAMPLES" not in os.environ,
          suppress_health_check=[HealthCheck.too_slow], database=None)
@given(data=st.data())
def test_random_trees_with_random_faults_always_complete_cleanly(data):
    root_spec = data.draw(tree_specs())
    leaves = root_spec.leaves()
    potentials = {l.name: data.draw(st.floats(0.0, 10.0)) for l in leaves}
    drifts = {l.name: data.draw(st.sampled_from([0.0, 0.0, 0.001, -0.002, 0.01])) for l in leaves}
    faulty = data.draw(st.lists(st.sampled_from([l.name for l in leaves]), unique=True, max_size=len(leaves)))
    faults = {name: data.draw(st.sampled_from(sorted(FAULT_STEPS))) for name in faulty}
    fault_steps = {name: data.draw(st.integers(0, 7)) for name in faulty}
    fault_times = {name: data.draw(st.integers(1, 6)) for name in faulty}   # more than max_attempts: gives up
    resolutions = {name: data.draw(st.sampled_from(RESOLUTIONS)) for name in faulty}
    delay = data.draw(st.integers(1, 30))

    def fake(obj):
        return FakeBehavior(obj, potentials[obj], faults.get(obj), fault_step=fault_steps.get(obj),
                            fault_times=fault_times.get(obj, 1), drift=drifts[obj])

    bus = InProcessBus()
    tree = TaskTree(build_tree(TreeSpec("random", root_spec), {"PickAndPlace": fake}), bus)
    watch_fakes(tree.root, bus)
    dialogue = DelayedFakeDialogue(bus, resolutions, delay)
    nodes = list(tree.root.walk())
    resolutions_sent = []
    bus.subscribe("*/resolution", lambda m: resolutions_sent.append(m.payload))
    at_start, retry_checks = {}, []
    bus.subscribe("*/state", lambda m: m.payload["event"] == "started" and at_start.__setitem__(
        m.payload["node"], (tree.leaves[m.payload["node"]].activation_level, tree.leaves[m.payload["node"]].activation_potential)))

    def check_retry(name):
        leaf = tree.leaves[name]
        retry_checks.append((name, leaf.state() == type(leaf.state())(*at_start[name], False, False)
                             and not leaf.paused and not leaf.open_issues and leaf.behavior.step_index == 0
                             and not leaf.behavior.waiting and tree.locks.holder("right_arm") is None))

    bus.subscribe("*/state", lambda m: m.payload["event"] == "reset" and check_retry(m.payload["node"]))

    for _ in range(20_000):
        if tree.done or tree.stuck:
            break
        before = [n.state() for n in nodes] if tree.paused else None
        answered = len(resolutions_sent)
        dialogue.tick()
        tree.tick()
        if before is not None and len(resolutions_sent) == answered:
            assert [n.state() for n in nodes] == before, "the tree changed while paused"

    gave_up = [leaf for leaf in tree.leaves.values() if leaf.given_up]
    assert tree.done or (tree.stuck and gave_up), "the task neither completed nor got stuck on a leaf that gave up"
    assert check_run(root_spec, events_from_messages(bus.messages), claimed_done=tree.done) == []
    assert all(ok for _, ok in retry_checks), [name for name, ok in retry_checks if not ok]
    assert all(leaf.attempts <= tree.max_attempts for leaf in tree.leaves.values()), "retries are not bounded"
    assert all(resolutions[leaf.name] == "give_up"
               or (fault_times.get(leaf.name, 1) >= tree.max_attempts and resolutions[leaf.name] == "robot_retry")
               for leaf in gave_up), "a leaf gave up that had attempts left and was not told to give up"
    assert set(tree.done_order) <= {l.name for l in leaves}
    OUTCOMES["completed" if tree.done else "stuck"] += 1
    OUTCOMES["leaves gave up"] += len(gave_up)
    OUTCOMES["retries"] += len(retry_checks)
