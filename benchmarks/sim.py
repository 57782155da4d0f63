"""The simulator's speed: physics steps per second, scene load, IK, and whole pick-and-places.

Peers measured in the same run: physics steps/s of the EKET scene are
compared with PyBullet's own KUKA iiwa arm on a plane, every joint held by
position control the same way (a common reference robot), and each
pick-and-place's simulated seconds with its wall seconds (the real-time
factor).  Figures are medians of repeats; this machine varies by +-40 %.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np
from sim.bullet import pb
import pybullet_data

from architecture.behavior import Status
from sim.pick_and_place import PickAndPlace
from sim.world import DT, RIGHT_ARM_JOINTS, World

STEPS = 1200
REPEATS = 3
PARTS = ("green_leg", "pink_bar", "yellow_bar", "blue_leg", "orange_top")


def steps_per_second(step, n: int = STEPS) -> float:
    rates = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        step(n)
        rates.append(n / (time.perf_counter() - t))
    return statistics.median(rates)


def reference_arm_rate() -> float:
    """The peer: pybullet_data's KUKA iiwa on a plane, its joints held like the PR2's."""
    client = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        pb.setGravity(0, 0, -9.81, physicsClientId=client)
        pb.setTimeStep(DT, physicsClientId=client)
        pb.loadURDF("plane.urdf", physicsClientId=client)
        arm = pb.loadURDF("kuka_iiwa/model.urdf", useFixedBase=True, physicsClientId=client)
        for j in range(pb.getNumJoints(arm, physicsClientId=client)):
            pb.setJointMotorControl2(arm, j, pb.POSITION_CONTROL, targetPosition=0.3, force=100, physicsClientId=client)

        def step(n):
            for _ in range(n):
                pb.stepSimulation(physicsClientId=client)
        return steps_per_second(step)
    finally:
        pb.disconnect(client)


def load_seconds() -> float:
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        World.load().close()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def ik_ms(world: World) -> float:
    kinematics = world.kinematics
    seed = [world.joint_position(n) for n in RIGHT_ARM_JOINTS]
    rng = np.random.default_rng(0)
    times = []
    for _ in range(50):
        point = (rng.uniform(0.45, 0.65), rng.uniform(-0.5, 0.1), rng.uniform(0.64, 0.75))
        t = time.perf_counter()
        kinematics.solve(point, 0.0, seed=seed)
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1000


def pick_and_place_runs(world: World) -> list[dict]:
    runs = []
    for name in PARTS:
        behavior = PickAndPlace(world, name)
        behavior.start()
        t0, steps0, wall0 = world.now, world.steps, time.perf_counter()
        status = Status.RUNNING
        while status is Status.RUNNING and world.now - t0 < 60:
            status = behavior.step()
        wall = time.perf_counter() - wall0
        error = float(np.linalg.norm(world.part_pose(name)[0] - np.array(world.scene.place_xyz(name))))
        runs.append({"part": name, "status": status.value, "sim_s": round(world.now - t0, 3),
                     "wall_s": round(wall, 3), "physics_steps": world.steps - steps0,
                     "realtime_factor": round((world.now - t0) / wall, 2), "place_error_mm": round(error * 1000, 2)})
    return runs


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(prog="python -m benchmarks sim", description=__doc__.splitlines()[0]).parse_args(argv or [])
    peer = reference_arm_rate()
    world = World.load()
    try:
        scene = steps_per_second(world.step)
        loaded = load_seconds()
        ik = ik_ms(world)
        runs = pick_and_place_runs(world)
    finally:
        world.close()
    sim_s = [r["sim_s"] for r in runs]
    wall_s = [r["wall_s"] for r in runs]
    print(f"physics steps/s, EKET scene (PR2 + table + 6 parts): {scene:8.0f}  ({1000 / scene:.2f} ms/step)")
    print(f"physics steps/s, KUKA iiwa on a plane (peer):        {peer:8.0f}  scene/peer = {scene / peer:.3f}")
    print(f"World.load (PR2 prepared + scene):                   {loaded * 1000:8.0f} ms")
    print(f"IK solve (right arm, gripper down), median:          {ik:8.2f} ms")
    print(f"control cycle: {world.steps_per_cycle} physics steps = {world.cycle_s * 1000:.0f} ms simulated")
    for r in runs:
        print(f"  PickAndPlace({r['part']:<10}) {r['status']:<8} sim {r['sim_s']:6.2f} s  wall {r['wall_s']:5.2f} s  "
              f"steps {r['physics_steps']:5d}  x{r['realtime_factor']:5.2f} real time  error {r['place_error_mm']:.1f} mm")
    print(f"PickAndPlace median: sim {statistics.median(sim_s):.2f} s, wall {statistics.median(wall_s):.2f} s")
    print(json.dumps({
        "physics_steps_per_s": round(scene), "peer_kuka_steps_per_s": round(peer),
        "scene_over_peer": round(scene / peer, 4), "load_ms": round(loaded * 1000, 1), "ik_ms": round(ik, 3),
        "pick_and_place_sim_s_median": statistics.median(sim_s), "pick_and_place_wall_s_median": statistics.median(wall_s),
        "runs": runs,
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
