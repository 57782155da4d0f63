"""A team's parts on the bus without the simulator: the world's clock, a robot's controller, a robot lost mid-step,
and the place yaw that spares a robot facing the other way a half-turn.  Milliseconds each."""

import math
from types import SimpleNamespace

import pytest

from architecture.claims import UNREACHABLE_FACTOR, claim_topic
from architecture.dryrun import FakeBehavior
from architecture.nodes import Leaf, Then
from architecture.remote import command_topic, step_topic
from architecture.team import SharedBehavior, TeamTaskTree
from hrc.team import TeamMind, WorldClock, body_prefix, tick_topic
from hrc.topics import WORLD, team_policy
from sim.pick_and_place import PickAndPlace
from transport.bus import LOST_TOPIC, InProcessBus, NoAnswer, may_publish
from transport.lockstep import CLOCK_TOPIC, ready_topic


def world_readies(bus):
    return [m.payload["t"] for m in bus.on(ready_topic(WORLD))]


def test_the_world_catches_up_only_once_every_live_controller_has_passed_on_its_commands():
    """Breaks if WorldClock catches up on the clock alone (a command relayed after it would miss its cycle),
    or waits for a controller that is lost."""
    bus = InProcessBus()
    caught_up = []
    WorldClock(bus, ["A", "B"], on_time=[lambda message: caught_up.append(message["t"])])
    bus.publish(CLOCK_TOPIC, {"t": 0.05, "cycle": 1})
    bus.publish(tick_topic("A"), {"t": 0.05})
    bus.spin()
    assert caught_up == [] and world_readies(bus) == []
    bus.publish(tick_topic("B"), {"t": 0.05})
    bus.spin()
    assert caught_up == [0.05] and world_readies(bus) == [0.05]
    bus.publish(CLOCK_TOPIC, {"t": 0.1, "cycle": 2})
    bus.publish(tick_topic("A"), {"t": 0.1})
    bus.publish(LOST_TOPIC, {"role": "robot_B"})
    bus.spin()
    assert caught_up == [0.05, 0.1]


def test_a_controller_passes_commands_on_to_its_body_and_its_reports_back_ticking_after_them():
    """Breaks if TeamMind drops or reorders a command, or ticks before the cycle's commands."""
    bus = InProcessBus()
    TeamMind(bus, "B", ["pink_bar"])
    bus.publish(command_topic("pink_bar", "robot/B"), {"node": "pink_bar", "command": "reset", "seq": 7})
    bus.publish(CLOCK_TOPIC, {"t": 0.05, "cycle": 1})
    bus.publish(step_topic("pink_bar", body_prefix("B")), {"node": "pink_bar", "seq": 8, "status": "running", "step_index": 2})
    bus.spin()
    topics = [m.topic for m in bus.messages if m.role == "" and m.topic.startswith("world/B/")]
    assert topics.index("world/B/pink_bar/command") < topics.index(tick_topic("B"))
    assert bus.on("world/B/pink_bar/command")[0].payload["seq"] == 7
    assert bus.on("robot/B/pink_bar/step")[0].payload["step_index"] == 2


def test_a_controller_bids_from_its_bodys_percepts_and_nothing_for_a_leaf_another_robot_holds():
    """Breaks if TeamMind bids for a leaf claimed by another robot, ignores reach, or answers before the world."""
    bus = InProcessBus()
    TeamMind(bus, "B", ["pink_bar", "purple_top", "yellow_bar"])
    bus.publish(claim_topic("granted"), {"node": "yellow_bar", "robot": "A", "bid": 0.5})
    bus.publish(CLOCK_TOPIC, {"t": 0.05, "cycle": 1, "sense": ["pink_bar", "purple_top", "yellow_bar"]})
    bus.spin()
    assert bus.on(ready_topic("robot/B")) == []
    bus.publish(ready_topic(WORLD), {"t": 0.05, "percepts": {"B": {"pink_bar": [0.4, False], "purple_top": [0.8, True],
                                                                     "yellow_bar": [0.9, True]}}})
    bus.spin()
    ready = bus.on(ready_topic("robot/B"))[0].payload
    assert ready["t"] == 0.05
    assert ready["potentials"] == {"pink_bar": pytest.approx(0.4 * UNREACHABLE_FACTOR), "purple_top": 0.8, "yellow_bar": 0.0}


def test_a_team_policy_lets_each_controller_speak_for_its_own_robot_only():
    """Breaks if team_policy lets robot A's process command robot B's arm or answer for B."""
    policy = team_policy(["A", "B"])
    assert may_publish(policy, "robot_A", "world/A/pink_bar/command")
    assert not may_publish(policy, "robot_A", "world/B/pink_bar/command")
    assert not may_publish(policy, "robot_A", "robot/B/ready")
    assert may_publish(policy, WORLD, "world/ready") and may_publish(policy, WORLD, "world/B/pink_bar/step")
    assert not may_publish(policy, WORLD, "world/B/pink_bar/command")


class Unanswered(FakeBehavior):
    """A behaviour whose robot does not answer a step (its process went)."""

    def __init__(self, *args, lose=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.lose = lose

    def step(self):
        self.lose()
        raise NoAnswer("robot_A is gone", "robot_A")


def test_a_robot_lost_while_the_tree_waits_for_its_step_gives_its_leaf_back_and_the_other_finishes():
    """Breaks if TeamTaskTree._step lets the NoAnswer of a lost robot end the run."""
    bus = InProcessBus()
    holder = {}
    a = Unanswered("a", 0.9, steps=8, lose=lambda: holder["tree"].lose_robot("A"))
    root = Then("t", [Leaf("a", SharedBehavior("a", {"A": a, "B": FakeBehavior("a", 0.3, steps=8)}), "PickAndPlace", "a")])
    tree = holder["tree"] = TeamTaskTree(root, bus, ["A", "B"])
    assert tree.run(200)
    assert [m.payload["robot"] for m in bus.on(claim_topic("granted"))] == ["A", "B"]


def test_a_robot_not_lost_that_does_not_answer_still_stops_the_run():
    bus = InProcessBus()
    a = Unanswered("a", 0.9, steps=8, lose=lambda: None)
    root = Then("t", [Leaf("a", SharedBehavior("a", {"A": a, "B": FakeBehavior("a", 0.3, steps=8)}), "PickAndPlace", "a")])
    with pytest.raises(NoAnswer):
        TeamTaskTree(root, bus, ["A", "B"]).run(20)


@pytest.mark.parametrize("wrist, place, chosen", [
    (math.pi, 0.0, math.pi),              # robot B, facing A: grasped at yaw pi, placed at pi, not turned back to 0
    (0.0, 0.0, 0.0),                      # robot A: as the scene says
    (0.1, math.pi / 2, math.pi / 2),      # a quarter-turn either way: the scene's
    (-0.1, math.pi / 2, math.pi / 2),
])
def test_the_place_yaw_spares_the_wrist_a_half_turn_but_keeps_the_scenes_on_a_tie(wrist, place, chosen):
    """Breaks if _choose_place_yaw always takes the scene's yaw (robot B turns its wrist half round, slowly,
    while the human aligns) or flips on a near tie (the one-robot run would change)."""
    behavior = SimpleNamespace(world=SimpleNamespace(tool_yaw=lambda: wrist))
    assert PickAndPlace._choose_place_yaw(behavior, place) == pytest.approx(chosen)
