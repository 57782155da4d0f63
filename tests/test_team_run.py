"""End to end: the paper's scenario with two PR2s (paper_team) in one process, the real world,
cameras, recogniser and TTS (about 1.5x the one-robot run); and the same over Zenoh, as five processes
(tree, world, robot A, robot B, dialogue), which must give the very same run."""

import json

import pytest

from hrc.analysis import read_events
from hrc.commands.run import resolve_scenario
from hrc.recording.run_recording import RecordingOptions
from hrc.run import RunOptions, run_scenario

pytestmark = pytest.mark.slow
#: neither run records (tests/test_team_recording.py is about the recording): less CPU in CI
NO_RECORDING = RecordingOptions(enabled=False)


@pytest.fixture(scope="module")
def team(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "paper_team"
    return run_scenario(resolve_scenario("paper_team"), RunOptions(out=str(out), quiet=True, recording=NO_RECORDING))


@pytest.fixture(scope="module")
def team_over_zenoh(tmp_path_factory):
    out = tmp_path_factory.mktemp("zenoh") / "paper_team"
    return run_scenario(resolve_scenario("paper_team"), RunOptions(out=str(out), quiet=True, transport="zenoh",
                                                                     recording=NO_RECORDING))


def test_five_processes_over_zenoh_give_exactly_the_in_process_team_run(team, team_over_zenoh):
    """Breaks if a message between world, controllers and tree is reordered over the network (the world
    catching up before a controller's commands, a bid from a stale claim view): the story would differ."""
    not_compared = ("wall_s", "report", "refused", "recording")
    ours = {k: v for k, v in team_over_zenoh.summary.items() if k not in not_compared}
    theirs = {k: v for k, v in team.summary.items() if k not in not_compared}
    assert ours == theirs and ours["completed"]
    story = lambda messages: [(m.sim_t, m.topic, m.payload) for m in messages  # noqa: E731
                              if m.topic.endswith(("/state", "/issue", "/resolution")) or m.topic.startswith("claims/")]
    assert story(read_events(team_over_zenoh.report / "events.jsonl")) == story(read_events(team.report / "events.jsonl"))
    for node in ("tree", "world", "robot_A", "robot_B", "dialogue"):
        assert (team_over_zenoh.report / "logs" / f"{node}.log").is_file()


def test_the_team_completes_the_task_without_breaking_a_constraint(team):
    s = team.summary
    assert s["completed"] and s["constraint_violations"] == 0, s["violation_details"]
    assert s["double_claims"] == 0 and s["claims"]["refused"] == 0
    assert sorted(s["placed"]) == ["blue_leg", "green_leg", "pink_bar", "purple_top", "yellow_bar"]


def test_the_purple_top_beyond_as_reach_is_taken_by_b_with_no_human_turn(team):
    s = team.summary
    assert "purple_top" in s["robots"]["B"]["done"] and "purple_top" not in s["robots"]["A"]["started"]
    assert not [f for f in s["faults"] if f["object"] == "purple_top"]


def test_the_bars_run_in_parallel_on_two_robots(team):
    started = {}  # each leaf's first start
    for m in team.messages:
        if m.topic.endswith("/state") and m.payload["event"] == "started":
            started.setdefault(m.payload["node"], (m.sim_t, m.payload["robot"]))
    assert started["pink_bar"][1] != started["yellow_bar"][1]
    assert started["pink_bar"][0] == started["yellow_bar"][0]


def test_a_robot_asks_its_teammate_before_the_human_and_the_transcript_shows_it(team):
    turns = [m.payload for m in team.messages if m.topic == "dialogue/turn"]
    robot_turns = [t for t in turns if t.get("to")]
    assert {(t["from"], t["to"], t["object"]) for t in robot_turns} >= {("A", "B", "pink_bar"), ("B", "A", "yellow_bar")}
    first_human = next(i for i, t in enumerate(turns) if not t.get("to") and t["object"] == "pink_bar")
    first_robot = next(i for i, t in enumerate(turns) if t.get("to") and t["object"] == "pink_bar")
    assert first_robot < first_human
    assert turns[first_human]["robot"].startswith("This is robot A.")
    transcript = (team.report / "transcript.txt").read_text()
    assert "robot A to robot B: Robot B, I dropped the pink bar" in transcript
    assert "robot B replied: no (" in transcript  # and why: out of reach, or its arm busy
    reply = next(t for t in robot_turns if t["from"] == "A" and t["object"] == "pink_bar")
    assert reply["heard"] == "no" and reply["decoded"]


def test_two_prompts_never_overlap(team):
    """Each human dialogue starts after the one before has been said (the prompt queue)."""
    sessions = json.loads((team.report / "transcript.json").read_text())
    human = [[t for t in s["turns"] if not t.get("to")] for s in sessions]
    spans = [(turns[0]["sim_t"], turns[-1]["sim_t"]) for turns in human if turns]
    assert len(spans) >= 4
    for (_, end), (start, _) in zip(sorted(spans), sorted(spans)[1:]):
        assert start >= end - 1e-6


def test_fewer_human_turns_than_one_robot_and_the_arms_never_meet(team):
    s = team.summary
    assert s["human_turns"] == 4  # the one-robot paper run has 5: the purple top's hand-over is gone
    assert s["robot_contacts"] == 0 and s["robots_closest_m"] is None  # never within 0.3 m of each other
