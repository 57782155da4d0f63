"""A team over Zenoh, one process per part, started by hand: robot B's controller is killed with SIGKILL
while it carries the purple top; its claim returns to the pool and robot A finishes the task with the
orange top (the OR's other branch).  Real processes, the real world, generous bounds."""

import json
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hrc.distributed import SECRET_ENV, free_port

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
TREE = """name: top
root:
  type: OR
  name: top
  children:
    - {type: leaf, name: purple_top, behavior: PickAndPlace, object: purple_top}
    - {type: leaf, name: orange_top, behavior: PickAndPlace, object: orange_top}
"""
SCENARIO = """name: team_top
description: One of two tops, two robots; robot B takes the purple top, which only it can reach.
tree: top.yaml
scene: {scene}
robot_voices: {{A: en-us, B: en-gb}}
"""
#: wall seconds for anything to happen on a loaded 2-core machine
PATIENCE_S = 600


class Lines:
    """A process's stdout, line by line, read on a thread; wait for a line that says something."""

    def __init__(self, stream) -> None:
        self.lines: list[str] = []
        self.changed = threading.Condition()
        threading.Thread(target=self._read, args=(stream,), daemon=True).start()

    def _read(self, stream) -> None:
        for line in stream:
            with self.changed:
                self.lines.append(line)
                self.changed.notify_all()

    def wait_for(self, text: str, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        with self.changed:
            while not any(text in line for line in self.lines):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(f"no line with {text!r} within {timeout_s} s; got:\n{''.join(self.lines[-30:])}")
                self.changed.wait(timeout=remaining)
            return next(line for line in self.lines if text in line)


@pytest.fixture
def team_top(tmp_path):
    (tmp_path / "top.yaml").write_text(TREE)
    scenario = tmp_path / "team_top.yaml"
    scenario.write_text(SCENARIO.format(scene=REPO / "sim" / "scenes" / "eket_team.yaml"))
    return scenario


def node(role, scenario, run_id, side, logs, *flags, stdout=None):
    env = {**os.environ, SECRET_ENV: os.environ["TEST_TEAM_SECRET"], "PYTHONPATH": str(REPO)}
    name = role if "--name" not in flags else f"robot_{flags[flags.index('--name') + 1]}"
    log = (logs / f"{name}.log").open("w")
    return subprocess.Popen([sys.executable, "-m", "hrc.cli", "node", role, str(scenario), "--run", run_id, *side, *flags],
                            env=env, stdout=stdout or log, stderr=log, text=True, cwd=logs)


def test_robot_b_killed_mid_leaf_gives_its_claim_back_and_robot_a_finishes(team_top, tmp_path, monkeypatch):
    """Breaks if a lost robot's claims stay held (TeamTaskTree.lose_robot), if the tree's wait for the lost
    robot's step ends the run (TeamTaskTree._step), or if the world waits for the dead controller's tick
    (WorldClock._on_lost): then the run never completes, or A never starts the orange top."""
    monkeypatch.setenv("TEST_TEAM_SECRET", secrets.token_hex(16))
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    run_id = f"team-{secrets.token_hex(3)}"
    logs = tmp_path / "logs"
    logs.mkdir()
    report = tmp_path / "report"
    processes = {}
    try:
        processes["tree"] = node("tree", team_top, run_id, ["--listen", endpoint], logs, "--out", str(report), "--no-record",
                                 "--wait", "300", stdout=subprocess.PIPE)
        progress = Lines(processes["tree"].stdout)
        connect = ["--connect", endpoint, "--quiet", "--wait", "300"]
        processes["world"] = node("world", team_top, run_id, connect, logs)
        for name in ("A", "B"):
            processes[name] = node("robot", team_top, run_id, connect, logs, "--name", name)
        processes["dialogue"] = node("dialogue", team_top, run_id, connect, logs)
        progress.wait_for("purple_top: step 2", PATIENCE_S)  # B carries on towards the purple top
        processes["B"].send_signal(signal.SIGKILL)
        assert processes["tree"].wait(timeout=PATIENCE_S) == 0, "".join(progress.lines[-30:])
        summary = json.loads((report / "summary.json").read_text())
        events = [json.loads(line) for line in (report / "events.jsonl").read_text().splitlines()]
        for role in ("world", "A", "dialogue"):
            assert processes[role].wait(timeout=120) == 0, (logs / f"{role}.log").read_text()[-2000:]
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.wait()
    assert summary["completed"] and summary["constraint_violations"] == 0, summary["violation_details"]
    assert "orange_top" in summary["placed"] and "orange_top" in summary["robots"]["A"]["done"]
    released = [e["payload"] for e in events if e["topic"] == "claims/released"]
    assert {"node": "purple_top", "robot": "B", "why": "robot lost"} in released
    granted = [(e["payload"]["node"], e["payload"]["robot"]) for e in events if e["topic"] == "claims/granted"]
    assert granted[0] == ("purple_top", "B") and ("orange_top", "A") in granted
    assert summary["double_claims"] == 0
