"""Campaigns on Ray: a short fixed-seed campaign from another folder, and a worker killed mid-run.

One local Ray instance (2 CPUs, no dashboard) serves the whole module: it takes several seconds to start.
The runs are the green leg alone (``--parts green_leg``), the real stack end to end, a few simulated
seconds each."""

import json
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

from hrc.campaign import Campaign
from hrc.campaign_judge import COMPLETED, GAVE_UP
from hrc.campaign_ray import start_ray
from hrc.cli import main

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("ray")]   # one Ray instance for both
SEED = 7


@pytest.fixture(scope="module")
def ray_instance():
    ray, started = start_ray("local", cpus=2)
    yield ray
    if started:
        ray.shutdown()


def test_a_three_run_campaign_through_ray_from_another_folder(ray_instance, tmp_path, monkeypatch, capsys):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    code = main(["campaign", "--ray", "--runs", "3", "--seed", str(SEED), "--parts", "green_leg", "--out", "c", "--json"])
    captured = capsys.readouterr()
    result = json.loads(captured.out)                    # nothing but the result on stdout, Ray's words included
    assert "3/3 done" in captured.err and "runs/h" in captured.err
    totals = result["totals"]
    assert totals["runs"] == 3 and totals["hangs"] == 0 and totals["crashes"] == 0 and totals["workers_lost"] == 0
    reasons = [r["reason"] for r in result["runs"]]
    assert totals["constraint_violations"] == 0 and totals["lost_parts"] == 0 and totals["not_as_drawn"] == 0, reasons
    assert totals["completed"] + totals["gave_up"] == 3, reasons
    assert totals["drawn"] > 0 and totals["not_fired"] == 0
    assert code == 0 and result["failing"] == [] and result["finished"] is True
    assert not list((elsewhere / "c" / "reports").glob("*/timeline.png"))   # drawn only for a failing run
    assert json.loads((elsewhere / "c" / "campaign.json").read_text())["totals"] == totals
    first = result["runs"][0]                             # absolute: failing.txt's command works from anywhere
    assert first["scenario"] == str(elsewhere / "c" / "scenarios" / "run_000.yaml")


def _kill_the_first_worker_once_its_run_is_under_way(out: Path, killed: list) -> None:
    """The task names its worker in workers/run_000.<pid>; SIGKILL that process once its run has started."""
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        pids = [int(p.suffix[1:]) for p in (out / "workers").glob("run_000.*")] if (out / "workers").is_dir() else []
        if pids and (out / "reports" / "run_000" / "events.jsonl").is_file():
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])
            return
        time.sleep(0.2)


def test_a_worker_killed_mid_run_is_retried_and_the_run_is_still_right(ray_instance, tmp_path):
    """Losing the worker is not the run's fault: Ray plays it again (max_retries), and the record is the
    retry's, judged as any run.  The first attempt's hrc run died with its worker (no process is left)."""
    out = tmp_path / "c"
    killed: list[int] = []
    killer = threading.Thread(target=_kill_the_first_worker_once_its_run_is_under_way, args=(out, killed), daemon=True)
    killer.start()
    result = Campaign(1, seed=SEED, out=out, parts=("green_leg",), ray="local").run()
    killer.join(timeout=5)
    assert killed, "the worker's run never got under way"
    [run] = result["runs"]
    assert run["attempts"] == 2 and run["report"] == str(out / "reports" / "run_000.2")
    assert run["outcome"] in (COMPLETED, GAVE_UP) and not run["failing"], run["reason"]
    assert run["constraint_violations"] == 0 and run["not_as_drawn"] == [] and result["totals"]["crashes"] == 0
    workers = {int(p.suffix[1:]) for p in (out / "workers").glob("run_000.*")}
    assert len(workers) == 2 and killed[0] in workers
    first_attempt = re.escape(str(out / "reports" / "run_000")) + "( |$)"
    assert subprocess.run(["pgrep", "-f", first_attempt], capture_output=True, text=True).stdout == ""
