"""SIGTERM to a process of a run stops all of its processes and leaves a finished report or none, with a message.

Seen: SIGTERM to the Zenoh launcher alone orphaned the three nodes (they ran about 60 s more and wrote into a
hidden .partial folder never finished), and SIGTERM to an in-process run exited 143 without a word.  Each
test starts a real 'hrc run', waits until it is under way, sends SIGTERM to that one process, and checks,
within bounds generous for a loaded machine, that every process it started is gone and no report is left.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow
#: wall seconds to get under way, and to be gone after SIGTERM (node cleanup is bounded by 5 s each, then kill)
START_S = 300.0
GONE_S = 60.0


def descendants(pid: int) -> set[int]:
    """Every living process below ``pid``, read from /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def alive(pids: set[int]) -> set[int]:
    living = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            living.add(pid)
    return living


def wait_until(condition, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"not {what} within {timeout_s:.0f} s")
        time.sleep(0.2)  # polling, bounded by the deadline


def start_run(tmp_path, *args):
    return subprocess.Popen([sys.executable, "-m", "hrc.cli", "run", "--out", str(tmp_path / "r"), "--no-record", *args],
                            cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def sigterm_once_under_way(process, under_way, what: str) -> str:
    """Wait until ``under_way()``, SIGTERM ``process`` alone, and return its stderr once it and all below it are gone."""
    try:
        wait_until(lambda: under_way() and process.poll() is None, START_S, what)
        time.sleep(3.0)  # let it get into its run (not needed for correctness: any moment must do)
        below = descendants(process.pid)
        process.send_signal(signal.SIGTERM)
        stderr = process.communicate(timeout=GONE_S)[1]
        wait_until(lambda: not alive(below), GONE_S, "every process it started gone")
        return stderr
    finally:
        if process.poll() is None:
            process.kill()


def test_sigterm_to_the_zenoh_launcher_stops_its_three_nodes_and_removes_the_report(tmp_path):
    """Red if the launcher dies without its cleanup (Python's default SIGTERM): the nodes live on."""
    launcher = start_run(tmp_path, "--transport", "zenoh")
    stderr = sigterm_once_under_way(launcher, lambda: len(descendants(launcher.pid)) >= 3, "three nodes started")
    assert launcher.returncode == 128 + signal.SIGTERM
    lines = [line for line in stderr.splitlines() if line.startswith("hrc:")]
    assert lines == [lines[0]] and lines[0].startswith("hrc: stopped by SIGTERM; the 3 node processes were stopped "
                                                       "and the unfinished report"), stderr
    assert list(tmp_path.iterdir()) == []  # neither r/ nor .r.partial/


def test_sigterm_to_an_in_process_run_says_so_and_removes_the_report(tmp_path):
    run = start_run(tmp_path)
    # under way: the robot has spoken its first prompt into the unfinished report
    prompts = tmp_path / ".r.partial" / "audio" / "prompts"
    stderr = sigterm_once_under_way(run, lambda: any(prompts.glob("*.wav")), "under way")
    assert run.returncode == 128 + signal.SIGTERM
    assert "hrc: stopped by SIGTERM; the run did not finish, and its unfinished report" in stderr, stderr
    assert list(tmp_path.iterdir()) == []
