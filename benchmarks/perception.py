"""Camera perception: detection and render speed, drop-detection latency, precision and recall.

Figures (medians of repeats; this machine varies by +-40 %):

- blob_ms_320, blob_ms_640: six-colour detection of one head frame with
  the trained histogram model; the hand-set HSV bands (cv2.inRange per
  colour) are the peer timed on the same frames, same run.
- render_ms_320, render_ms_640: one head-camera frame with depth and
  segmentation (ER_TINY_RENDERER); render_ms_forearm: the 160x120
  forearm frame the monitor renders each control cycle it watches.
- detect_latency_sim_ms: simulated ms from the grasp letting go of a part
  being carried (step 5) to the dropped issue; the release falls at
  different points of the 50 ms control cycle.  take_latency_sim_ms:
  the same from the moment the simulated human starts taking the part out
  of the gripper (the part squeezes out between the fingers slowly at
  first).  The ``..._after_out`` figures count from the moment the part is
  3 cm out of where the grasp held it.
- precision / recall: blobs against the segmentation ground truth on
  noisy, re-lit rendered frames (parts scattered, head and forearm
  cameras), for the model and for the bands; harsh_*: stronger light
  changes plus sensor noise of sigma 12.
- false_alarms: faults raised over clean pick-and-places of the five
  reachable parts with camera noise (sigma 8) on; should be 0.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

import numpy as np

from architecture.behavior import Status
from perception.augment import sensor_noise, vary_light
from perception.blobs import BandDetector, BlobDetector
from perception.colours import HSV_BANDS
from perception.evaluation import DetectionScore, score_frame
from perception.imageio import read_model
from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA, training_frames
from sim.human import SimulatedHuman
from sim.monitor import FaultMonitor
from sim.pick_and_place import PickAndPlace
from sim.world import DEFAULT_CYCLE_S, physics_steps_per_cycle
from sim.sensing import Sensing
from sim.world import World
from benchmarks._timing import median_ms

GOALS = {"blob_ms_320": 2.0, "detect_latency_sim_ms": 100.0}


def speed(world: World, model, repeats: int) -> dict:
    out = {}
    ours, bands = BlobDetector(model), BandDetector(HSV_BANDS)
    for width, height in ((320, 240), (640, 480)):
        camera = HEAD_CAMERA.at(width, height)
        out[f"render_ms_{width}"] = round(median_ms(lambda: camera.render(world), max(3, repeats // 10)), 2)
        frame = camera.render(world)
        mask = frame.robot_mask
        out[f"blob_ms_{width}"] = round(median_ms(lambda: ours.detect(frame.rgb, mask), repeats), 3)
        out[f"bands_blob_ms_{width}"] = round(median_ms(lambda: bands.detect(frame.rgb, mask), repeats), 3)
    out["render_ms_forearm"] = round(median_ms(lambda: FOREARM_CAMERA.render(world), max(3, repeats // 10)), 2)
    return out


CONDITIONS = {"": (1.0, 0.0), "harsh_": (1.5, 12.0)}  # light-variation strength, extra sensor noise sigma


def accuracy(world: World, model, frames: int, seed: int) -> dict:
    """Precision and recall of the model and of the bands, on re-lit noisy frames and on harsher ones."""
    detectors = {"": BlobDetector(model), "bands_": BandDetector(HSV_BANDS)}
    scores = {(c, d): DetectionScore() for c in CONDITIONS for d in detectors}
    cameras = (HEAD_CAMERA, FOREARM_CAMERA.at(320, 240))
    rng = np.random.default_rng(seed)
    visible = 0
    for frame in training_frames(world, frames, seed=seed + 1, cameras=cameras):
        truth = {name: frame.part_mask(name) & ~frame.robot_mask for name in frame.part_ids}
        visible += sum(int(mask.sum()) >= 30 for mask in truth.values())
        for condition, (strength, sigma) in CONDITIONS.items():
            noisy = vary_light(frame.rgb, rng, strength)
            if sigma:
                noisy = sensor_noise(noisy, rng, sigma)
            for prefix, detector in detectors.items():
                scores[condition, prefix].add(score_frame(detector.detect(noisy, frame.robot_mask), truth))
    out = {}
    for (condition, prefix), score in scores.items():
        out[f"{prefix}{condition}precision"] = round(score.precision, 4)
        out[f"{prefix}{condition}recall"] = round(score.recall, 4)
    out["accuracy_frames"] = frames
    out["accuracy_detections"] = visible
    return out


def _carry(part: str, noise: float, seed: int):
    world = World.load(seed=seed)
    sensing = Sensing(world, noise_sigma=noise, seed=seed)
    monitor = FaultMonitor(world, part, cameras=sensing, needs_human=[])
    pnp = PickAndPlace(world, part, monitor=monitor, locate=sensing.locate)
    pnp.start()
    pnp.run_to_step(5)
    for _ in range(4):
        pnp.step()
    return world, monitor, pnp


OUT_OF_GRASP = 0.03  # m the part has moved from where the grasp held it: it has left the fingers


def drop_latency(part: str, phase_steps: int, how: str, noise: float = 6.0, seed: int = 0) -> tuple[float, float] | None:
    """Simulated ms to the dropped issue from letting go (or the human starting to take it),
    and from the part being OUT_OF_GRASP out of the grasp."""
    world, monitor, pnp = _carry(part, noise, seed)
    human = SimulatedHuman(world)
    events = {}

    def offset() -> float:
        return float(np.linalg.norm(world.part_pose(part)[0] - world.tool_position()))

    def watch() -> None:
        if "release" not in events and world.steps >= start + phase_steps:
            events["release"], events["held_offset"] = world.now, offset()
            if how == "release":
                world.gripper.release()
                world.gripper.open()
            else:
                human.take_from_gripper(part)
        elif "release" in events and "out" not in events and offset() > events["held_offset"] + OUT_OF_GRASP:
            events["out"] = world.now

    start = world.steps
    world.add_step_hook(watch)
    try:
        for _ in range(40):
            if pnp.step() is not Status.RUNNING or pnp.paused:
                break
        dropped = [t for t, issue in monitor.issues if issue.issue == "dropped"]
        if not dropped or "release" not in events:
            return None
        out = events.get("out", dropped[0])
        return (dropped[0] - events["release"]) * 1000.0, (dropped[0] - out) * 1000.0
    finally:
        world.close()


def latency(repeats: int) -> dict:
    steps = physics_steps_per_cycle(DEFAULT_CYCLE_S)
    phases = [round(i * steps / repeats) for i in range(repeats)]
    parts = ("green_leg", "orange_top", "pink_bar")
    release = [drop_latency(parts[i % len(parts)], p, "release", seed=i) for i, p in enumerate(phases)]
    take = [drop_latency(parts[i % len(parts)], p, "take", seed=i) for i, p in enumerate(phases[:max(2, repeats // 2)])]
    seen_release = [x[0] for x in release if x is not None]
    release_out = [x[1] for x in release if x is not None]
    seen_take = [x[0] for x in take if x is not None]
    take_out = [x[1] for x in take if x is not None]

    def mean(values):
        return round(statistics.mean(values), 1) if values else None

    return {
        "detect_latency_sim_ms": mean(seen_release),
        "detect_latency_sim_ms_max": round(max(seen_release), 1) if seen_release else None,
        "detect_latency_after_out_sim_ms": mean(release_out),
        "drops_detected": f"{len(seen_release)}/{len(release)}",
        "take_latency_sim_ms": mean(seen_take),
        "take_latency_after_out_sim_ms": mean(take_out),
        "takes_detected": f"{len(seen_take)}/{len(take)}",
    }


CLEAN_PARTS = ("green_leg", "blue_leg", "pink_bar", "yellow_bar", "orange_top")


def false_alarms(seeds: int, noise: float = 8.0) -> dict:
    """Faults raised over clean pick-and-places of every reachable part, camera noise on (should be none)."""
    alarms, runs, placed = [], 0, 0
    for seed in range(seeds):
        for part in CLEAN_PARTS:
            world = World.load(seed=seed)
            try:
                sensing = Sensing(world, noise_sigma=noise, seed=seed)
                monitor = FaultMonitor(world, part, cameras=sensing, needs_human=[])
                pnp = PickAndPlace(world, part, monitor=monitor, locate=sensing.locate)
                pnp.start()
                for _ in range(400):
                    if pnp.step() is not Status.RUNNING or pnp.paused:
                        break
                alarms += [f"{part}:{issue.issue}@{issue.step}" for _, issue in monitor.issues]
                placed += pnp.status is Status.SUCCESS
                runs += 1
            finally:
                world.close()
    return {"clean_runs": runs, "clean_runs_placed": placed, "false_alarms": len(alarms), "false_alarm_list": alarms}


def measure(quick: bool = False) -> dict:
    model = read_model()
    world = World.load()
    try:
        figures = speed(world, model, repeats=50 if quick else 200)
        figures.update(accuracy(world, model, frames=12 if quick else 40, seed=7))
    finally:
        world.close()
    figures.update(latency(repeats=2 if quick else 4))
    figures.update(false_alarms(seeds=1 if quick else 2))
    figures["blob_bands_over_model_320"] = round(figures["bands_blob_ms_320"] / figures["blob_ms_320"], 3)
    figures["goals_met"] = {name: figures[name] is not None and figures[name] <= goal for name, goal in GOALS.items()}
    return figures


def report(figures: dict) -> str:
    lines = [
        f"six-colour blob detection, 320x240: {figures['blob_ms_320']:7.3f} ms   (bands peer {figures['bands_blob_ms_320']:.3f} ms; goal < 2 ms)",
        f"six-colour blob detection, 640x480: {figures['blob_ms_640']:7.3f} ms   (bands peer {figures['bands_blob_ms_640']:.3f} ms)",
        f"head render with depth, 320x240:    {figures['render_ms_320']:7.2f} ms",
        f"head render with depth, 640x480:    {figures['render_ms_640']:7.2f} ms",
        f"forearm render, 160x120:            {figures['render_ms_forearm']:7.2f} ms",
        f"dropped latency (grasp lets go):    {figures['detect_latency_sim_ms']} ms simulated, max {figures['detect_latency_sim_ms_max']} "
        f"({figures['drops_detected']} detected; goal <= 100 ms)",
        f"  ... after it is {OUT_OF_GRASP * 100:.0f} cm out of the grasp: {figures['detect_latency_after_out_sim_ms']} ms",
        f"dropped latency (human takes it):   {figures['take_latency_sim_ms']} ms simulated from the start of the take "
        f"({figures['takes_detected']} detected)",
        f"  ... after it is {OUT_OF_GRASP * 100:.0f} cm out of the grasp: {figures['take_latency_after_out_sim_ms']} ms",
        f"precision / recall, noisy frames:   {figures['precision']:.4f} / {figures['recall']:.4f}   "
        f"(bands {figures['bands_precision']:.4f} / {figures['bands_recall']:.4f}; {figures['accuracy_detections']} visible parts "
        f"in {figures['accuracy_frames']} frames)",
        f"  harsher light, noise sigma 12:    {figures['harsh_precision']:.4f} / {figures['harsh_recall']:.4f}   "
        f"(bands {figures['bands_harsh_precision']:.4f} / {figures['bands_harsh_recall']:.4f})",
        f"false alarms over clean noisy runs: {figures['false_alarms']} in {figures['clean_runs']} runs "
        f"({figures['clean_runs_placed']} placed)",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print only the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv or [])
    figures = measure(quick=args.quick)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(report(figures))
        print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
