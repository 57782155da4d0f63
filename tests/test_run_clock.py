"""One owner of time: the tree's clock moves the robot's physics, whatever the cycle."""

import dataclasses
import time

import pytest

from transport.bus import InProcessBus
from transport.lockstep import CLOCK_TOPIC, ClockFollower, ClockOwner
from hrc.commands.run import resolve_scenario
from hrc.parts import RobotPart, TreePart
from hrc.topics import ROBOT

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("cycle_s", [0.02, 0.05, 0.1])
def test_bus_time_and_world_time_agree_after_every_cycle(cycle_s):
    scenario = dataclasses.replace(resolve_scenario("paper"), cycle_s=cycle_s)
    clock = ClockOwner()
    bus = InProcessBus(clock)
    tree = TreePart(scenario, bus, clock, followers=(ROBOT,))
    robot = RobotPart(scenario, bus)
    try:
        for _ in range(50):
            tree.tree.tick()
            clock.wait_for_followers(5.0)
            assert robot.world.now == pytest.approx(clock.now, abs=1e-9)
        assert clock.now == pytest.approx(50 * cycle_s)
        assert robot.world.steps == 50 * robot.world.steps_per_cycle and robot.world.dt <= 1 / 240 + 1e-12
        assert bus.on(CLOCK_TOPIC)[-1].payload["t"] == pytest.approx(robot.world.now, abs=1e-9)
        assert tree.tree.running, "the first leaf was started and stepped through the robot's topics"
        assert bus.on("green_leg/command") and bus.on("green_leg/step")
    finally:
        robot.close()


def test_the_tree_waits_for_every_follower_before_the_next_cycle():
    clock = ClockOwner()
    bus = InProcessBus(clock)
    clock.attach(bus, ["robot"])
    seen = []
    ClockFollower(bus, "robot", on_time=[lambda message: seen.append(message["t"])])
    clock.advance(0.05)
    clock.wait_for_followers(1.0)
    assert seen == [0.05] and clock.behind() == []
    clock.follow("dialogue")  # nobody answers as the dialogue
    clock.advance(0.05)
    with pytest.raises(Exception, match="dialogue"):
        clock.wait_for_followers(1.0)


def test_realtime_keeps_simulated_time_behind_the_wall_clock():
    clock = ClockOwner(realtime=True)
    wall0 = time.perf_counter()
    for _ in range(6):
        clock.advance(0.05)
    assert time.perf_counter() - wall0 >= 0.3 - 0.01
