"""The recorder on its own (real Rerun, no simulator) and every bad input around recordings:
one line, exit code 2, nothing half-written."""

from __future__ import annotations

import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from transport.bus import Message
from hrc.cli import main
from hrc.recording.recorder import NodeStatus, RunRecorder

RERUN = str(Path(sys.executable).parent / "rerun")


def messages() -> list[Message]:
    """A fault, two dialogue turns and its resolution, as the bus records them."""
    return [
        Message(1.0, 0.1, "pink_leaf/state", {"node": "pink_leaf", "event": "started"}),
        Message(2.5, 0.2, "dialogue", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped", "step": 5, "pauses": True}),
        Message(3.0, 0.3, "dialogue/turn", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped",
                                            "robot": "Should I do it?", "heard": "no", "confidence": 0.91, "end_of_speech_to_decision_ms": 280.0}),
        Message(5.0, 0.4, "dialogue/turn", {"node": "pink_leaf", "object": "pink_bar", "issue": "dropped",
                                            "robot": "Will you do it?", "heard": "yes", "confidence": 0.95, "end_of_speech_to_decision_ms": 290.0}),
        Message(6.0, 0.5, "pink_leaf/resolution", {"node": "pink_leaf", "resolution": "human_finish", "issue": "dropped", "turns": 2}),
    ]


@pytest.fixture(scope="module")
def small_recording(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("small")
    recorder = RunRecorder(folder / "run.rrd")
    recorder.catch_up(messages()[:2])
    recorder.log_tree(2.6, [NodeStatus("root", "THEN", 0, 1.0, 0.5, "paused"), NodeStatus("pink_leaf", "leaf", 1, 1.0, 0.5, "paused")])
    recorder.catch_up(messages())  # only the three not yet logged
    recorder.log_camera("head_camera", 3.0, np.full((24, 32, 3), 90, np.uint8), {}, 30.0, np.eye(4), {})
    assert recorder.close()["turns"] == 2
    return folder


def test_the_recorder_logs_each_message_once_on_its_simulated_time(small_recording):
    printed = subprocess.run([RERUN, "rrd", "print", str(small_recording / "run.rrd")], capture_output=True, text=True,
                             timeout=120).stdout
    rows = {entity: int(n) for n, entity in
            re.findall(r"with (\d+) rows \([^)]*\) - (\S+) - ", printed)}
    assert rows["/events/faults"] == 1 and rows["/dialogue/turns"] == 2 and rows["/events/resolutions"] == 1
    assert rows["/events/nodes"] == 1 and rows["/tree/state"] == 1 and rows["/world/head_camera/image"] == 1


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
