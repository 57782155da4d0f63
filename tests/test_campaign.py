"""The randomized fault campaign: draws that replay exactly, the judging of
a run, the wall bound, and a short fixed-seed campaign through the real stack
(the 100-run goal is the benchmark: python -m benchmarks campaign)."""

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hrc.campaign import Campaign
from hrc.campaign_judge import (COMPLETED, CRASH, GAVE_UP, HANG, NOT_AS_DRAWN, NOT_DONE, RunRecord, judge,
                                new_record)
from hrc.campaign_tally import format_table, tally
from hrc.campaign_draw import (MISSED_SIDE, NO_FORMS, NOT_ANSWERS, PARTS, PHRASES, ROOMS, VOICES, YES_FORMS, Draw, _start_xy,
                               draw_scenario, missed_spot)
from hrc.campaign_progress import CampaignProgress
from hrc.cli import main
from hrc.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_a_draw_depends_only_on_seed_and_index_and_loads_as_a_scenario(tmp_path):
    first, draw = draw_scenario(7, 3, tmp_path / "a")
    again, again_draw = draw_scenario(7, 3, tmp_path / "b")
    other, _ = draw_scenario(7, 4, tmp_path / "c")
    assert first.read_text().splitlines()[1:] == again.read_text().splitlines()[1:]   # all but the replay line
    assert first.read_text() != other.read_text() and draw == again_draw
    wavs = sorted((tmp_path / "a" / "audio" / "run_003").iterdir())
    assert wavs and all(w.read_bytes() == (tmp_path / "b" / "audio" / "run_003" / w.name).read_bytes() for w in wavs)
    scenario = load_scenario(first)                       # the scenario validator accepts every draw
    assert scenario.answers and "unreachable" in draw.fault_types  # the purple top lies beyond reach
    fixture_voices = {c.get("voice") for c in yaml.safe_load((ROOT / "audio_fixtures/manifest.yaml").read_text())["clips"]}
    assert not fixture_voices & set(VOICES)


def test_many_draws_cover_every_fault_type_answer_and_action(tmp_path):
    draws = [draw_scenario(5, i, tmp_path)[1] for i in range(12)]
    kinds = {k for d in draws for k in d.fault_types}
    assert {"missed", "dropped", "unreachable", "positioning"} <= kinds
    words = {u.split()[0] for d in draws for u in d.utterances}
    kinds_said = {"yes" if w in YES_FORMS else "no" if w in NO_FORMS else w if w == "silence" else "other" for w in words}
    assert kinds_said == {"yes", "no", "other", "silence"}
    assert {u.split()[-1] for d in draws for u in d.utterances} == set(ROOMS)
    assert any(d.repeated for d in draws) and any(d.taken_away for d in draws)
    assert len({d.robot_voice for d in draws}) > 1


def test_the_human_answers_in_shipped_phrases_the_recogniser_understands_and_other_words_are_no_answer():
    from dialogue.answers import YES_NO
    from speech.asr_decoder import ANSWER_FORMS

    for intent in ("yes", "no"):
        assert PHRASES[intent] and set(PHRASES[intent]) <= set(YES_NO.intents[intent]) & set(ANSWER_FORMS)
    said = {p for phrases in YES_NO.intents.values() for p in phrases}
    assert not said & set(NOT_ANSWERS)


@pytest.mark.parametrize("part", sorted(MISSED_SIDE))
def test_a_part_slid_for_missed_lies_clear_of_the_open_fingers_and_of_its_neighbours(tmp_path, part):
    """The seed-7 bug: the part slid 5-7 cm along its own length still lay between the fingers, was grasped
    off-centre and put down 6 cm off its target (a 'failure' at step 8, never a 'missed').  The footprint of
    the slid part must be clear of the fingers opened over where the robot saw it, and of the other parts."""
    scene = yaml.safe_load((ROOT / "sim/scenes/eket.yaml").read_text())["parts"]
    rng = np.random.default_rng(9)
    (x0, y0), (length, width, _) = _start_xy(part), scene[part]["size"]
    fingers = (width + 0.03) / 2 + 0.01                   # the opening's half, and a finger pad
    for _ in range(200):
        x, y = missed_spot(part, rng)
        assert abs(y - y0) - width / 2 > fingers, (x, y)
        for other in set(MISSED_SIDE) - {part}:           # no part lands on another's start
            (ox, oy), (olength, owidth, _) = _start_xy(other), scene[other]["size"]
            assert abs(x - ox) > (length + olength) / 2 or abs(y - oy) > (width + owidth) / 2 + 0.01


