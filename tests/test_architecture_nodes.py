"""Each node type and each resolution, on small trees with fake behaviours."""

import pytest

from architecture.behavior import Status
from transport.bus import InProcessBus
from architecture.checker import check_run, events_from_messages
from architecture.dryrun import FakeBehavior, FakeDialogue, watch_fakes
from architecture.loader import NodeSpec
from architecture.messages import Issue, issue_topic, resolution_topic
from architecture.nodes import And, Leaf, Or, Then, sanitize_potential
from architecture.tree import TaskTree


def leaf(name, potential=1.0, fault=None, fault_step=None):
    return Leaf(name, FakeBehavior(name, potential, fault, fault_step=fault_step), "PickAndPlace", name)


def spec_of(node):
    if isinstance(node, Leaf):
        return NodeSpec("leaf", node.name, behavior="PickAndPlace", object=node.object_name)
    return NodeSpec(node.kind, node.name, children=[spec_of(c) for c in node.children])


def run(root, plans=None, max_cycles=2000):
    bus = InProcessBus()
    tree = TaskTree(root, bus)
    watch_fakes(root, bus)
    FakeDialogue(bus, plans or {})
    done = tree.run(max_cycles)
    violations = check_run(spec_of(root), events_from_messages(bus.messages), claimed_done=done)
    return tree, bus, done, violations


def test_then_runs_children_in_order_whatever_their_potentials():
    root = Then("t", [leaf("a", 0.1), leaf("b", 5.0), leaf("c", 9.0)])
    tree, _, done, violations = run(root)
    assert done and violations == []
    assert tree.done_order == ["a", "b", "c"]


def test_and_runs_best_potential_first_and_needs_all():
    root = And("x", [leaf("a", 1.0), leaf("b", 3.0), leaf("c", 2.0)])
    tree, _, done, violations = run(root)
    assert done and violations == []
    assert tree.done_order == ["b", "c", "a"]


def test_and_with_twelve_children_runs_them_all():
    root = And("wide", [leaf(f"l{i}", 1.0 + i) for i in range(12)])
    tree, _, done, violations = run(root)
    assert done and violations == []
    assert len(tree.done_order) == 12


def test_or_runs_exactly_one_child_the_best():
    root = Or("o", [leaf("a", 1.0), leaf("b", 2.0)])
    tree, _, done, violations = run(root)
    assert done and violations == []
    assert tree.done_order == ["b"]


def test_human_finish_marks_done_at_once_with_level_zero():
    root = Then("t", [leaf("a", fault="dropped"), leaf("b")])
    tree, bus, done, _ = run(root, {"a": "human_finish"})
    a = tree.leaves["a"]
    assert done and a.done and a.activation_level == 0.0
    events = [m.payload["event"] for m in bus.on("a/state")]
    assert events == ["started", "paused", "done"]
    assert a.behavior.step_index == 4  # the robot stopped where the fault struck


def test_robot_finish_resumes_and_is_done_when_finished():
    root = Then("t", [leaf("a", fault="unreachable"), leaf("b")])
    tree, bus, done, _ = run(root, {"a": "robot_finish"})
    assert done and tree.done_order == ["a", "b"]
    assert [m.payload["event"] for m in bus.on("a/state")] == ["started", "paused", "resumed", "done"]
    assert tree.leaves["a"].behavior.step_index == 8


def test_collab_finish_on_a_minor_issue_does_not_pause():
    root = Then("t", [leaf("a", fault="positioning")])
    tree, bus, done, _ = run(root, {"a": "collab_finish"})
    events = [m.payload["event"] for m in bus.on("a/state")]
    assert done and "paused" not in events and "resumed" in events


def test_robot_retry_restores_the_state_at_activation_and_runs_again():
    """Checked against what the test itself saw at activation, not against the copy the restore uses:
    a drifting potential shows a restore that forgets ``activation_potential``, and the behaviour's own
    state shows a retry that never called ``behavior.reset()``."""
    a = Leaf("a", FakeBehavior("a", 1.0, "missed", drift=0.01), "PickAndPlace", "a")
    root = Then("t", [a, leaf("b")])
    bus = InProcessBus()
    tree = TaskTree(root, bus)
    watch_fakes(root, bus)
    FakeDialogue(bus, {"a": "robot_retry"})
    fresh = vars(FakeBehavior("a", 1.0, "missed"))
    at_start, at_reset = [], []
    others = lambda: {n.name: (n.active, n.done) for n in root.walk() if n is not a}  # noqa: E731
    bus.subscribe("a/state", lambda m: m.payload["event"] == "started" and at_start.append(
        ((a.activation_level, a.activation_potential, False, False), others())))
    bus.subscribe("a/state", lambda m: m.payload["event"] == "reset" and at_reset.append(
        (tuple(vars(a.state()).values()), others(), a.paused, dict(a.open_issues), tree.locks.holder("right_arm"),
         {k: vars(a.behavior)[k] for k in ("step_index", "waiting")})))
    assert tree.run(2000)
    (after, others_after, paused, open_issues, holder, behaviour), = at_reset
    before, others_before = at_start[0]
    assert after == before and others_after == others_before
    assert not paused and open_issues == {} and holder is None
    assert behaviour == {k: fresh[k] for k in ("step_index", "waiting")}, "the behaviour was not reset"
    assert tree.done_order == ["a", "b"] and a.attempts == 2


