"""PickAndPlace on the real PR2: every part placed within 1 cm, faults pause it, failures are never success."""

import math

import numpy as np
import pytest

from architecture.behavior import Behavior, Status
from sim.human import SimulatedHuman
from sim.ik import NEUTRAL_TOOL_POSITION
from sim.pick_and_place import CartesianMotion, PickAndPlace, Progress
from sim.world import World
from test_sim_support import FakeGroundTruthMonitor, place_error, run, step_durations

pytestmark = pytest.mark.slow


@pytest.fixture
def world():
    with World.load(seed=1) as w:
        yield w


def place(world, name):
    behavior = PickAndPlace(world, name)
    assert isinstance(behavior, Behavior) and behavior.step_index == 0
    issues = behavior.issues  # what its monitor saw
    behavior.start()
    status, trace = run(behavior)
    assert status is Status.SUCCESS, behavior.failure
    assert not issues and not behavior.holding
    world.advance_to(world.now + 1.0)  # it stays put once let go
    assert place_error(world, name) < 0.01
    return [step for step, _ in trace]


@pytest.mark.parametrize("name", ["green_leg", "pink_bar", "yellow_bar", "blue_leg", "orange_top"])
def test_each_reachable_part_is_placed_within_a_centimetre(world, name):
    """Each part in a world of its own, so each case passes alone and in any order."""
    assert place(world, name) == [1, 2, 3, 4, 5, 6, 7, 8]  # from the starting posture: straight above the part


def test_after_a_placement_the_arm_goes_back_to_neutral_to_look_first(world):
    assert place(world, "green_leg")[0] == 1
    assert place(world, "pink_bar") == [0, 1, 2, 3, 4, 5, 6, 7, 8]


def test_purple_top_is_placed_after_the_human_hands_it_over(world):
    human = SimulatedHuman(world)
    behavior = PickAndPlace(world, "purple_top", monitor=FakeGroundTruthMonitor(world, "purple_top"))
    issues = behavior.issues  # what its monitor saw
    behavior.start()
    tool_before = world.tool_position()
    for _ in range(20):  # paused: running, no progress, the arm does not move
        assert behavior.step() is Status.RUNNING
    assert [i.issue for i in issues] == ["unreachable"]
    assert behavior.paused and behavior.step_index == 0
    assert np.linalg.norm(world.tool_position() - tool_before) < 0.01
    human.hand_over("purple_top")
    behavior.resolve("robot_finish")
    status, trace = run(behavior)
    assert status is Status.SUCCESS, behavior.failure
    assert [step for step, _ in trace][-5:] == [3, 5, 6, 7, 8]
    world.advance_to(world.now + 1.0)
    assert place_error(world, "purple_top") < 0.01


def test_a_motion_to_an_unreachable_point_fails_at_once(world):
    motion = CartesianMotion(world, (1.3, -0.2, 0.70), 0.0, 0.15, "test")
    assert not motion.feasible() and "reach" in motion.failure
    behavior = PickAndPlace(world, "purple_top")  # no monitor: the robot just tries
    behavior.start()
    t0 = world.now
    status, _ = run(behavior)
    assert status is Status.FAILURE and "reach" in behavior.failure
    assert world.now - t0 <= 0.1


def test_a_blocked_motion_fails_at_its_deadline_instead_of_hanging(world):
    goal = (0.55, -0.30, 0.55)  # reachable by IK, but inside the table
    motion = CartesianMotion(world, goal, 0.0, 0.15, "into the table")
    assert motion.feasible()
    cycles = 0
    progress = Progress.MOVING
    while progress is Progress.MOVING and cycles < 400:
        progress = motion.advance(0.05)
        world.step(12)
        cycles += 1
    assert progress is Progress.FAILED and "did not arrive" in motion.failure
    assert world.now < motion.duration + 2.5


def test_a_part_moved_away_before_the_grasp_is_a_failure_not_a_success(world):
    human = SimulatedHuman(world)

    def slide_at_step_two(behavior):
        if behavior.step_index == 2 and not human.log:
            human.move_part("green_leg", (0.50, -0.40))

    behavior = PickAndPlace(world, "green_leg")
    behavior.start()
    status, _ = run(behavior, every_cycle=slide_at_step_two)
    assert status is Status.FAILURE, "the part never reached its target"
    assert place_error(world, "green_leg") > 0.05


def test_a_drop_in_flight_pauses_at_neutral_and_robot_finish_picks_it_again(world):
    human = SimulatedHuman(world)
    monitor = FakeGroundTruthMonitor(world, "pink_bar")
    behavior = PickAndPlace(world, "pink_bar", monitor=monitor)
    issues = behavior.issues  # what its monitor saw

    def take_at_step_five(b):
        if b.step_index == 5 and not human.log:
            human.take_from_gripper("pink_bar")

    behavior.start()
    run(behavior, limit_s=12, every_cycle=take_at_step_five, until=lambda b: b.paused)
    assert [i.issue for i in issues] == ["dropped"] and issues[0].step == 5
    assert behavior.paused and not behavior.gripper_closed
    for _ in range(60):  # three seconds paused: no progress, the arm backs off to neutral
        assert behavior.step() is Status.RUNNING
        assert behavior.step_index == 5
    assert np.linalg.norm(world.tool_position() - NEUTRAL_TOOL_POSITION) < 0.03
    assert np.linalg.norm(world.part_pose("pink_bar")[0] - world.tool_position()) > 0.2
    human.put_back("pink_bar")
    behavior.resolve("robot_finish")
    status, trace = run(behavior)
    assert status is Status.SUCCESS, behavior.failure
    assert [s for s, _ in trace][-8:] == [1, 2, 3, 4, 5, 6, 7, 8]
    assert place_error(world, "pink_bar") < 0.01


