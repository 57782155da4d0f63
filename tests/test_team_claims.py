"""Claims and the team tree, with fake behaviours (no simulator): milliseconds each."""

from architecture.checker import check_run, events_from_messages
from architecture.claims import BUSY_FACTOR, ClaimBoard, ClaimView, arbitrate, bid_value, claim_topic
from architecture.dryrun import FakeBehavior
from architecture.loader import NodeSpec
from architecture.messages import Issue, TEAMMATE_FINISH, issue_topic, resolution_topic
from architecture.nodes import And, Leaf, Or, Then
from architecture.team import SharedBehavior, TeamTaskTree, startable
from transport.bus import InProcessBus


def shared(name, bids: dict, steps=8, faults: dict | None = None):
    """A leaf both robots could run; ``bids`` robot -> potential, ``faults`` robot -> issue."""
    faults = faults or {}
    return Leaf(name, SharedBehavior(name, {robot: FakeBehavior(name, value, faults.get(robot), steps=steps)
                                            for robot, value in bids.items()}), "PickAndPlace", name)


def spec_of(node):
    if isinstance(node, Leaf):
        return NodeSpec("leaf", node.name, behavior="PickAndPlace", object=node.object_name)
    return NodeSpec(node.kind, node.name, children=[spec_of(c) for c in node.children])


def team_run(root, max_cycles=500, robots=("A", "B")):
    bus = InProcessBus()
    tree = TeamTaskTree(root, bus, list(robots))
    done = tree.run(max_cycles)
    return tree, bus, done, check_run(spec_of(root), events_from_messages(bus.messages), claimed_done=done)


def started_by(bus):
    return [(m.payload["node"], m.payload["robot"]) for m in bus.messages
            if m.topic.endswith("/state") and m.payload["event"] == "started"]


# -- the claim board ---------------------------------------------------------

def test_a_second_claim_on_a_held_leaf_is_refused_and_said_so():
    """Breaks if ClaimBoard.claim grants a held leaf to another robot."""
    bus = InProcessBus()
    board = ClaimBoard(bus)
    assert board.claim("pink_bar", "A")
    assert not board.claim("pink_bar", "B")
    assert board.holder("pink_bar") == "A"
    refused = bus.on(claim_topic("refused"))
    assert [m.payload for m in refused] == [{"node": "pink_bar", "robot": "B", "holder": "A"}]


def test_a_lost_robots_claims_return_to_the_pool_and_another_robot_may_claim_them():
    bus = InProcessBus()
    board = ClaimBoard(bus)
    board.claim("pink_bar", "A")
    board.claim("yellow_bar", "B")
    assert board.release_robot("A", "robot lost") == ["pink_bar"]
    assert board.holder("pink_bar") is None and board.holder("yellow_bar") == "B"
    assert board.claim("pink_bar", "B")


def test_the_other_robots_view_shows_the_leaf_as_worked_on():
    bus = InProcessBus()
    board, view_b = ClaimBoard(bus), ClaimView(bus, "B")
    board.claim("pink_bar", "A")
    bus.spin()
    assert view_b.worked_on_by_other("pink_bar")
    board.release("pink_bar", "A", "done")
    bus.spin()
    assert not view_b.worked_on_by_other("pink_bar")


# -- arbitration ---------------------------------------------------------------

def test_the_highest_bid_wins_and_each_robot_gets_one_leaf():
    grants = arbitrate(lambda: ["pink", "yellow"], {"A": {"pink": 0.7, "yellow": 0.6}, "B": {"pink": 0.5, "yellow": 0.55}}, busy=())
    assert [(g.node, g.robot) for g in grants] == [("pink", "A"), ("yellow", "B")]


def test_ties_go_to_the_robot_whose_name_sorts_first_whatever_the_order_of_the_bids():
    for bids in ({"A": {"x": 0.5}, "B": {"x": 0.5}}, {"B": {"x": 0.5}, "A": {"x": 0.5}}):
        assert [(g.node, g.robot) for g in arbitrate(lambda: ["x"], bids, busy=())] == [("x", "A")]


