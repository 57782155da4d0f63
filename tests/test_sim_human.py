"""The simulated human really moves parts (the cameras see it), and its script fires on steps and bus messages."""

from types import SimpleNamespace

import numpy as np
import pybullet as pb
import pytest

from transport.bus import InProcessBus
from kit.errors import InputError
from architecture.messages import DIALOGUE_TOPIC, resolution_payload, resolution_topic
from sim.human import AWAY_X, HumanScript, ScriptError, SimulatedHuman
from sim.pick_and_place import PickAndPlace
from sim.world import World

pytestmark = pytest.mark.slow


@pytest.fixture
def world():
    with World.load(seed=2) as w:
        yield w


def settle(world, seconds=2.5):
    world.advance_to(world.now + seconds)


def pixels_of(world, part, width=160, height=120):
    """Pixels of ``part`` in an outside view of the table (segmentation buffer of a real render)."""
    view = pb.computeViewMatrix((1.9, -0.15, 1.6), (0.75, -0.15, 0.62), (0, 0, 1))
    projection = pb.computeProjectionMatrixFOV(60, width / height, 0.1, 5.0)
    _, _, _, _, seg = pb.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER, physicsClientId=world.client)
    mask = np.reshape(seg, (height, width)) == world.parts[part]
    ys, xs = np.nonzero(mask)
    return mask.sum(), (xs.mean() if len(xs) else np.nan, ys.mean() if len(ys) else np.nan)


def grasp(world, name):
    behavior = PickAndPlace(world, name)
    behavior.start()
    while behavior.step_index < 5:
        behavior.step()
    assert behavior.holding
    return behavior


def test_moving_a_part_shows_in_the_camera_image(world):
    human = SimulatedHuman(world)
    count_before, centre_before = pixels_of(world, "green_leg")
    human.move_part("green_leg", (0.60, -0.20))
    settle(world)
    count_after, centre_after = pixels_of(world, "green_leg")
    assert count_before > 20 and count_after > 20
    assert np.hypot(centre_after[0] - centre_before[0], centre_after[1] - centre_before[1]) > 10
    position = world.part_pose("green_leg")[0]
    assert np.allclose(position[:2], (0.60, -0.20), atol=0.01)
    assert abs(position[2] - world.scene.part_z("green_leg")) < 0.005


def test_take_from_gripper_carries_the_part_away_and_put_back_returns_it(world):
    human = SimulatedHuman(world)
    grasp(world, "pink_bar")
    human.take_from_gripper("pink_bar")
    assert world.gripper.held is None
    settle(world, 3.0)
    position = world.part_pose("pink_bar")[0]
    assert np.linalg.norm(position - world.tool_position()) > 0.3
    assert position[0] == pytest.approx(AWAY_X, abs=0.02)
    assert not world.reachable(position)
    human.put_back("pink_bar")
    settle(world, 3.0)
    assert np.linalg.norm(world.part_pose("pink_bar")[0] - world.scene.start_xyz("pink_bar")) < 0.01
    assert abs(world.part_yaw("pink_bar") - world.scene.parts["pink_bar"].start.yaw) < 0.05


def test_the_human_places_a_part_at_its_target(world):
    human = SimulatedHuman(world)
    grasp(world, "green_leg").stop()
    human.place("green_leg")
    settle(world, 3.0)
    assert np.linalg.norm(world.part_pose("green_leg")[0] - world.scene.place_xyz("green_leg")) < 0.01


def test_hand_over_holds_the_part_between_the_fingers_until_the_robot_grasps(world):
    human = SimulatedHuman(world)
    world.gripper.open()
    human.hand_over("purple_top")
    settle(world, 4.0)
    assert np.linalg.norm(world.part_pose("purple_top")[0] - world.tool_position()) < 0.03
    assert world.gripper.in_contact("purple_top")  # pressed against a fingertip: the robot can feel it
    assert human.busy("purple_top")  # still holding it up
    world.gripper.close_on("purple_top")
    for _ in range(60):
        world.step(2)
        world.gripper.attach("purple_top")
    assert world.gripper.held == "purple_top"
    assert not human.busy("purple_top")  # let go once the grasp holds
    settle(world, 1.0)
    assert np.linalg.norm(world.part_pose("purple_top")[0] - world.tool_position()) < 0.005  # centred by the fingers


def test_a_steadying_hand_really_damps_the_part(world):
    human = SimulatedHuman(world)

    def slide(part):
        start = world.part_pose(part)[0]
        pb.resetBaseVelocity(world.parts[part], (0.0, 0.6, 0.0), physicsClientId=world.client)
        world.step(24)
        return np.linalg.norm(world.part_pose(part)[0] - start)

    free = slide("yellow_bar")
    human.hold("orange_top")
    steadied = slide("orange_top")
    assert steadied < 0.8 * free
    assert human.busy("orange_top")  # not released: the robot never held it


