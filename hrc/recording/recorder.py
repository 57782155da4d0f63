"""One run as Rerun entities, on simulated time and on wall time: an ordinary bus subscriber.

The recorder knows Rerun and the run's topics (:mod:`hrc.topics`), nothing
of PyBullet or of the objects that publish: it subscribes to every topic
whose listeners include the recorder, and on ``run/record`` asks the robot
and the tree for what only their processes see (poses, the tree's levels,
camera frames on the media channel).  So it is the same code in one
process and over Zenoh, and everything sits on one timebase, the bus's
simulated time.  Entities:

- ``world/parts`` (boxes of the parts' sizes and colours), ``world/targets``, ``world/table``;
- ``world/gripper`` and ``world/robot/{frames,links}``: the tool, every link's frame and the kinematic chain;
- ``world/<camera>`` (pinhole), ``world/<camera>/image`` and ``.../image/blobs`` (detections as 2D boxes);
- ``tree/activation|potential|state`` time series and ``tree/status``, a text panel of the tree;
- ``events/faults``, ``events/resolutions``, ``events/nodes``: text logs;
- ``dialogue/turns`` (prompt, what was heard, confidence, latency), ``dialogue/confidence``, ``dialogue/end_of_speech_to_decision_ms``.
"""

from __future__ import annotations

import time
import uuid
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from architecture.messages import DIALOGUE_TOPIC

from ..topics import (CAMERA_TOPIC, LEVELS_TOPIC, POSES_TOPIC, RECORD_TOPIC, RECORDER, SCENE_TOPIC, TOPICS, TURN_TOPIC)
from . import rerun_module

SIM_TIMELINE = "sim_time"
WALL_TIMELINE = "wall_time"
#: numbers of the leaf states in the ``tree/state`` time series
STATE_CODES = {"waiting": 0, "running": 1, "paused": 2, "done": 3, "given up": -1}
#: length of the x/y/z arrows drawn at each robot link (m)
LINK_AXIS_M = 0.04
#: the PR2 gripper's rough extent (m), drawn as a box at the tool frame
GRIPPER_SIZE = (0.06, 0.09, 0.03)


@dataclass(frozen=True)
class NodeStatus:
    """One tree node at one moment, as ``tree/levels`` gives it."""

    name: str
    kind: str
    depth: int
    level: float
    potential: float
    state: str


@dataclass(frozen=True)
class BoxPose:
    """A box in the world: centre, quaternion (x, y, z, w), full size, colour (0..1 RGB)."""

    centre: tuple
    quaternion: tuple
    size: tuple
    rgb: tuple
    label: str = ""