def test_fewer_parts_draw_only_those_and_cut_the_tree_down(tmp_path):
    path, draw = draw_scenario(2, 0, tmp_path, parts=("green_leg", "pink_bar"))
    scenario = load_scenario(path)
    tree = yaml.safe_load(scenario.tree.read_text())
    leaves = [c["object"] for c in tree["root"]["children"]]
    assert leaves == ["green_leg", "pink_bar"] and set(draw.faults) <= {"green_leg", "pink_bar"}
    alone, _ = draw_scenario(2, 0, tmp_path / "one", parts=("green_leg",))
    assert yaml.safe_load(load_scenario(alone).tree.read_text())["root"]["object"] == "green_leg"
    full, _ = draw_scenario(2, 0, tmp_path / "all", parts=PARTS)
    assert load_scenario(full).tree == ROOT / "data/trees/eket.yaml"


def summary(**changes):
    base = {"outcome": "completed", "completed": True, "constraint_violations": 0, "violation_details": [],
            "order": ["a", "b"], "sim_s": 80.0, "failures": [], "faults": [], "human_actions": [],
            "part_positions": {"a": [0.5, -0.3, 0.64], "b": [0.5, 0.1, 0.64]}}
    return {**base, **changes}


def judged(draw=None, **changes):
    draw = draw or Draw(0, taken_away=["c"])
    record = new_record(0, "run_000.yaml", draw)
    judge(record, summary(**changes), draw)
    return record


def fault(part, issue, step=2, resolution="robot_retry"):
    return {"object": part, "issue": issue, "step": step, "resolution": resolution}


def fired(rule, times=1):
    return [{"rule": rule, "action": "move_part"}] * times


def test_a_run_is_judged_by_its_summary_and_final_world():
    assert not judged().failing
    gave_up = judged(completed=False, outcome="stopped: gave up on b after 4 attempts each; nothing else may run")
    assert gave_up.outcome == GAVE_UP and gave_up.reason.startswith("gave up on b") and not gave_up.failing
    assert judged(completed=False, outcome="stopped: not done after 900 simulated seconds").outcome == NOT_DONE
    fallen = judged(part_positions={"a": [0.5, 0.0, 0.02], "c": [1.2, -1.8, 0.02]})
    assert fallen.lost_parts == ["a"] and fallen.failing  # c was taken away by the human: not lost
    assert judged(order=["a", "b", "a"]).placed_twice == ["a"]
    assert judged(constraint_violations=1, violation_details=["x"]).failing
    assert judged(failures=["pick: dialogue broke"]).failing


MISSED_A = Draw(0, faults={"a": ["missed"]}, injections=[{"part": "a", "kind": "missed", "rule": 0}])


def test_a_drawn_missed_the_robot_reported_as_failure_is_not_as_drawn():
    """campaign seed 7: the human rule that slides the part fired, and the robot said 'failure' at step 8."""
    record = judged(MISSED_A, faults=[fault("a", "failure", step=8)], human_actions=fired(0))
    assert record.outcome == NOT_AS_DRAWN and record.failing
    assert record.not_fired == {"missed": 1} and record.owed == {"missed": 1} and record.reported == {"failure": 1}
    assert "a: missed drawn (human rule 1 fired 1x), never reported; reported instead: failure at step 8" == record.reason