def test_a_busy_robot_bids_lower_and_a_leaf_it_still_wins_waits_for_it():
    """B is busy: its 0.8 counts as 0.4, under A's 0.5, so A gets x; for y B's halved 0.9 still beats A's 0.1: y waits."""
    assert bid_value(0.8, reachable=True, busy=True) == 0.8 * BUSY_FACTOR
    grants = arbitrate(lambda: ["x", "y"], {"A": {"x": 0.5, "y": 0.1}, "B": {"x": 0.8, "y": 0.9}}, busy={"B"})
    assert [(g.node, g.robot) for g in grants] == [("x", "A")]


def test_a_leaf_nobody_has_bid_on_yet_waits_rather_than_go_to_the_first_name():
    """A leaf that became startable after the robots were asked (a reset) has no bids this cycle: it waits one,
    rather than go to whichever robot's name sorts first.  Breaks if arbitrate grants zero bids."""
    assert arbitrate(lambda: ["x"], {"A": {"x": 0.0}, "B": {}}, busy=()) == []


def test_a_part_out_of_reach_bids_lower_than_one_in_reach():
    assert bid_value(0.6, reachable=False, busy=False) < bid_value(0.4, reachable=True, busy=False)


def test_a_reserved_leaf_goes_to_the_teammate_that_said_it_will_take_it():
    grants = arbitrate(lambda: ["x"], {"A": {"x": 0.9}, "B": {"x": 0.2}}, busy=(), reserved={"x": "B"})
    assert [(g.node, g.robot) for g in grants] == [("x", "B")]


# -- the team tree -------------------------------------------------------------

def test_and_branches_run_in_parallel_on_two_robots_and_then_order_holds():
    root = Then("t", [shared("first", {"A": 0.9, "B": 0.3}),
                      And("bars", [shared("pink", {"A": 0.8, "B": 0.4}), shared("yellow", {"A": 0.7, "B": 0.6})]),
                      shared("last", {"A": 0.2, "B": 0.9})])
    tree, bus, done, violations = team_run(root)
    assert done and violations == []
    assert started_by(bus) == [("first", "A"), ("pink", "A"), ("yellow", "B"), ("last", "B")]
    starts = {m.payload["node"]: m.sim_t for m in bus.messages if m.topic.endswith("/state") and m.payload["event"] == "started"}
    ends = {m.payload["node"]: m.sim_t for m in bus.messages if m.topic.endswith("/state") and m.payload["event"] == "done"}
    assert starts["pink"] == starts["yellow"]  # in parallel
    assert starts["last"] >= max(ends["pink"], ends["yellow"])  # THEN waits for the whole AND
    assert starts["pink"] >= ends["first"]


def test_an_or_is_done_once_either_robot_finishes_one_branch_and_the_other_branch_never_starts():
    """Breaks if startable() does not commit an OR to the branch that started."""
    root = Or("top", [shared("purple", {"A": 0.1, "B": 0.8}), shared("orange", {"A": 0.7, "B": 0.2})])
    tree, bus, done, violations = team_run(root)
    assert done and violations == []
    assert started_by(bus) == [("purple", "B")]
    assert tree.done_order == ["purple"]


def test_no_leaf_is_ever_held_by_two_robots():
    root = And("all", [shared(n, {"A": 0.5, "B": 0.5}) for n in "abcdef"])
    tree, bus, done, _ = team_run(root)
    assert done
    held: dict = {}
    for m in bus.messages:
        if m.topic == claim_topic("granted"):
            assert m.payload["node"] not in held
            held[m.payload["node"]] = m.payload["robot"]
        elif m.topic == claim_topic("released"):
            assert held.pop(m.payload["node"]) == m.payload["robot"]
    assert sorted(n for n, _ in started_by(bus)) == list("abcdef")