class RunRecorder:
    """Writes one run to ``path`` and, with ``live_url``, streams it to a viewer as it happens."""

    def __init__(self, path: str | Path, live_url: str | None = None, blueprint=None, name: str = "hrc run") -> None:
        self.rr = rr = rerun_module()
        self.path = Path(path)
        self.stream = rr.RecordingStream("hrc-recovery", recording_id=str(uuid.uuid4()))
        sinks = [rr.FileSink(str(self.path))] + ([rr.GrpcSink(live_url)] if live_url else [])
        self.stream.set_sinks(*sinks, default_blueprint=blueprint)
        self.stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.stream.log("run", rr.TextDocument(f"# {name}"), static=True)
        self.counts: Counter = Counter()
        self.scene: dict | None = None
        self._pinholes: set[str] = set()
        self._series_named = False
        self._frame_colours_logged: set[str] = set()
        self._closed = False

    def subscribe(self, bus, camera_hz: float, state_hz: float) -> None:
        """Listen to the run's topics and ask for poses, levels and frames at these rates."""
        for topic in TOPICS:
            if RECORDER in topic.listeners and not topic.media:
                bus.subscribe(topic.key, self.on_message)
        bus.subscribe_media(CAMERA_TOPIC, self.on_camera)
        bus.publish(RECORD_TOPIC, {"camera_hz": camera_hz, "state_hz": state_hz})

    # -- time ---------------------------------------------------------------
    def at(self, sim_t: float) -> None:
        self.stream.set_time(SIM_TIMELINE, duration=float(sim_t))
        self.stream.set_time(WALL_TIMELINE, timestamp=time.time())

    # -- the bus's messages ---------------------------------------------------
    def on_message(self, message) -> None:
        self.at(message.sim_t)
        self.log_message(message.topic, message.payload)

    def log_message(self, topic: str, p: dict) -> None:
        rr = self.rr
        if topic == POSES_TOPIC:
            self.log_poses(p)
        elif topic == LEVELS_TOPIC:
            self.log_tree([NodeStatus(*node) for node in p["nodes"]])
        elif topic == SCENE_TOPIC:
            self.log_scene(p)
        elif topic == TURN_TOPIC and p.get("to"):  # between robots: text on the bus, the teammate's reply
            self.counts["turns"] += 1
            text = f"[{p.get('object')} {p.get('issue')}] robot {p.get('from')} to robot {p.get('to')}: {p.get('robot')}"
            if p.get("heard") is not None:
                text += f"  |  robot {p.get('to')} replied: {p['heard']} ({p.get('decoded', '')})"
            self.stream.log("dialogue/turns", rr.TextLog(text, level=rr.TextLogLevel.INFO))
        elif topic.startswith("claims/"):
            self.counts["claims"] += 1
            what = {"granted": f"granted to robot {p.get('robot')} (bid {p.get('bid')})",
                    "released": f"released by robot {p.get('robot')} ({p.get('why')})",
                    "refused": f"refused to robot {p.get('robot')}: robot {p.get('holder')} holds it"}.get(topic[7:], topic)
            self.stream.log("events/claims", rr.TextLog(f"{p.get('node')}: {what}", level=rr.TextLogLevel.INFO))
        elif topic == TURN_TOPIC:
            self.counts["turns"] += 1
            text = f"[{p.get('object')} {p.get('issue')}] robot: {p.get('robot')}"
            if p.get("heard") is not None:
                delay = p.get("end_of_speech_to_decision_ms")
                text += f"  |  heard: {p['heard']} (confidence {p['confidence']:.2f}"
                text += ")" if delay is None else f", decided {delay:.0f} ms after the end of speech)"
                self.stream.log("dialogue/confidence", rr.Scalars(float(p["confidence"])))
                if delay is not None:
                    self.stream.log("dialogue/end_of_speech_to_decision_ms", rr.Scalars(float(delay)))
            self.stream.log("dialogue/turns", rr.TextLog(text, level=rr.TextLogLevel.INFO))
        elif topic == DIALOGUE_TOPIC:
            if p.get("asked_again"):
                return  # the same fault, asked of a dialogue that came back
            self.counts["faults"] += 1
            minor = "" if p.get("pauses", True) else " (minor, no pause)"
            self.stream.log("events/faults", rr.TextLog(f"{p.get('node')}: fault '{p.get('issue')}' on {p.get('object')} "
                                                       f"at step {p.get('step')}{minor}", level=rr.TextLogLevel.WARN))
        elif topic.endswith("/resolution"):
            self.counts["resolutions"] += 1
            self.stream.log("events/resolutions", rr.TextLog(f"{p.get('node')}: resolved {p.get('resolution')} "
                                                            f"({p.get('issue')}, {p.get('turns', 0)} turns)",
                                                            level=rr.TextLogLevel.INFO))
        elif topic.endswith("/state"):
            extra = "".join(f" {key}={p[key]}" for key in ("robot", "issue", "resolution", "by") if p.get(key))
            self.stream.log("events/nodes", rr.TextLog(f"{p.get('node')}: {p.get('event')}{extra}", level=rr.TextLogLevel.DEBUG))

    def on_camera(self, message) -> None:
        """A camera frame from the media channel: the JPEG as it came, its pinhole, pose and blobs."""
        self.at(message.sim_t)
        p = message.payload
        self.log_camera(p["camera"], message.data, p["blobs"], p["focal_px"], p["width"], p["height"],
                        np.asarray(p["pose"], float).reshape(4, 4))
        if p.get("rendered_for_recording"):
            self.counts[f"{p['camera']}_rendered"] += 1

    # -- what the robot and the tree publish for the recording ---------------------
    def log_tree(self, nodes: list[NodeStatus]) -> None:
        """Each node's level and potential (and each leaf's state) as one series, and the tree as a table."""
        rr = self.rr
        if not self._series_named:
            self._series_named = True
            leaves = [n.name for n in nodes if n.kind == "leaf"]
            for kind, names in (("activation", [n.name for n in nodes]), ("potential", [n.name for n in nodes]),
                                ("state", leaves)):
                self.stream.log(f"tree/{kind}", rr.SeriesLines(names=names), static=True)
        self.stream.log("tree/activation", rr.Scalars([n.level for n in nodes]))
        self.stream.log("tree/potential", rr.Scalars([n.potential for n in nodes]))
        self.stream.log("tree/state", rr.Scalars([STATE_CODES[n.state] for n in nodes if n.kind == "leaf"]))
        rows = ["| node | kind | level | potential | state |", "|---|---|---:|---:|---|"]
        rows += [f"| {'&nbsp;&nbsp;' * n.depth}{n.name} | {n.kind} | {n.level:.2f} | {n.potential:.2f} | {n.state} |" for n in nodes]
        self.stream.log("tree/status", rr.TextDocument("\n".join(rows), media_type=rr.MediaType.MARKDOWN))

    def log_camera(self, camera: str, jpeg: bytes, blobs: dict, focal_px: float, width: int, height: int,
                   pose_in_world: np.ndarray) -> None:
        """One camera frame: the camera's pose and pinhole, the JPEG image, each blob's box."""
        rr = self.rr
        entity = f"world/{camera}"
        self.stream.log(entity, rr.Transform3D(translation=pose_in_world[:3, 3], mat3x3=pose_in_world[:3, :3]))
        if entity not in self._pinholes:
            self._pinholes.add(entity)
            self.stream.log(entity, rr.Pinhole(focal_length=focal_px, width=width, height=height,
                                               camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=0.15), static=True)
        self.stream.log(f"{entity}/image", rr.EncodedImage(contents=jpeg, media_type="image/jpeg"))
        names = sorted(blobs)
        colours = self._part_colours()
        self.stream.log(f"{entity}/image/blobs", rr.Boxes2D(
            array=[blobs[n] for n in names] or np.zeros((0, 4)), array_format=rr.Box2DFormat.XYWH,
            labels=names, colors=[_rgb8(colours.get(n, (1, 1, 1))) for n in names], show_labels=False))
        self.counts[f"{camera}_images"] += 1
        self.counts[f"{camera}_bytes"] += len(jpeg)

    def log_scene(self, scene: dict) -> None:
        """The parts' sizes and colours, their targets and the table: once, as the robot describes them."""
        self.scene = scene
        parts = scene["parts"]
        targets = {name: BoxPose(tuple(part["target"][:3]), tuple(part["target"][3:]), tuple(part["size"]), tuple(part["rgb"]))
                   for name, part in parts.items()}
        self.log_boxes("world/targets", targets, static=True, solid=False)
        table = scene["table"]
        self.log_boxes("world/table", {"table": BoxPose(tuple(table["centre"]), (0, 0, 0, 1), tuple(table["size"]),
                                                        (0.75, 0.62, 0.45))}, static=True)

    def log_poses(self, p: dict) -> None:
        """The parts, and each robot's link frames, chain of links and gripper."""
        parts = (self.scene or {}).get("parts", {})
        self.log_boxes("world/parts", {
            name: BoxPose(tuple(pose[:3]), tuple(pose[3:]), tuple(parts.get(name, {}).get("size", (0.05,) * 3)),
                          tuple(parts.get(name, {}).get("rgb", (1, 1, 1))))
            for name, pose in p["parts"].items()})
        for robot, r in p["robots"].items():
            links = np.asarray(r["links"], float).reshape(-1, 7)
            held = r.get("held")
            gripper = BoxPose(tuple(r["gripper"][:3]), tuple(r["gripper"][3:]), GRIPPER_SIZE, (0.55, 0.55, 0.6),
                              f"gripper holding {held}" if held else "gripper")
            self.log_robot(links[:, :3], rotation_matrices(links[:, 3:]), r["parents"], gripper, robot)

    def log_boxes(self, entity: str, boxes: dict[str, BoxPose], static: bool = False, solid: bool = True) -> None:
        """Several boxes as one entity (one log call: the recorder's cost is per call)."""
        rr = self.rr
        values = list(boxes.values())
        self.stream.log(entity, rr.Boxes3D(
            centers=[b.centre for b in values], half_sizes=[[s / 2 for s in b.size] for b in values],
            quaternions=[rr.Quaternion(xyzw=b.quaternion) for b in values],
            colors=[_rgb8(b.rgb, 255 if solid else 150) for b in values], labels=[b.label or n for n, b in boxes.items()],
            show_labels=solid,
            fill_mode=rr.components.FillMode.Solid if solid else rr.components.FillMode.MajorWireframe), static=static)

    def _part_colours(self) -> dict[str, tuple]:
        return {name: tuple(part["rgb"]) for name, part in (self.scene or {}).get("parts", {}).items()}

    def log_robot(self, positions: np.ndarray, rotations: np.ndarray, parents: list[int], gripper: BoxPose,
                  robot: str = "robot") -> None:
        """Every link's frame (short x/y/z arrows), the chain of links as lines, and the gripper, of one
        robot (a team's second robot under ``world/robot_<name>``)."""
        rr = self.rr
        gripper_entity = "world/gripper" if robot == "robot" else f"world/{robot}/gripper"
        if robot not in self._frame_colours_logged:
            self._frame_colours_logged.add(robot)
            colours = np.tile([[230, 40, 40], [40, 200, 40], [40, 80, 230]], (len(positions), 1))
            self.stream.log(f"world/{robot}/frames", rr.Arrows3D.from_fields(colors=colours), static=True)
            self.stream.log(f"world/{robot}/links", rr.LineStrips3D.from_fields(colors=[[120, 120, 130]], radii=0.006), static=True)
        origins = np.repeat(positions, 3, axis=0)
        vectors = np.swapaxes(rotations, 1, 2).reshape(-1, 3) * LINK_AXIS_M  # columns of each rotation: x, y, z
        self.stream.log(f"world/{robot}/frames", rr.Arrows3D(origins=origins, vectors=vectors))
        self.stream.log(f"world/{robot}/links", rr.LineStrips3D(
            [[positions[parent], positions[child]] for child, parent in enumerate(parents) if parent >= 0]))
        self.log_boxes(gripper_entity, {"gripper": gripper})

    # -- end ------------------------------------------------------------------
    def close(self) -> dict:
        """Flush everything to the file (and the live viewer); returns what was recorded."""
        if not self._closed:
            self._closed = True
            self.stream.flush()
            self.stream.disconnect()
        return {"file": self.path.name, "images": self._per_camera("_images"),
                "rendered_for_recording": self._per_camera("_rendered"), "media_bytes": self._per_camera("_bytes"),
                "faults": self.counts["faults"], "turns": self.counts["turns"], "resolutions": self.counts["resolutions"],
                "mb": round(self.path.stat().st_size / 1e6, 2) if self.path.exists() else 0.0}

    def _per_camera(self, suffix: str) -> dict[str, int]:
        return {k[:-len(suffix)]: v for k, v in sorted(self.counts.items()) if k.endswith(suffix)}


def _rgb8(rgb: tuple, alpha: int = 255) -> list[int]:
    return [int(round(255 * min(max(c, 0.0), 1.0))) for c in rgb[:3]] + [alpha]


def rotation_matrices(quaternions: np.ndarray) -> np.ndarray:
    """N x 3 x 3 rotations from N quaternions (x, y, z, w), all at once."""
    x, y, z, w = np.asarray(quaternions, float).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)