def test_a_drawn_fault_counts_once_per_firing_of_its_rule():
    assert judged(MISSED_A, faults=[fault("a", "missed")], human_actions=fired(0)).outcome == COMPLETED
    # the rule never fired (the robot never got that far): nothing was owed
    assert judged(MISSED_A, faults=[], human_actions=[]).outcome == COMPLETED
    twice = judged(MISSED_A, faults=[fault("a", "missed")], human_actions=fired(0, 2))
    assert twice.outcome == NOT_AS_DRAWN and twice.not_fired == {"missed": 1} and "1 of 2 times" in twice.reason
    assert twice.owed == {"missed": 2} and twice.drawn_counts == {"missed": 1}
    extra = judged(MISSED_A, faults=[fault("a", "missed"), fault("a", "missed")], human_actions=fired(0))
    assert extra.outcome == NOT_AS_DRAWN and "reported 2 times, drawn 1" in extra.reason


def test_positioning_and_unreachable_are_owed_when_the_robot_got_there():
    draw = Draw(0, faults={"a": ["positioning"], "purple_top": ["unreachable"]},
                injections=[{"part": "a", "kind": "positioning", "rule": None},
                            {"part": "purple_top", "kind": "unreachable", "rule": None}])
    robot_placed = dict(order=["a", "purple_top"], faults=[fault("purple_top", "unreachable", 0, "robot_finish")])
    assert judged(draw, **robot_placed).not_fired == {"positioning": 1}
    by_human = dict(order=["a", "purple_top"], faults=[fault("a", "positioning", 5, "collab_finish"),
                                                       fault("purple_top", "unreachable", 0, "robot_finish")])
    assert judged(draw, **by_human).outcome == COMPLETED
    never_tried = judged(draw, order=["a"], faults=[fault("a", "positioning", 5, "collab_finish")], completed=False,
                         outcome="stopped: not done after 900 simulated seconds")
    assert never_tried.outcome == NOT_DONE and never_tried.not_fired == {}
    tried = judged(draw, order=["a"], given_up=["purple_top"], faults=[fault("a", "positioning", 5, "collab_finish")])
    assert tried.not_fired == {"unreachable": 1}


def test_a_fault_nobody_drew_is_not_as_drawn_unless_the_part_was_taken_away():
    assert judged(faults=[fault("b", "dropped", 4)]).reason == "b: dropped at step 4 reported, not drawn"
    taken = Draw(0, taken_away=["b"], taken_away_rules={"b": 3})
    seen_gone = judged(taken, faults=[fault("b", "failure", 1)], human_actions=fired(3))
    assert seen_gone.outcome == COMPLETED and seen_gone.reported == {"failure": 1}
    # seed 2026 run 4: the robot closed on the air where it last saw the part the human had taken
    assert judged(taken, faults=[fault("b", "missed", 4)], human_actions=fired(3)).outcome == COMPLETED
    assert judged(taken, faults=[fault("b", "failure", 1)]).outcome == NOT_AS_DRAWN  # its rule never fired


def test_totals_and_table_count_every_outcome_and_fault_drawn_beside_reported():
    """Each total is a sum over the runs: a constant (say 0 violations) turns this red."""
    records = [judged(MISSED_A, faults=[fault("a", "failure", 8)], human_actions=fired(0)),
               judged(constraint_violations=2, violation_details=["x", "y"], part_positions={"a": [0, 0, 0.01]}),
               RunRecord(2, "r2.yaml", ["missed", "positioning"], {}, outcome=HANG, drawn_counts={"missed": 1}),
               RunRecord(3, "r3.yaml", ["missed"], {}, outcome=CRASH, drawn_counts={"missed": 1}),
               judged(completed=False, outcome="stopped: gave up on b after 4 attempts each")]
    result = tally(records)
    totals = result["totals"]
    assert (totals["runs"], totals["completed"], totals["gave_up"], totals["hangs"], totals["crashes"]) == (5, 1, 1, 1, 1)
    assert totals["constraint_violations"] == 2 and totals["lost_parts"] == 1 and totals["not_as_drawn"] == 1
    assert (totals["drawn"], totals["owed"], totals["reported"], totals["not_fired"]) == (3, 1, 1, 1)
    missed, failure = result["by_fault"]["missed"], result["by_fault"]["failure"]
    assert (missed["runs"], missed["drawn"], missed["reported"], missed["not_fired"]) == (3, 3, 0, 1)
    assert (failure["runs"], failure["drawn"], failure["reported"], failure["not_as_drawn"]) == (1, 0, 1, 1)
    assert result["gave_up_reasons"] == ["gave up on b after 4 attempts each"]
    table = format_table(result).splitlines()
    assert table[1].split()[:3] == ["all", "runs", "5"]
    assert table[0].split()[-5:] == ["drawn", "owed", "reported", "not", "fired"]
    assert [line.split()[0] for line in table[2:6]] == ["missed", "positioning", "taken_away", "failure"]
    assert table[5].split()[:2] == ["failure", "1"]