def test_a_lost_robots_leaf_returns_to_the_pool_and_the_other_robot_finishes_the_task():
    root = Then("t", [shared("a", {"A": 0.9, "B": 0.3}, steps=40), shared("b", {"A": 0.9, "B": 0.3})])
    bus = InProcessBus()
    tree = TeamTaskTree(root, bus, ["A", "B"])
    for _ in range(5):
        tree.tick()
    assert tree.claims.holder("a") == "A"
    assert tree.lose_robot("A") == ["a"]
    assert tree.claims.holder("a") is None
    assert tree.run(500)
    assert started_by(bus) == [("a", "A"), ("a", "B"), ("b", "B")]


def test_a_fault_pauses_only_its_own_leaf_and_teammate_finish_hands_the_leaf_over():
    root = And("bars", [shared("pink", {"A": 0.9, "B": 0.3}, steps=20), shared("yellow", {"A": 0.2, "B": 0.8}, steps=20)])
    bus = InProcessBus()
    tree = TeamTaskTree(root, bus, ["A", "B"])
    for _ in range(3):
        tree.tick()
    bus.publish(issue_topic("pink"), Issue("unreachable", "pink", 0, node="pink").to_payload())
    for _ in range(5):
        tree.tick()
    pink, yellow = tree.leaves["pink"], tree.leaves["yellow"]
    assert pink.paused and not yellow.paused and yellow.behavior.driving.step_index > 3
    asked = bus.on("dialogue")[-1].payload
    assert asked["robot"] == "A" and asked["issue"] == "unreachable"
    bus.publish(resolution_topic("pink"), {"node": "pink", "resolution": TEAMMATE_FINISH, "issue": "unreachable", "teammate": "B"})
    assert tree.run(500)
    assert started_by(bus) == [("pink", "A"), ("yellow", "B"), ("pink", "B")]


def test_startable_follows_then_and_or():
    a, b, c, d = (shared(n, {"A": 1.0}) for n in "abcd")
    root = Then("t", [a, And("x", [b, c]), Or("o", [d])])
    assert [leaf.name for leaf in startable(root)] == ["a"]
    a.done = True
    a.refresh_done()
    assert [leaf.name for leaf in startable(root)] == ["b", "c"]
    b.active = True
    assert [leaf.name for leaf in startable(root)] == ["c"]


def test_a_leaf_no_robot_sees_is_tried_after_a_wait_then_given_up_so_the_team_never_waits_for_ever():
    """Breaks if TeamTaskTree._try_what_nobody_sees never grants a leaf every robot bids 0 for (the run would wait
    until max_sim_s), or grants it before UNSEEN_WAIT_S (a part the human carries back would go to the wrong robot)."""
    from architecture.team import UNSEEN_WAIT_S

    unseen = shared("yellow", {"A": 0.0, "B": 0.0})
    root = And("bars", [shared("pink", {"A": 0.9, "B": 0.0}, steps=5), unseen])
    bus = InProcessBus()
    tree = TeamTaskTree(root, bus, ["A", "B"])
    for _ in range(int(UNSEEN_WAIT_S / tree.cycle_s) - 5):
        tree.tick()
    assert started_by(bus) == [("pink", "A")] and tree.leaves["pink"].done
    for _ in range(20):
        tree.tick()
    assert started_by(bus) == [("pink", "A"), ("yellow", "A")]
    assert next(m for m in bus.on(claim_topic("granted")) if m.payload["node"] == "yellow").payload["bid"] == 0.0


def test_a_robot_that_comes_back_may_bid_again():
    """Breaks if readmit_robot leaves the robot out of the leaves' bidders (a link that broke for a moment
    would hand its robot's side of the table to a robot that cannot reach it)."""
    root = Then("t", [shared("a", {"A": 0.9, "B": 0.3}, steps=40)])
    bus = InProcessBus()
    tree = TeamTaskTree(root, bus, ["A", "B"])
    tree.lose_robot("A")
    assert tree.leaves["a"].behavior.bids() == {"B": 0.3}
    assert tree.readmit_robot("A") and not tree.readmit_robot("A")
    assert tree.leaves["a"].behavior.bids() == {"A": 0.9, "B": 0.3}
    assert tree.run(500) and started_by(bus) == [("a", "A")]
