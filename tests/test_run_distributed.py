"""The paper's scenario as three processes over Zenoh: the same run as in one process,
and a forged resolution from a session without the run's key is refused and logged."""

import json
import subprocess
import threading
import time

import pytest
from rrd_tools import ENTITIES, RERUN, recorded_paths, rows_per_entity, rrd_print

from transport.zenoh_bus import JOIN_KEY, PREFIX, ZenohEndpoints, open_session
from hrc.commands.run import resolve_scenario
from hrc.distributed import free_port
from hrc.run import RunOptions, run_scenario

pytestmark = pytest.mark.slow

#: what may differ between two runs of one scenario: timings, the report's place, what the network refused,
#: and what the recording holds (compared below, entity by entity)
NOT_COMPARED = ("wall_s", "report", "refused", "recording")


class Intruder:
    """A foreign Zenoh session on the run's hub: it finds the run, listens, and forges a human_finish
    for yellow_bar while its dropped fault is discussed (the real answer is robot_retry)."""

    def __init__(self, endpoint: str) -> None:
        self.endpoint = endpoint
        self.forged_for = None
        self.error = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            session = self._connect()
            try:
                run_id = self._find_run(session)
                seen = threading.Event()
                session.declare_subscriber(f"{PREFIX}/{run_id}/dialogue", lambda s: b'"yellow_bar"' in s.payload.to_bytes()
                                           and b'"dropped"' in s.payload.to_bytes() and seen.set())
                if seen.wait(timeout=400):
                    forged = {"v": 1, "run": run_id, "role": "dialogue", "origin": "intruder", "seq": 10**6, "sim_t": 0.0,
                              "topic": "yellow_bar/resolution", "mac": "0" * 64,
                              "payload": {"node": "yellow_bar", "resolution": "human_finish", "issue": "dropped"}}
                    session.put(f"{PREFIX}/{run_id}/yellow_bar/resolution", json.dumps(forged))
                    self.forged_for = run_id
            finally:
                session.close()
        except Exception as err:  # reported by the test, never swallowed
            self.error = err

    def _connect(self):
        deadline = time.monotonic() + 60
        while True:
            try:
                return open_session(ZenohEndpoints(connect=[self.endpoint]))
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    def _find_run(self, session) -> str:
        for _ in range(300):
            for reply in session.get(JOIN_KEY, timeout=2.0):
                if reply.ok is not None:
                    return json.loads(reply.ok.payload.to_bytes())["run"]
            time.sleep(0.2)
        raise TimeoutError("no tree answered the join")


@pytest.fixture(scope="module")
def over_zenoh(tmp_path_factory):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    intruder = Intruder(endpoint)
    out = tmp_path_factory.mktemp("zenoh") / "paper"
    result = run_scenario(resolve_scenario("paper"), RunOptions(out=str(out), quiet=True, transport="zenoh", listen=endpoint))
    intruder.thread.join(timeout=30)
    return result, intruder


def test_three_processes_give_exactly_the_in_process_run(over_zenoh, paper_in_process):
    zenoh_run, _ = over_zenoh
    ours = {k: v for k, v in zenoh_run.summary.items() if k not in NOT_COMPARED}
    theirs = {k: v for k, v in paper_in_process.summary.items() if k not in NOT_COMPARED}
    assert ours == theirs
    assert ours["completed"] and ours["constraint_violations"] == 0 and ours["expected"]["met"]
    events = [json.loads(line) for line in (zenoh_run.report / "events.jsonl").read_text().splitlines()]
    local = [json.loads(line) for line in (paper_in_process.report / "events.jsonl").read_text().splitlines()]
    story = lambda es: [(e["sim_t"], e["topic"], e["payload"]) for e in es if e["topic"].endswith(("/state", "/issue", "/resolution"))]
    assert story(events) == story(local)  # message for message, at the same simulated times
    for role in ("tree", "robot", "dialogue"):  # three processes, each with its own log
        assert (zenoh_run.report / "logs" / f"{role}.log").is_file()


def test_a_forged_human_finish_from_a_foreign_session_is_refused_and_logged(over_zenoh):
    zenoh_run, intruder = over_zenoh
    assert intruder.error is None and intruder.forged_for, "the intruder never got to forge its message"
    refused = zenoh_run.summary["refused"]
    assert [r["key"] for r in refused] == [f"{PREFIX}/{intruder.forged_for}/yellow_bar/resolution"]
    assert "not signed with this run's key" in refused[0]["why"]
    yellow = [f["resolution"] for f in zenoh_run.summary["faults"] if f["object"] == "yellow_bar"]
    assert yellow == ["robot_retry", "collab_finish"]  # the forged human_finish changed nothing
    assert "refused" in (zenoh_run.report / "logs" / "tree.log").read_text()


def test_the_zenoh_run_is_recorded_like_the_in_process_one(over_zenoh, paper_in_process):
    """The tree node's recorder, an ordinary subscriber over Zenoh, makes the run.rrd one process makes:
    verified by Rerun, the same entity paths, the same faults, turns and resolutions, images within 10 %."""
    zenoh_run, _ = over_zenoh
    rrd = zenoh_run.report / "run.rrd"
    done = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr + done.stdout
    ours, theirs = rows_per_entity(rrd_print(rrd)), rows_per_entity(rrd_print(paper_in_process.report / "run.rrd"))
    assert recorded_paths(ours) == recorded_paths(theirs) and set(ENTITIES) <= set(ours)
    for entity in ("/events/faults", "/dialogue/turns", "/events/resolutions"):
        assert ours[entity] == theirs[entity] > 0, entity
    recorded, local = zenoh_run.summary["recording"], paper_in_process.summary["recording"]
    assert (recorded["faults"], recorded["turns"], recorded["resolutions"]) == (local["faults"], local["turns"], local["resolutions"])
    for camera, images in local["images"].items():
        assert abs(recorded["images"][camera] - images) <= 0.1 * images, (camera, recorded["images"], local["images"])


def test_the_report_folder_holds_everything(over_zenoh, paper_in_process):
    """Snapshots come over the media channel from the robot, audio from the dialogue: the same files as in one process."""
    zenoh_run, _ = over_zenoh
    for folder in ("snapshots", "audio/prompts", "audio/answers"):
        ours = sorted(p.name for p in (zenoh_run.report / folder).iterdir())
        assert ours and ours == sorted(p.name for p in (paper_in_process.report / folder).iterdir()), folder
    events = (zenoh_run.report / "events.jsonl").read_text()
    assert '"media/' not in events  # the media channel never enters the record