def test_a_campaign_works_from_any_folder_and_a_run_past_its_wall_bound_is_a_hang(tmp_path, monkeypatch):
    """Run from another folder with a relative --out (the runs used to crash there in a second: 'no such scenario
    file'); a 3 s wall bound kills the run, which counts as a hang; failing.txt's command names the file absolutely."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert main(["campaign", "--runs", "1", "--seed", "3", "--wall-bound", "3", "--out", "c", "--json"]) == 1
    result = json.loads((elsewhere / "c" / "campaign.json").read_text())
    [run] = result["runs"]
    assert run["outcome"] == HANG and "after 3 s wall" in run["reason"] and run["wall_s"] < 40
    assert run["scenario"] == str(elsewhere / "c" / "scenarios" / "run_000.yaml")
    assert result["totals"]["hangs"] == 1 and result["failing"] == [run["scenario"]]
    assert (elsewhere / "c" / "failing.txt").read_text() == f"hrc run {run['scenario']}\n"
    monkeypatch.chdir(tmp_path)                          # the failing run's file loads from anywhere, audio and all
    assert load_scenario(run["scenario"]).answers or load_scenario(run["scenario"]).human
    leftover = subprocess.run(["pgrep", "-f", str(elsewhere / "c")], capture_output=True, text=True).stdout
    assert leftover == ""                                # the killed run is gone (with its process group)


def test_the_default_out_folder_is_under_the_callers_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["campaign", "--runs", "1", "--wall-bound", "2", "--parts", "green_leg", "--json"]) == 1
    [folder] = (tmp_path / "campaigns").iterdir()
    assert json.loads((folder / "campaign.json").read_text())["runs"][0]["scenario"].startswith(str(folder))


@pytest.mark.parametrize("argv, message", [
    (["--runs", "0"], "--runs: 0 is outside 1..10000"),
    (["--jobs", "99"], "--jobs: 99 is outside 1..16"),
    (["--wall-bound", "0"], "--wall-bound: 0.0 is outside 1..86400"),
    (["--parts", "green_leg,red_leg"], "--parts green_leg,red_leg: red_leg is not a part"),
    (["--ray", ""], "--ray '': give a cluster's address"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    try:
        code = main(["campaign", *argv, "--out", str(tmp_path / "c")])
    except SystemExit as exit_:  # flags out of their Bounds are refused by the parser
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and not (tmp_path / "c").exists()


@pytest.mark.parametrize("make, argv, message", [
    (lambda d: None, [], "no such folder"),
    (lambda d: d.mkdir(), [], "no campaign.json there"),
    (lambda d: (d.mkdir(), (d / "campaign.json").write_text("{}")), [], "is not a campaign's result"),
    (lambda d: d.mkdir(), ["--seed", "4"], "keeps its folder, seed, parts and robots"),
])
def test_a_bad_resume_is_one_line_and_exit_2(tmp_path, capsys, make, argv, message):
    make(tmp_path / "c")
    assert main(["campaign", "--resume", str(tmp_path / "c"), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_an_existing_out_folder_is_never_overwritten(tmp_path, capsys):
    (tmp_path / "c").mkdir()
    assert main(["campaign", "--runs", "1", "--out", str(tmp_path / "c")]) == 2
    assert "already exists" in capsys.readouterr().err and list((tmp_path / "c").iterdir()) == []


class StopAfter(CampaignProgress):
    """Ctrl-C once ``runs`` runs have finished."""

    def __init__(self, runs: int) -> None:
        super().__init__(0, stream=io.StringIO(), live=False)
        self.stop_after = runs

    def finished(self, record) -> None:
        super().finished(record)
        if self.this_session == self.stop_after:
            raise KeyboardInterrupt


def test_an_interrupted_campaign_keeps_what_finished_and_a_resume_plays_only_the_rest(tmp_path):
    result = Campaign(3, seed=3, out=tmp_path / "c", jobs=2, wall_bound_s=2.0, parts=("green_leg",),
                      progress=StopAfter(1)).run()
    assert result["interrupted"] is True and result["planned_runs"] == 3 and result["totals"]["runs"] == 1
    assert len((tmp_path / "c" / "runs.jsonl").read_text().splitlines()) == 1
    saved = json.loads((tmp_path / "c" / "campaign.json").read_text())
    assert saved["options"] == {"runs": 3, "seed": 3, "parts": ["green_leg"], "wall_bound_s": 2.0, "team": False}
    [first] = saved["runs"]
    resumed = Campaign(None, seed=0, out=tmp_path / "c", jobs=2, wall_bound_s=2.0, resume=True).run()
    assert resumed["interrupted"] is False and resumed["totals"]["runs"] == 3
    assert sorted(r["index"] for r in resumed["runs"]) == [0, 1, 2]
    assert next(r for r in resumed["runs"] if r["index"] == first["index"]) == first    # not played again
    assert len((tmp_path / "c" / "runs.jsonl").read_text().splitlines()) == 3
    assert (tmp_path / "c" / "campaign.png").is_file() and resumed["seed"] == 3


def test_ray_is_imported_only_by_a_campaign_on_ray():
    """hrc run (and a campaign without --ray) never pays Ray's import."""
    code = ("import sys, hrc.cli, hrc.campaign, hrc.commands.run; hrc.cli.build_parser(); "
            "print('ray' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "False", done.stderr


def test_a_failing_runs_timeline_is_drawn_from_its_events(tmp_path):
    """Campaign runs draw no timeline.png (hrc run --no-timeline); a failing one gets it from events.jsonl.
    Red if _draw_timeline reads the wrong file, or finds the tree's leaves somewhere the scenario does not say."""
    from hrc.campaign_play import _draw_timeline
    from transport.bus import Message

    scenario, _ = draw_scenario(5, 0, tmp_path / "scenarios")
    report = tmp_path / "reports" / "run_000"
    report.mkdir(parents=True)
    events = [Message(1.0, 0.0, "green_leg/state", {"node": "green_leg", "event": "started"}),
              Message(9.5, 0.0, "green_leg/state", {"node": "green_leg", "event": "done"})]
    (report / "events.jsonl").write_text("".join(json.dumps(m.to_json()) + "\n" for m in events))
    _draw_timeline(scenario, report, {"scenario": "run_000", "completed": False, "sim_s": 12.0})
    assert (report / "timeline.png").read_bytes()[:4] == b"\x89PNG"
    _draw_timeline(scenario, tmp_path / "reports" / "run_001", {})      # a run that left no events: nothing to draw
    assert not (tmp_path / "reports" / "run_001").exists()


def test_no_timeline_is_only_for_a_run_in_one_process(capsys):
    assert main(["run", "paper", "--no-timeline", "--transport", "zenoh"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "hrc: --no-timeline: only for a run in one process (over Zenoh the tree's node draws the timeline); "
        "leave out --no-timeline or --transport zenoh"]
