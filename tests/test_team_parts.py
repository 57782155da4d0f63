"""A team's parts on the bus without the simulator: a robot's controller, a robot lost mid-step,
and the place yaw that spares a robot facing the other way a half-turn.  Milliseconds each."""

import math
import re
from types import SimpleNamespace

import pytest

from architecture.claims import UNREACHABLE_FACTOR, claim_topic
from architecture.dryrun import FakeBehavior
from architecture.nodes import Leaf, Then
from architecture.remote import command_topic, step_topic
from architecture.team import SharedBehavior, TeamTaskTree
from hrc.team import TeamMind, body_prefix, relayed_topic
from hrc.topics import WORLD, team_policy
from sim.pick_and_place import PickAndPlace
from transport.bus import InProcessBus, NoAnswer, may_publish
from transport.lockstep import CLOCK_TOPIC, ready_topic


def world_readies(bus):
    return [m.payload["t"] for m in bus.on(ready_topic(WORLD))]


def test_a_controller_passes_commands_on_to_its_body_says_so_and_passes_its_reports_back():
    """Breaks if TeamMind drops a command, says it passed one on before it did (the tree would move the clock
    on and the world step its physics before the command), or loses a step report."""
    bus = InProcessBus()
    TeamMind(bus, "B", ["pink_bar"])
    bus.publish(command_topic("pink_bar", "robot/B"), {"node": "pink_bar", "command": "reset", "seq": 7})
    bus.publish(step_topic("pink_bar", body_prefix("B")), {"node": "pink_bar", "seq": 8, "status": "running", "step_index": 2})
    bus.spin()
    topics = [m.topic for m in bus.messages]
    assert topics.index("world/B/pink_bar/command") < topics.index(relayed_topic("B"))
    assert bus.on("world/B/pink_bar/command")[0].payload["seq"] == 7 and bus.on(relayed_topic("B"))[0].payload["seq"] == 7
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


@pytest.mark.parametrize("scenario, role, name, says", [
    ("paper_team", "robot", None, "no --name in"),
    ("paper_team", "robot", "C", "--name C: no such robot"),
    ("paper", "robot", "B", "--name B: "),
    ("paper", "world", None, "has one robot, whose node holds its world"),
])
def test_a_node_that_is_no_part_of_the_run_is_refused_before_it_waits(scenario, role, name, says):
    """Breaks if check_node lets a robot node start without a robot of the team (it would wait, then fail obscurely)."""
    from hrc.commands.run import resolve_scenario
    from hrc.distributed import check_node
    from kit.errors import InputError

    with pytest.raises(InputError, match=re.escape(says)) as refused:
        check_node(resolve_scenario(scenario), role, name)
    assert "\n" not in str(refused.value)
    if scenario == "paper_team" and role == "robot":
        assert "--name A, --name B" in str(refused.value)


def test_the_team_nodes_of_a_run_on_loopback_are_tree_world_a_controller_per_robot_and_dialogue():
    from hrc.commands.run import resolve_scenario
    from hrc.distributed import run_nodes

    nodes = run_nodes(resolve_scenario("paper_team"))
    assert nodes == {"tree": ("tree", []), "world": ("world", []), "robot_A": ("robot", ["--name", "A"]),
                     "robot_B": ("robot", ["--name", "B"]), "dialogue": ("dialogue", [])}
    assert list(run_nodes(resolve_scenario("paper"))) == ["tree", "robot", "dialogue"]


def test_a_team_campaign_draw_depends_only_on_seed_and_index_and_strikes_both_robots(tmp_path):
    """Breaks if the team draw is not reproducible from (seed, i), plays outside the team's scene, moves a part
    beyond reach (no robot would be sure to meet it), or gives both robots one voice."""
    import yaml

    from hrc.campaign_team import draw_team_scenario

    first = [draw_team_scenario(2026, i, tmp_path / "a") for i in range(4)]
    again = [draw_team_scenario(2026, i, tmp_path / "b") for i in (3, 0)]
    assert [d.to_json() for _, d in again] == [first[3][1].to_json(), first[0][1].to_json()]
    kinds = {kind for _, d in first for kind in d.fault_types}
    assert "unreachable" not in kinds and {"dropped", "positioning"} <= kinds
    parts = {part for _, d in first for part in d.faults}
    assert parts & {"yellow_bar", "purple_top"} and parts & {"green_leg", "pink_bar", "blue_leg"}  # B's side and A's
    scenario = yaml.safe_load(first[0][0].read_text())
    assert scenario["scene"].endswith("eket_team.yaml")
    assert scenario["robot_voices"]["A"] == scenario["robot_voice"] != scenario["robot_voices"]["B"]


def test_a_part_claimed_by_two_robots_fails_the_run():
    from hrc.campaign_judge import COMPLETED, RunRecord

    record = RunRecord(0, "run_000.yaml", ["none"], {}, outcome=COMPLETED)
    assert not record.failing
    record.double_claims = 1
    assert record.failing


def test_no_robot_bids_for_a_part_in_the_humans_hands():
    """Breaks if TeamBody.percept_of bids for a part the human is still carrying (campaign seed 2026 run 7: robot B
    bid for the blue leg in the human's hand over the table's middle, was granted it, and closed on the air
    once the human had put it back on A's side)."""
    from hrc.team import TeamBody

    behavior = SimpleNamespace(object_name="blue_leg", potential=lambda: 0.6)
    body = SimpleNamespace(handled_by_human=lambda part: part == "blue_leg", can_take=lambda part: (True, ""))
    assert TeamBody.percept_of(body, "blue_leg", behavior) == [0.0, False]
    body.handled_by_human = lambda part: False
    assert TeamBody.percept_of(body, "blue_leg", behavior) == [0.6, True]
