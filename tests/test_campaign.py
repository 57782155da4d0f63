"""The randomized fault campaign: draws that replay exactly, the judging of
a run, the wall bound, and a short fixed-seed campaign through the real stack
(the 100-run goal is the benchmark: python -m benchmarks campaign)."""

import json
import subprocess
from pathlib import Path

import pytest
import yaml

from hrc.campaign import CRASH, GAVE_UP, HANG, NOT_DONE, Campaign, RunRecord, format_table, judge, tally
from hrc.campaign_draw import NO_FORMS, VOICES, YES_FORMS, Draw, draw_scenario
from hrc.cli import main
from hrc.run import RunOptions, run_scenario
from hrc.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_a_draw_depends_only_on_seed_and_index_and_loads_as_a_scenario(tmp_path):
    first, draw = draw_scenario(7, 3, tmp_path / "a")
    again, _ = draw_scenario(7, 3, tmp_path / "b")
    other, _ = draw_scenario(7, 4, tmp_path / "c")
    assert first.read_text() == again.read_text() and first.read_text() != other.read_text()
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
    assert any("noisy" in u for d in draws for u in d.utterances) and any(d.repeated for d in draws)


def summary(**changes):
    base = {"outcome": "completed", "completed": True, "constraint_violations": 0, "violation_details": [],
            "order": ["a", "b"], "sim_s": 80.0, "failures": [],
            "part_positions": {"a": [0.5, -0.3, 0.64], "b": [0.5, 0.1, 0.64]}}
    return {**base, **changes}


def judged(**changes):
    record = RunRecord(0, "run_000.yaml", ["dropped"], {})
    judge(record, summary(**changes), Draw(0, taken_away=["c"]))
    return record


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


def test_totals_and_table_have_the_issues_shape():
    records = [judged(), RunRecord(1, "r1.yaml", ["missed", "positioning"], {}, outcome=HANG),
               RunRecord(2, "r2.yaml", ["missed"], {}, outcome=CRASH)]
    result = tally(records)
    assert set(result) >= {"totals", "by_fault", "runs"}
    assert {"runs", "completed", "gave_up", "constraint_violations", "lost_parts", "hangs", "crashes"} <= set(result["totals"])
    assert result["totals"]["runs"] == 3 and result["totals"]["hangs"] == 1 and result["totals"]["crashes"] == 1
    assert result["by_fault"]["missed"]["runs"] == 2 and result["by_fault"]["dropped"]["completed"] == 1
    table = format_table(result).splitlines()
    assert table[1].split()[:3] == ["all", "runs", "3"] and any(line.startswith("missed") for line in table)


def test_a_run_past_its_wall_bound_is_killed_and_counted_as_a_hang(tmp_path):
    campaign = Campaign(1, seed=3, out=tmp_path / "c", wall_bound_s=3.0)
    result = campaign.run()
    [run] = result["runs"]
    assert run["outcome"] == HANG and "after 3 s wall" in run["reason"] and run["wall_s"] < 40
    assert result["totals"]["hangs"] == 1 and result["failing"] == [run["scenario"]]
    assert (tmp_path / "c" / "failing.txt").read_text() == f"hrc run {run['scenario']}\n"
    leftover = subprocess.run(["pgrep", "-f", str(tmp_path / "c")], capture_output=True, text=True).stdout
    assert leftover == ""                                # the killed run is gone (with its process group)


@pytest.mark.parametrize("argv, message", [
    (["--runs", "0"], "--runs 0: give 1-10000"),
    (["--jobs", "99"], "--jobs 99: give 1-16"),
    (["--wall-bound", "0"], "--wall-bound 0"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    assert main(["campaign", *argv, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and not (tmp_path / "c").exists()


def test_an_existing_out_folder_is_never_overwritten(tmp_path, capsys):
    (tmp_path / "c").mkdir()
    assert main(["campaign", "--runs", "1", "--out", str(tmp_path / "c")]) == 2
    assert "already exists" in capsys.readouterr().err and list((tmp_path / "c").iterdir()) == []


@pytest.mark.slow
def test_a_short_fixed_seed_campaign_through_the_real_stack(tmp_path, capsys):
    code = main(["campaign", "--runs", "3", "--seed", "11", "--jobs", "2", "--out", str(tmp_path / "c"), "--json"])
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    progress = captured.err.splitlines()
    assert progress[0].startswith("campaign: 3 runs, seed 11") and sum(line.startswith("[") for line in progress) == 3
    totals = result["totals"]
    assert totals["runs"] == 3 and totals["hangs"] == 0 and totals["crashes"] == 0
    assert totals["constraint_violations"] == 0 and totals["lost_parts"] == 0
    assert totals["completed"] + totals["gave_up"] == 3, [r["reason"] for r in result["runs"]]
    assert code == 0 and result["failing"] == []
    assert (tmp_path / "c" / "campaign.png").read_bytes()[:4] == b"\x89PNG"
    # a campaign run is an ordinary scenario: hrc run FILE plays it again, the same
    first = result["runs"][0]
    again = run_scenario(load_scenario(first["scenario"]), RunOptions(out=str(tmp_path / "again"), quiet=True)).summary
    recorded = json.loads((Path(first["report"]) / "summary.json").read_text())
    assert again["faults"] == recorded["faults"] and again["order"] == recorded["order"]
    assert again["sim_s"] == recorded["sim_s"] and again["part_positions"] == recorded["part_positions"]


def test_an_interrupted_campaign_tallies_the_runs_that_finished(tmp_path):
    def stop_after_the_first_run(line):
        if line.startswith("[  1/"):
            raise KeyboardInterrupt

    campaign = Campaign(2, seed=3, out=tmp_path / "c", jobs=2, wall_bound_s=3.0, progress=stop_after_the_first_run)
    result = campaign.run()
    assert result["interrupted"] is True and result["planned_runs"] == 2
    assert result["totals"]["runs"] == 1 and len((tmp_path / "c" / "runs.jsonl").read_text().splitlines()) == 1
    assert (tmp_path / "c" / "campaign.png").is_file()
