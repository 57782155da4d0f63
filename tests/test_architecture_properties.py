"""Property tests: random trees, potentials, faults and resolutions.

Always: the task completes, the independent checker finds no violation, a
retry restores exactly the pre-activation state, and while a fault is
being discussed nothing in the tree changes.
"""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from architecture.bus import InProcessBus
from architecture.checker import check_run, events_from_messages
from architecture.dryrun import FAULT_STEPS, MINOR_ISSUES, FakeBehavior
from architecture.loader import NodeSpec, TreeSpec, build_tree
from architecture.messages import COLLAB_FINISH, DIALOGUE_TOPIC, RESOLUTIONS, Issue, resolution_topic
from architecture.tree import TaskTree

MAX_LEAVES = 50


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
        bus.subscribe(DIALOGUE_TOPIC, lambda t, p: self.waiting.append([Issue.from_payload(p), delay]))

    def tick(self):
        for entry in list(self.waiting):
            entry[1] -= 1
            if entry[1] <= 0:
                issue = entry[0]
                resolution = COLLAB_FINISH if issue.issue in MINOR_ISSUES else self.resolutions[issue.node]
                self.bus.publish(resolution_topic(issue.node), {"node": issue.node, "resolution": resolution})
                self.waiting.remove(entry)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_trees_with_random_faults_always_complete_cleanly(data):
    root_spec = data.draw(tree_specs())
    leaves = root_spec.leaves()
    potentials = {l.name: data.draw(st.floats(0.0, 10.0)) for l in leaves}
    faulty = data.draw(st.lists(st.sampled_from([l.name for l in leaves]), unique=True, max_size=len(leaves)))
    faults = {name: data.draw(st.sampled_from(sorted(FAULT_STEPS))) for name in faulty}
    fault_steps = {name: data.draw(st.integers(0, 7)) for name in faulty}
    resolutions = {name: data.draw(st.sampled_from(RESOLUTIONS)) for name in faulty}
    delay = data.draw(st.integers(1, 30))

    def fake(obj):
        return FakeBehavior(obj, potentials[obj], faults.get(obj), fault_step=fault_steps.get(obj))

    bus = InProcessBus()
    tree = TaskTree(build_tree(TreeSpec("random", root_spec), {"PickAndPlace": fake}), bus)
    dialogue = DelayedFakeDialogue(bus, resolutions, delay)
    nodes = list(tree.root.walk())
    resolutions_sent = []
    bus.subscribe("*/resolution", lambda t, p: resolutions_sent.append(p))
    retry_checks = []
    bus.subscribe("*/state", lambda t, p: p["event"] == "reset" and retry_checks.append(
        tree.leaves[p["node"]].state() == tree.leaves[p["node"]].state_at_activation))

    for _ in range(20_000):
        if tree.done:
            break
        before = [n.state() for n in nodes] if tree.paused else None
        answered = len(resolutions_sent)
        dialogue.tick()
        tree.tick()
        if before is not None and len(resolutions_sent) == answered:
            assert [n.state() for n in nodes] == before, "the tree changed while paused"

    assert tree.done, "the task did not complete"
    assert check_run(root_spec, events_from_messages(bus.messages), claimed_done=True) == []
    assert all(retry_checks)
    assert set(tree.done_order) <= {l.name for l in leaves}