def test_script_rules_fire_on_steps_and_on_bus_messages(world):
    human = SimulatedHuman(world)
    bus = InProcessBus()
    script = HumanScript.from_data(human, [
        {"when": {"object": "blue_leg", "event": "step", "step": 2}, "do": "move_part", "xyz": [0.54, 0.13]},
        {"when": {"object": "blue_leg", "event": "resolution", "resolution": "robot_retry"}, "do": "put_back"},
        {"when": {"object": "yellow_bar", "event": "issue", "issue": "positioning"}, "do": "hold"},
    ], bus=bus)
    script.observe(SimpleNamespace(object_name="blue_leg", step_index=1))
    script.observe(SimpleNamespace(object_name="green_leg", step_index=2))
    assert human.log == []
    script.observe(SimpleNamespace(object_name="blue_leg", step_index=2))
    script.observe(SimpleNamespace(object_name="blue_leg", step_index=2))  # fires once
    assert [a for _, a, _ in human.log] == ["move_part"]
    settle(world)
    assert np.allclose(world.part_pose("blue_leg")[0][:2], (0.54, 0.13), atol=0.01)

    bus.publish(resolution_topic("pnp_blue_leg"), resolution_payload("pnp_blue_leg", "robot_retry", object="blue_leg"))
    bus.publish(DIALOGUE_TOPIC, {"issue": "positioning", "object": "yellow_bar", "step": 5, "pauses": False, "node": "pnp_yellow_bar"})
    bus.spin()
    assert [a for _, a, _ in human.log] == ["move_part", "put_back", "hold"]
    settle(world, 3.0)
    assert np.linalg.norm(world.part_pose("blue_leg")[0] - world.scene.start_xyz("blue_leg")) < 0.01


def test_a_step_rule_fires_once_per_attempt_however_long_the_step(world):
    """Campaign finding: 'times: 2' on a step fired on two cycles of the same step, so the second drop of a
    repeated fault was spent before the retry and the robot reported one of two drawn."""
    human = SimulatedHuman(world)
    script = HumanScript.from_data(human, [
        {"when": {"object": "green_leg", "event": "step", "step": 1}, "do": "move_part", "xyz": [0.5, -0.64],
         "times": 2}])
    for activation in (1, 1, 1, 2, 2, 3):
        script.observe(SimpleNamespace(object_name="green_leg", step_index=1, activation=activation))
    assert [a for _, a, _ in human.log] == ["move_part", "move_part"]


@pytest.mark.parametrize("rules, field", [
    ({"when": {"object": "blue_leg", "step": 2}}, "rule 1.do"),
    ([{"when": {"object": "red_door", "step": 2}, "do": "put_back"}], "rule 1.when.object"),
    ([{"when": {"object": "blue_leg", "event": "sneeze"}, "do": "put_back"}], "rule 1.when.event"),
    ([{"when": {"object": "blue_leg", "step": 12}, "do": "put_back"}], "rule 1.when.step"),
    ([{"when": {"object": "blue_leg", "event": "resolution"}, "do": "put_back"}], "rule 1.when.resolution"),
    ([{"when": {"object": "blue_leg", "step": 1}, "do": "juggle"}], "rule 1.do"),
    ([{"when": {"object": "blue_leg", "step": 1}, "do": "move_part"}], "rule 1.xyz"),
    ([{"when": {"object": "blue_leg", "step": 1}, "do": "hold", "speed": 3}], "rule 1.speed"),
    ([{"when": {"object": "blue_leg", "step": 1}, "do": "put_back", "xyz": [1, 2, 3, 4]}], "rule 1.xyz"),
    ([{"when": {"object": "blue_leg", "step": 1}, "do": "put_back", "times": 0}], "rule 1.times"),
])
def test_bad_script_rules_get_one_line(world, rules, field):
    rules = rules if isinstance(rules, list) else [rules]
    with pytest.raises(ScriptError) as err:
        HumanScript.from_data(SimulatedHuman(world), rules, source="scenario.yaml")
    assert isinstance(err.value, InputError)
    message = str(err.value)
    where = field.replace("rule 1.", "[0].")  # the schema names the rule by its index in the list
    assert "scenario.yaml" in message and where in message and "\n" not in message


def test_take_away_puts_a_part_out_of_sight_and_a_rule_can_name_another_part(world):
    human = SimulatedHuman(world)
    script = HumanScript.from_data(human, [
        {"when": {"object": "blue_leg", "event": "step", "step": 6}, "do": "take_away", "part": "purple_top"},
    ])
    count_before, _ = pixels_of(world, "purple_top")
    script.observe(SimpleNamespace(object_name="blue_leg", step_index=6))
    assert script.fired[-1][1:] == ("take_away", "purple_top")
    settle(world, 6.0)
    position = world.part_pose("purple_top")[0]
    assert position[2] < 0.05  # on the floor
    assert count_before > 20 and pixels_of(world, "purple_top")[0] == 0  # gone from the view of the table
    assert np.linalg.norm(world.part_pose("blue_leg")[0] - world.scene.start_xyz("blue_leg")) < 0.003
