"""The summary's independent checks, on made-up message lists and worlds."""

from transport.bus import Message
from architecture.loader import NodeSpec
from hrc.report import Report
from hrc.analysis import compare_with_expectations, faults_from, world_violations


def leaf(name):
    return NodeSpec("leaf", name, behavior="PickAndPlace", object=name)


TREE = NodeSpec("THEN", "t", children=[leaf("a"), NodeSpec("OR", "o", children=[leaf("b"), leaf("c")])])


def test_world_must_agree_with_the_tree():
    assert world_violations(TREE, ["a", "b"], ["a", "b"]) == []
    assert world_violations(TREE, ["a", "b"], ["a"]) == ["b is done but b is not at its target"]
    found = world_violations(TREE, ["a", "b"], ["a", "b", "c"])
    assert "c is at its target but c never finished" in found and any("OR o" in f for f in found)


def test_faults_pair_each_issue_with_its_resolution():
    messages = [
        Message(1.0, 0.0, "dialogue", {"node": "a", "object": "a", "issue": "dropped", "step": 4}),
        Message(2.0, 0.0, "a/resolution", {"node": "a", "resolution": "robot_retry", "turns": 2}),
        Message(3.0, 0.0, "b/resolution", {"node": "b", "resolution": "human_finish"}),
    ]
    assert faults_from(messages) == [{"node": "a", "object": "a", "issue": "dropped", "resolution": "robot_retry", "step": 4,
                                      "sim_t": 1.0, "resolved_sim_t": 2.0, "turns": 2}]
    overlapping = [
        Message(1.0, 0.0, "dialogue", {"node": "a", "object": "a", "issue": "positioning", "step": 5}),
        Message(1.5, 0.0, "dialogue", {"node": "a", "object": "a", "issue": "dropped", "step": 5}),
        Message(2.0, 0.0, "a/resolution", {"node": "a", "resolution": "robot_retry", "issue": "dropped"}),
    ]
    paired = faults_from(overlapping, end_t=3.0)
    assert [(f["issue"], f["resolution"]) for f in paired] == [("dropped", "robot_retry"), ("positioning", "unanswered")]


def test_expectations_report_each_difference():
    summary = {"faults": [{"object": "a", "issue": "dropped", "resolution": "robot_retry"}],
               "placed": ["a"], "given_up": [], "not_understood": 1}
    assert compare_with_expectations(summary, {})["checked"] is False
    met = compare_with_expectations(summary, {"faults": [["a", "dropped", "robot_retry"]], "placed": ["a"]})
    assert met == {"checked": True, "met": True, "differences": []}
    missed = compare_with_expectations(summary, {"placed": ["a", "b"], "not_understood": 0})
    assert not missed["met"] and len(missed["differences"]) == 2


def test_report_is_renamed_only_when_finished_and_paths_become_relative(tmp_path):
    report = Report(out=tmp_path / "r")
    assert report.path.name == ".r.partial" and not (tmp_path / "r").exists()
    wav = report.file("audio/prompts/prompt_001.wav")
    wav.write_bytes(b"RIFF")
    assert report.relative(str(wav)) == "audio/prompts/prompt_001.wav"
    assert report.finish() == (tmp_path / "r").resolve() and (tmp_path / "r" / "audio/prompts/prompt_001.wav").exists()


def test_two_reports_in_the_same_second_get_their_own_folders(tmp_path):
    first, second = Report(runs_dir=tmp_path), Report(runs_dir=tmp_path)
    assert first.path != second.path and first.final != second.final
