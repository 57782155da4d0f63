"""The recorder on its own (real Rerun, no simulator), an ordinary subscriber of a real bus, and
every bad input around recordings: one line, exit code 2, nothing half-written."""

from __future__ import annotations

import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from transport.bus import InProcessBus
from hrc.cli import main
from hrc.recording.recorder import RunRecorder
from hrc.recording.sampler import encoded
from hrc.topics import LEVELS_TOPIC, MAY_PUBLISH, RECORD_TOPIC, camera_topic

RERUN = str(Path(sys.executable).parent / "rerun")


#: a fault, two dialogue turns and its resolution, each at its simulated time, by the role that publishes it
MESSAGES = [
    (1.0, "tree", "pink_leaf/state", {"node": "pink_leaf", "object": "pink_bar", "event": "started", "cycle": 20}),
    (2.5, "tree", "dialogue", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped", "step": 5, "pauses": True}),
    (3.0, "dialogue", "dialogue/turn", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped", "step": 5,
                                        "robot": "Should I do it?", "heard": "no", "confidence": 0.91, "end_of_speech_to_decision_ms": 280.0}),
    (5.0, "dialogue", "dialogue/turn", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped", "step": 5,
                                        "robot": "Will you do it?", "heard": "yes", "confidence": 0.95, "end_of_speech_to_decision_ms": 290.0}),
    (6.0, "dialogue", "pink_leaf/resolution", {"node": "pink_leaf", "resolution": "human_finish", "issue": "dropped", "turns": 2}),
]


@pytest.fixture(scope="module")
def small_recording(tmp_path_factory) -> Path:
    """The recorder subscribed to a real bus: it asks for the recording's topics, then logs what arrives."""
    folder = tmp_path_factory.mktemp("small")
    bus = InProcessBus(may_publish=MAY_PUBLISH)
    recorder = RunRecorder(folder / "run.rrd")
    recorder.subscribe(bus.view("tree"), camera_hz=2.0, state_hz=5.0)
    asked = bus.on(RECORD_TOPIC)
    assert [(m.role, m.payload) for m in asked] == [("tree", {"camera_hz": 2.0, "state_hz": 5.0})]
    for sim_t, role, topic, payload in MESSAGES:
        bus.clock.advance_to(sim_t)
        bus.view(role).publish(topic, payload)
        if topic == "dialogue":
            bus.view("tree").publish(LEVELS_TOPIC, {"nodes": [["root", "THEN", 0, 1.0, 0.5, "paused"],
                                                             ["pink_leaf", "leaf", 1, 1.0, 0.5, "paused"]]})
            header = {"camera": "head_camera", "frame_t": sim_t, "width": 32, "height": 24, "focal_px": 30.0,
                      "pose": np.eye(4).ravel().tolist(), "blobs": {"pink_bar": [2.0, 3.0, 5.0, 4.0]}}
            bus.view("robot").publish_media(camera_topic("head_camera"), header, encoded(np.full((24, 32, 3), 90, np.uint8), ".jpg"))
        bus.spin()
    assert all(m.data is None for m in bus.messages) and len(bus.messages) == len(MESSAGES) + 2  # no frame in the record
    assert recorder.close()["turns"] == 2
    return folder


def test_the_recorder_logs_each_message_once_on_its_simulated_time(small_recording):
    printed = subprocess.run([RERUN, "rrd", "print", str(small_recording / "run.rrd")], capture_output=True, text=True,
                             timeout=120).stdout
    rows = {entity: int(n) for n, entity in
            re.findall(r"with (\d+) rows \([^)]*\) - (\S+) - ", printed)}
    assert rows["/events/faults"] == 1 and rows["/dialogue/turns"] == 2 and rows["/events/resolutions"] == 1
    assert rows["/events/nodes"] == 1 and rows["/tree/state"] == 1 and rows["/world/head_camera/image"] == 1
    assert rows["/world/head_camera/image/blobs"] == 1


def test_view_without_a_recording_is_one_line(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no recording (run.rrd)" in err


@pytest.mark.parametrize("damage", ["garbage", "eight bytes", "truncated", "empty"])
def test_view_of_a_corrupt_recording_is_one_line(small_recording, tmp_path, capsys, damage):
    """'eight bytes': 'rerun rrd verify' skips a file without the .rrd header and says all is well (seen: served)."""
    good = (small_recording / "run.rrd").read_bytes()
    bad = {"garbage": b"not a recording at all", "eight bytes": bytes.fromhex("264735d9147db402"),
           "truncated": good[: len(good) // 2], "empty": b""}[damage]
    (tmp_path / "run.rrd").write_bytes(bad)
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run.rrd" in err and ("not a readable Rerun recording" in err or "empty" in err)


def test_a_viewer_port_in_use_is_one_line(small_recording, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["view", str(small_recording), "--web-port", str(port)]) == 2
        assert main(["run", "--view", "--grpc-port", str(port), "--out", str(small_recording / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(f"{port}: port in use" in line for line in err)
    assert not (small_recording / "never").exists()


def test_rerun_missing_is_one_line_and_leaves_no_report(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "rerun", None)  # what 'import rerun' meets when rerun-sdk is not installed
    assert main(["run", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "rerun-sdk" in err and "--no-record" in err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("argv", [["--camera-hz", "0"], ["--camera-hz", "-1"], ["--camera-hz", "1000"], ["--view", "--no-record"]])
def test_bad_recording_options_are_one_line(tmp_path, capsys, argv):
    assert main(["run", *argv, "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err.strip().count("\n") == 0
    assert not (tmp_path / "r").exists()
