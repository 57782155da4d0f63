"""A tree whose behaviours run elsewhere: the same run as with the behaviours in hand."""

from transport.bus import InProcessBus
from transport.clock import SimClock
from architecture.dryrun import FakeBehavior, FakeDialogue, watch_fakes
from architecture.nodes import And, Leaf, Or, Then
from architecture.remote import BehaviorHost, RemoteBehavior, RobotLink
from architecture.tree import TaskTree

PLAN = {"a": ("dropped", "robot_retry"), "b": ("positioning", "collab_finish"), "c": ("unreachable", "robot_finish")}


def fakes():
    return {name: FakeBehavior(name, potential, PLAN.get(name, (None,))[0])
            for name, potential in (("a", 2.0), ("b", 1.0), ("c", 3.0), ("d", 0.5))}


def shape(leaf):
    return Then("t", [And("x", [leaf("a"), leaf("b")]), Or("o", [leaf("c"), leaf("d")])])


def run(remote: bool):
    clock = SimClock()
    bus = InProcessBus(clock)
    behaviors = fakes()
    if remote:
        link = RobotLink(bus, clock, list(behaviors))
        root = shape(lambda name: Leaf(name, RemoteBehavior(link, name, name), "PickAndPlace", name))
        host = BehaviorHost(bus, behaviors)
    else:
        root, host = shape(lambda name: Leaf(name, behaviors[name], "PickAndPlace", name)), None
    tree = TaskTree(root, bus, clock)
    watch_fakes(shape(lambda name: Leaf(name, behaviors[name], "PickAndPlace", name)), bus)
    FakeDialogue(bus, {name: resolution for name, (_, resolution) in PLAN.items()})
    assert tree.run(3000)
    return tree, bus, behaviors, host


def test_remote_behaviours_give_the_same_run_message_for_message():
    local_tree, local_bus, _, _ = run(remote=False)
    remote_tree, remote_bus, behaviors, host = run(remote=True)
    assert remote_tree.done_order == local_tree.done_order == ["a", "b", "c"]

    def story(bus):
        return [(m.sim_t, m.topic, m.payload) for m in bus.messages
                if m.topic == "dialogue" or m.topic.endswith(("/state", "/resolution", "/issue"))]
    assert story(remote_bus) == story(local_bus)
    assert host.running == {} and behaviors["c"].step_index == 8  # resumed after the hand-over and finished


def test_the_tree_reaches_its_behaviours_only_through_topics():
    _, bus, behaviors, _ = run(remote=True)
    commands = [m.payload["command"] for m in bus.on("a/command")]
    assert commands[:2] == ["start", "step"] and "reset" in commands  # robot_retry after the drop
    reports = bus.on("a/step")
    assert len(reports) == commands.count("step") and reports[-1].payload["status"] == "success"
    assert all(set(m.payload["potentials"]) == set(behaviors) for m in bus.on("robot/potentials"))
