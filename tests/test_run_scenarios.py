"""End to end: the paper's scenario and its variants, with the real PR2
world, the real cameras and detector, the real recogniser on replayed
audio and real TTS.  Each scenario runs once per module (~30-60 s each)."""

import json
import wave

import numpy as np
import pytest

from hrc.commands.run import resolve_scenario
from hrc.run import RunOptions, run_scenario

pytestmark = pytest.mark.slow


def run(name, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / name
    return run_scenario(resolve_scenario(name), RunOptions(out=str(out), quiet=True))


@pytest.fixture(scope="module")
def paper(paper_in_process):
    return paper_in_process


def test_paper_faults_come_in_the_papers_order(paper):
    faults = [(f["object"], f["issue"], f["resolution"]) for f in paper.summary["faults"]]
    assert faults == [
        ("pink_bar", "dropped", "human_finish"),
        ("yellow_bar", "dropped", "robot_retry"),
        ("yellow_bar", "positioning", "collab_finish"),
        ("blue_leg", "missed", "robot_retry"),
        ("blue_leg", "positioning", "collab_finish"),
        ("purple_top", "unreachable", "robot_finish"),
    ]
    steps = {(f["object"], f["issue"]): f["step"] for f in paper.summary["faults"]}
    assert steps[("purple_top", "unreachable")] == 0
    assert 1 <= steps[("blue_leg", "missed")] <= 4
    assert 4 <= steps[("pink_bar", "dropped")] <= 5
    assert steps[("yellow_bar", "positioning")] == 5


def test_paper_final_world_and_constraints(paper):
    s = paper.summary
    assert sorted(s["placed"]) == sorted(["green_leg", "pink_bar", "yellow_bar", "blue_leg", "purple_top"])
    assert s["completed"] is True and s["outcome"] == "completed"
    assert s["constraint_violations"] == 0, s["violation_details"]
    assert s["order"] == ["green_leg", "pink_bar", "yellow_bar", "blue_leg", "purple_top"]
    assert s["expected"]["met"], s["expected"]["differences"]
    assert s["sim_s"] > 0 and s["wall_s"] > 0


def test_paper_orange_top_never_moved(paper):
    events = [json.loads(line) for line in (paper.report / "events.jsonl").read_text().splitlines()]
    assert not [e for e in events if e["topic"].startswith("orange_top/")]


def test_paper_report_folder(paper):
    report = paper.report
    assert report.is_dir() and not report.name.startswith(".")
    assert not list(report.parent.glob(f".{report.name}.partial"))
    summary = json.loads((report / "summary.json").read_text())
    assert summary["faults"] == paper.summary["faults"] and summary["report"] == str(report)
    events = [json.loads(line) for line in (report / "events.jsonl").read_text().splitlines()]
    assert {"sim_t", "wall_t", "topic", "payload"} <= set(events[0])
    assert sum(e["topic"] == "dialogue" for e in events) == len(summary["faults"])
    # the robot's fault monitors raised them on <node>/issue; the tree only passed them on
    assert sum(e["topic"].endswith("/issue") for e in events) == len(summary["faults"])
    assert {e["topic"].split("/")[0] for e in events if e["topic"].endswith("/command")} == set(summary["order"])
    sim_times = [e["sim_t"] for e in events]
    assert sim_times == sorted(sim_times)
    transcript = (report / "transcript.txt").read_text()
    assert transcript.count("robot said:") >= 10 and "heard as:   no" in transcript
    assert (report / "timeline.png").read_bytes()[:4] == b"\x89PNG"
    assert len(list((report / "snapshots").glob("*.png"))) == 2 * len(summary["faults"])
    prompts = sorted((report / "audio" / "prompts").glob("*.wav"))
    assert len(prompts) >= 10
    with wave.open(str(prompts[0])) as wav:
        samples = np.frombuffer(wav.readframes(wav.getnframes()), dtype=np.int16)
    assert wav.getnframes() > 0.5 * wav.getframerate() and np.abs(samples).max() > 1000
    answers = sorted((report / "audio" / "answers").glob("*.wav"))
    assert len(answers) == 5  # no, yes / yes / yeah / yes
    sessions = json.loads((report / "transcript.json").read_text())
    kept = [t["answer_wav"] for s in sessions for t in s["turns"] if t["heard"]]
    assert all((report / path).is_file() for path in kept)


@pytest.mark.parametrize("name", ["all_no", "unrecognised", "purple_taken"])
def test_variant_meets_its_expectations(name, tmp_path_factory):
    result = run(name, tmp_path_factory)
    s = result.summary
    assert s["expected"]["met"], s["expected"]["differences"]
    assert s["constraint_violations"] == 0, s["violation_details"]
    assert s["completed"], s["outcome"]
