"""Parts that die mid-run, nodes given the wrong endpoint, port, run or version, and a tree started by hand with --view.

Each part is a real ``hrc node`` process (the real world, recogniser and
dialogue) on loopback, on ports chosen now; every wait is bounded."""

import json
import os
import queue
import secrets
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from transport.zenoh_bus import JOIN_KEY, ZenohEndpoints, open_session, sign
from hrc.distributed import SECRET_ENV, free_port

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


class Node:
    """One ``hrc node`` process; its output lines are read as they come."""

    def __init__(self, role, *args, env=None):
        self.role = role
        self.process = subprocess.Popen([sys.executable, "-m", "hrc.cli", "node", role, *args], cwd=ROOT, env=env,
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: queue.Queue = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.process.stdout:
            self.lines.put(line.rstrip("\n"))

    def wait_for(self, text, timeout_s=240.0):
        """The first output line (from now on) that contains ``text``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=1.0)
            except queue.Empty:
                if self.process.poll() is not None and self.lines.empty():
                    break
                continue
            self.seen.append(line)
            if text in line:
                return line
        raise AssertionError(f"{self.role}: no line with {text!r} within {timeout_s} s; last lines: {self.seen[-8:]}")

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)


@pytest.fixture
def run_env(tmp_path):
    """A run id, its key in the environment, and a free port for the tree."""
    env = {**os.environ, SECRET_ENV: secrets.token_hex(16), "PYTHONPATH": str(ROOT)}
    nodes = []
    yield f"t{secrets.token_hex(3)}", env, f"tcp/127.0.0.1:{free_port()}", nodes
    for node in nodes:
        node.stop()


def start(nodes, role, *args, env):
    nodes.append(Node(role, *args, env=env))
    return nodes[-1]


def test_a_dialogue_killed_mid_dialogue_is_asked_again_by_its_successor_or_falls_back(run_env, tmp_path):
    run_id, env, endpoint, nodes = run_env
    common = ["paper", "--run", run_id]
    tree = start(nodes, "tree", *common, "--listen", endpoint, "--out", str(tmp_path / "report"),
                 "--dialogue-timeout", "40", env=env)
    robot = start(nodes, "robot", *common, "--connect", endpoint, "--out", str(tmp_path / "robot"), env=env)
    dialogue = start(nodes, "dialogue", *common, "--connect", endpoint, "--out", str(tmp_path / "d1"), env=env)
    tree.wait_for("pink_bar: fault 'dropped'")
    tree.wait_for("s]   robot: ")  # the robot has begun to speak: mid-dialogue
    dialogue.kill()
    lost = tree.wait_for("dialogue: lost", 30)
    # paused: the pink bar's leaf holds the arm, the world goes on, nothing of the tree changes
    again = start(nodes, "dialogue", *common, "--connect", endpoint, "--out", str(tmp_path / "d2"), env=env)
    tree.wait_for("dialogue: joined", 60)
    between = tree.seen[tree.seen.index(lost):]
    assert not [line for line in between if "pink_bar:" in line and "resolved" not in line and "fault" not in line]
    resolved = tree.wait_for("pink_bar: resolved", 120)
    assert "human_finish" in resolved, resolved  # the new dialogue asked again: 'should I?' no, 'will you?' yes
    tree.wait_for("yellow_bar: fault 'dropped'")
    again.kill()  # and now no dialogue comes back: the issue takes its fallback after 40 simulated seconds
    tree.wait_for("dialogue: lost", 30)
    fallback = tree.wait_for("yellow_bar: resolved", 120)
    assert "robot_retry (fallback: no dialogue for 40 s)" in fallback, fallback
    assert robot.process.poll() is None  # the robot kept following the clock throughout


def test_a_robot_killed_mid_run_ends_the_run_as_robot_lost(run_env, tmp_path):
    run_id, env, endpoint, nodes = run_env
    common = ["paper", "--run", run_id]
    out = tmp_path / "report"
    tree = start(nodes, "tree", *common, "--listen", endpoint, "--out", str(out), env=env)
    robot = start(nodes, "robot", *common, "--connect", endpoint, "--out", str(tmp_path / "robot"), env=env)
    dialogue = start(nodes, "dialogue", *common, "--connect", endpoint, "--out", str(tmp_path / "d"), env=env)
    tree.wait_for("green_leg: step 3")
    robot.kill()
    assert tree.process.wait(timeout=60) == 1  # never a hang
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"].startswith("robot lost: robot is gone"), summary["outcome"]
    assert not summary["completed"] and summary["placed"] == []
    assert dialogue.process.wait(timeout=30) == 0  # the dialogue heard the run end and left


def one_line_exit_2(node, timeout_s=60):
    assert node.process.wait(timeout=timeout_s) == 2
    node.wait_for("", 5)
    output = [line for line in node.seen + list(node.lines.queue) if line]  # no PyBullet banner (sim.bullet)
    assert len(output) == 1, output
    return output[0]


def test_an_unreachable_endpoint_is_one_line_and_exit_2(run_env):
    run_id, env, endpoint, nodes = run_env
    line = one_line_exit_2(start(nodes, "robot", "paper", "--run", run_id, "--connect", endpoint, "--wait", "1", env=env))
    assert f"--connect {endpoint}: nothing answers there" in line


def test_a_port_in_use_is_one_line_and_exit_2(run_env):
    run_id, env, endpoint, nodes = run_env
    port = int(endpoint.rsplit(":", 1)[1])
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", port))
        holder.listen()
        line = one_line_exit_2(start(nodes, "tree", "paper", "--run", run_id, "--listen", endpoint, env=env))
    assert "the port is in use" in line


def test_a_node_of_another_run_or_version_is_one_line_and_exit_2(run_env):
    run_id, env, endpoint, nodes = run_env
    hub = open_session(ZenohEndpoints(listen=[endpoint]))  # stands in for a tree: answers the join only, signed
    answers = {"run": run_id, "version": 1}
    key = env[SECRET_ENV].encode()
    queryable = hub.declare_queryable(JOIN_KEY, lambda query: query.reply(JOIN_KEY, json.dumps(
        sign(key, {**answers, "nonce": query.payload.to_bytes().decode()}))))
    try:
        line = one_line_exit_2(start(nodes, "dialogue", "paper", "--run", "other", "--connect", endpoint, env=env))
        assert f"--run other: the tree at {endpoint} runs '{run_id}'; give this node --run {run_id}" in line
        answers["version"] = 99
        line = one_line_exit_2(start(nodes, "robot", "paper", "--run", run_id, "--connect", endpoint, env=env))
        assert "speaks protocol version 99" in line
    finally:
        queryable.undeclare()
        hub.close()


def test_a_node_without_the_runs_key_is_one_line_and_exit_2(run_env):
    run_id, env, endpoint, nodes = run_env
    line = one_line_exit_2(start(nodes, "robot", "paper", "--run", run_id, env={k: v for k, v in env.items() if k != SECRET_ENV}))
    assert "no key for this run" in line


# -- a run started by hand, watched live: hrc node tree --view (#18) ----------------------------------------------

ONE_PART_TREE = "root: {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}\n"


def streamed_entities(url: str, saved: Path, want: set[str], timeout_s: float = 180.0) -> set[str]:
    """The entity paths the viewer's gRPC proxy holds, pulled with ``rerun URL --save`` until ``want`` are there."""
    from rrd_tools import RERUN, recorded_paths, rows_per_entity

    puller = subprocess.Popen([RERUN, url, "--save", str(saved), "--port", "0"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    deadline, found = time.monotonic() + timeout_s, set()
    try:
        while time.monotonic() < deadline and not want <= found:
            time.sleep(2)  # a polling pace: the condition is the entities, checked again until the bound
            if saved.exists():
                printed = subprocess.run([RERUN, "rrd", "print", str(saved)], capture_output=True, text=True, timeout=120)
                found = set(recorded_paths(rows_per_entity(printed.stdout)))
    finally:
        puller.kill()
        puller.wait(timeout=10)
    return found


def test_a_tree_started_by_hand_serves_its_run_to_the_viewer_and_stops_on_ctrl_c(run_env, tmp_path):
    """Red if ``hrc node tree --view`` starts no viewer, does not stream the run to it (the proxy would hold
    nothing), or does not wait for Ctrl-C after the run and then stop it with its ports freed."""
    from rrd_tools import recorded_paths, rows_per_entity, rrd_print

    run_id, env, endpoint, nodes = run_env
    (tmp_path / "tree.yaml").write_text(ONE_PART_TREE)
    scenario = tmp_path / "one_part.yaml"
    scenario.write_text(f"name: one_part\ntree: tree.yaml\nscene: {ROOT / 'sim/scenes/eket.yaml'}\n")
    web_port, grpc_port, out = free_port(), free_port(), tmp_path / "report"
    common = [str(scenario), "--run", run_id]
    tree = start(nodes, "tree", *common, "--listen", endpoint, "--out", str(out), "--view", "--web-port", str(web_port),
                 "--grpc-port", str(grpc_port), env=env)
    viewer = tree.wait_for("viewer: ", 120).split()[1]
    assert viewer == f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp://127.0.0.1:{grpc_port}/proxy"
    start(nodes, "robot", *common, "--connect", endpoint, "--quiet", env=env)
    start(nodes, "dialogue", *common, "--connect", endpoint, "--out", str(tmp_path / "d"), "--quiet", env=env)
    tree.wait_for("the run is over; the viewer keeps it", 600)
    saved = set(recorded_paths(rows_per_entity(rrd_print(out / "run.rrd"))))
    assert {"/world/parts", "/tree/state", "/world/head_camera"} <= saved
    assert streamed_entities(f"rerun+http://127.0.0.1:{grpc_port}/proxy", tmp_path / "streamed.rrd", saved) == saved
    tree.process.send_signal(signal.SIGINT)  # the user's Ctrl-C stops the viewer; the node exits as its run did
    assert tree.process.wait(timeout=60) == 0
    for port in (web_port, grpc_port):
        with socket.socket() as probe:
            assert probe.connect_ex(("127.0.0.1", port)) != 0, f"port {port}: a viewer is still serving"


def test_view_is_refused_in_one_line_where_it_cannot_work(run_env):
    run_id, env, endpoint, nodes = run_env
    robot = start(nodes, "robot", "paper", "--run", run_id, "--view", env=env)
    assert "--view: the tree records the run, not the robot" in one_line_exit_2(robot)
    tree = start(nodes, "tree", "paper", "--run", run_id, "--view", "--no-record", env=env)
    assert "--view and --no-record" in one_line_exit_2(tree)