def test_reset_lets_go_returns_to_neutral_and_forgets_progress(world):
    behavior = PickAndPlace(world, "green_leg")
    behavior.start()
    while behavior.step_index < 4:
        assert behavior.step() is Status.RUNNING
    assert behavior.holding and behavior.gripper_closed
    behavior.reset()
    assert behavior.status is Status.IDLE and behavior.step_index == 0 and not behavior.holding
    world.advance_to(world.now + 3.0)
    assert np.linalg.norm(world.tool_position() - NEUTRAL_TOOL_POSITION) < 0.03
    assert world.part_pose("green_leg")[0][2] < 0.66  # it fell back onto the table
    behavior.start()  # and can be chosen again later
    status, _ = run(behavior)
    assert status is Status.SUCCESS, behavior.failure


def test_after_a_retry_the_robot_waits_for_the_part_to_lie_still_before_it_picks(world):
    """Campaign finding: on robot_retry the human puts the part back, and the next attempt began at once,
    located the part in the human's hand and closed on nothing (a second 'missed' nobody drew).  Deleting
    the wait in PickAndPlace.start() makes the pick go where the part was, and this test fails."""
    human = SimulatedHuman(world)
    behavior = PickAndPlace(world, "green_leg")
    behavior.start()
    behavior.run_to_step(4)
    human.take_from_gripper("green_leg", xyz=(0.52, -0.66))   # as if dropped
    behavior.reset()
    world.advance_to(world.now + 3.0)                           # the dialogue: the arm waits at neutral
    assert np.linalg.norm(world.tool_position() - NEUTRAL_TOOL_POSITION) < 0.03
    human.put_back("green_leg")                                 # still on its way when the robot tries again
    behavior.start()
    status, trace = run(behavior)
    assert status is Status.SUCCESS, behavior.failure
    assert [s for s, _ in trace][-8:] == [1, 2, 3, 4, 5, 6, 7, 8]
    assert not human.busy("green_leg") and place_error(world, "green_leg") < 0.01


def test_positioning_slows_steps_five_and_six_only(world):
    normal = PickAndPlace(world, "blue_leg")
    normal.start()
    t0 = world.now
    status, trace = run(normal)
    assert status is Status.SUCCESS
    fast = step_durations(trace, world.now - t0)

    yellow = PickAndPlace(world, "yellow_bar", monitor=FakeGroundTruthMonitor(world, "yellow_bar", ["positioning"], ["yellow_bar"]))
    issues = yellow.issues  # what its monitor saw
    yellow.start()
    t0 = world.now
    status, trace = run(yellow)
    assert status is Status.SUCCESS, yellow.failure
    assert [i.issue for i in issues] == ["positioning"] and not issues[0].pauses
    slow = step_durations(trace, world.now - t0)
    # blue and yellow travel similar distances on steps 6 and 8 (0.1 m down, 0.1 m up)
    assert slow[6] > 2.5 * fast[6]
    assert slow[8] == pytest.approx(fast[8], rel=0.2)
    assert place_error(world, "yellow_bar") < 0.01


def test_potential_is_finite_and_grows_as_the_gripper_nears_the_part(world):
    far = PickAndPlace(world, "yellow_bar").potential()
    near = PickAndPlace(world, "green_leg").potential()
    assert 0 < far < near <= 1
    unseen = PickAndPlace(world, "green_leg", locate=lambda name: None)
    assert unseen.potential() == 0.0
    at_tool = PickAndPlace(world, "green_leg", locate=lambda name: world.tool_position())
    assert at_tool.potential() == pytest.approx(1.0)
    assert all(math.isfinite(PickAndPlace(world, n).potential()) for n in world.parts)


def test_closing_fingers_absorb_a_perception_error_across_the_part(world):
    """Blob centroids are 1-2 cm off; an error across the part is taken up by the squeeze."""
    behavior = PickAndPlace(world, "green_leg", locate=lambda name: world.part_pose(name)[0] + (0.0, 0.013, 0.01))
    behavior.start()
    status, _ = run(behavior)
    assert status is Status.SUCCESS, behavior.failure
    assert place_error(world, "green_leg") < 0.01


def test_purple_top_from_a_reachable_start_turns_a_quarter_on_the_way(tmp_path):
    import yaml

    from sim.scene import DEFAULT_SCENE

    data = yaml.safe_load(DEFAULT_SCENE.read_text())
    data["parts"] = {"purple_top": {**data["parts"]["purple_top"], "start": {"x": 0.55, "y": -0.45, "yaw_deg": 0}}}
    path = tmp_path / "purple_near.yaml"
    path.write_text(yaml.safe_dump(data))
    with World.load(path) as world:
        behavior = PickAndPlace(world, "purple_top")
        behavior.start()
        status, _ = run(behavior)
        assert status is Status.SUCCESS, behavior.failure
        assert place_error(world, "purple_top") < 0.01
        assert abs(math.remainder(world.part_yaw("purple_top") - math.pi / 2, math.pi)) < 0.05