def test_pause_holds_the_arm_and_freezes_the_tree():
    # the potentials drift as parts moved by a human would: a tree that kept spreading would show it
    root = And("x", [leaf("a", 2.0, fault="dropped"), Leaf("b", FakeBehavior("b", 1.0, drift=0.001), "PickAndPlace", "b")])
    root.children[0].behavior.drift = 0.002
    bus = InProcessBus()
    tree = TaskTree(root, bus)  # no dialogue: the fault is never answered
    watch_fakes(root, bus)
    for _ in range(50):
        tree.tick()
    a, b = tree.leaves["a"], tree.leaves["b"]
    assert a.paused
    frozen = {n.name: n.state() for n in root.walk()}
    for _ in range(5000):  # long pause: 250 simulated seconds
        tree.tick()
    assert a.paused and a.active and tree.locks.holder("right_arm") == "a"
    assert not b.active and not b.done
    assert {n.name: n.state() for n in root.walk()} == frozen
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "robot_retry"})
    assert tree.run(5000)  # activation did not drain away during the pause


def test_a_failing_behaviour_becomes_a_fault_not_a_hang():
    class Failing(FakeBehavior):
        def step(self):
            return Status.FAILURE

    root = Then("t", [Leaf("a", Failing("a"), "PickAndPlace", "a")])
    bus = InProcessBus()
    tree = TaskTree(root, bus)
    for _ in range(5):
        tree.tick()
    assert not bus.on(issue_topic("a"))  # the tree raises it: nothing goes round the bus to come back
    issue, = bus.on("dialogue")
    assert issue.payload["issue"] == "failure" and tree.leaves["a"].paused
    assert not tree.leaves["a"].done


@pytest.mark.parametrize("value", [float("inf"), float("nan"), -3.0, None, "x"])
def test_potentials_are_always_finite_and_non_negative(value):
    assert sanitize_potential(value) == 0.0


def test_checker_catches_then_order_or_and_arm_violations():
    spec = NodeSpec("THEN", "t", children=[
        NodeSpec("leaf", "a", behavior="P", object="a"),
        NodeSpec("OR", "o", children=[NodeSpec("leaf", "b", behavior="P", object="b"),
                                      NodeSpec("leaf", "c", behavior="P", object="c")]),
    ])
    from architecture.checker import LeafEvent as E
    assert check_run(spec, [E("a", "started"), E("a", "done"), E("b", "started"), E("b", "done")], True) == []
    assert len(check_run(spec, [E("b", "started"), E("b", "done")], False)) == 1
    assert any("OR" in v for v in check_run(spec, [E("a", "started"), E("a", "done"), E("b", "started"), E("b", "done"),
                                                   E("c", "started"), E("c", "done")]))
    assert any("held the arm" in v for v in check_run(spec, [E("a", "started"), E("b", "started")]))
    assert check_run(spec, [E("a", "started"), E("a", "done")], True)  # claims done but is not


def test_retries_are_bounded_and_an_or_takes_its_other_branch():
    stubborn = Leaf("a", FakeBehavior("a", 5.0, "unreachable", fault_times=99), "PickAndPlace", "a")
    root = Or("o", [stubborn, leaf("b", 1.0)])
    tree, bus, done, violations = run(root, {"a": "robot_retry"})
    assert done and violations == [] and tree.done_order == ["b"]
    assert stubborn.attempts == tree.max_attempts and stubborn.given_up
    assert [m.payload["event"] for m in bus.on("a/state")][-1] == "given_up"


def test_a_then_whose_leaf_gives_up_is_stuck_not_hung():
    root = Then("t", [Leaf("a", FakeBehavior("a", 1.0, "missed", fault_times=99), "PickAndPlace", "a"), leaf("b")])
    tree, bus, done, violations = run(root, {"a": "robot_retry"})
    assert not done and tree.stuck and violations == []
    assert tree.cycles < 2000 and not tree.leaves["b"].active


class MinorThenPausing(FakeBehavior):
    """Raises a minor positioning issue, then a pausing dropped one, in one attempt."""

    def step(self):
        if self.step_index == 1 and not self.fault_fired:
            self.fault_fired = True
            self._report(Issue("positioning", self.object_name, 1, pauses=False))
            self._report(Issue("dropped", self.object_name, 1))
            self.waiting = True
            return Status.RUNNING
        return super().step()


def test_a_minor_issues_answer_does_not_release_a_pausing_fault():

    a = Leaf("a", MinorThenPausing("a"), "PickAndPlace", "a")
    bus = InProcessBus()
    tree = TaskTree(Then("t", [a]), bus)
    watch_fakes(tree.root, bus)
    for _ in range(5):
        tree.tick()
    assert a.paused
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "collab_finish", "issue": "positioning"})
    tree.tick()
    assert a.paused, "the positioning answer must not un-pause the dropped fault"
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "collab_finish", "issue": "positioning"})
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "robot_retry", "issue": "missed"})
    tree.tick()
    assert a.paused, "answers to issues that are not open are stale and ignored"
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "robot_retry", "issue": "dropped"})
    tree.tick()
    assert not a.paused and a.attempts == 2  # reset, then chosen again in the same cycle
    assert [m.payload["event"] for m in bus.on("a/state")] == ["started", "paused", "reset", "started"]


def test_finishing_a_failed_motion_restarts_the_leaf_instead_of_looping():
    class FailsOnce(FakeBehavior):
        def step(self):
            if not getattr(self, "failed", False):
                self.failed = True
                return Status.FAILURE
            return super().step()

    a = Leaf("a", FailsOnce("a"), "PickAndPlace", "a")
    tree, bus, done, violations = run(Then("t", [a]), {"a": "robot_finish"})
    assert done and violations == []
    assert [m.payload["event"] for m in bus.on("a/state")] == ["started", "paused", "reset", "started", "done"]
