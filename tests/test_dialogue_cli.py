"""`hrc dialogue ...` as a user types it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import pytest

from hrc.cli import main

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "audio_fixtures"


def hrc(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def answers(*names):
    return ",".join(str(FIXTURES / n) for n in names)


def test_list_shows_shipped_and_extra_dialogues(capsys, tmp_path):
    (tmp_path / "wrong_part.yaml").write_text((ROOT / "dialogue/configs/failure.yaml").read_text().replace("issue: failure", "issue: wrong_part"))
    code, out, _ = hrc(capsys, "dialogue", "list", "--dialogues", tmp_path)
    assert code == 0
    issues = [line.split()[0] for line in out.splitlines()[1:]]
    assert issues == ["dropped", "failure", "missed", "positioning", "unreachable", "wrong_part"]


def test_check_passes_a_good_file_and_fails_a_bad_one_in_one_line(capsys, tmp_path):
    code, out, _ = hrc(capsys, "dialogue", "check", ROOT / "dialogue/configs/unreachable.yaml")
    assert code == 0 and "ok" in out
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "dialogue/configs/missed.yaml").read_text().replace("dest: thank", "dest: thnak"))
    code, out, err = hrc(capsys, "dialogue", "check", bad)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and f"{bad}:41: transitions[2].dest: unknown state 'thnak'" in err


def test_check_refuses_a_phrase_espeak_cannot_say_naming_its_line(capsys, tmp_path):
    example = ROOT / "data/dialogues_examples/which_part.yaml"
    code, out, _ = hrc(capsys, "dialogue", "check", example)
    assert code == 0 and "own intents pink, yellow, either" in out
    bad = tmp_path / "bad.yaml"
    bad.write_text(example.read_text().replace('"you choose"', '"you choose", "shh"'))
    code, out, err = hrc(capsys, "dialogue", "check", bad)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert f"{bad}:17: intents.either[3]: phrase 'shh': espeak-ng (en-us) would spell 'shh' letter by letter" in err


def test_draw_png_is_a_readable_picture(capsys, tmp_path):
    out_file = tmp_path / "missed.png"
    code, out, _ = hrc(capsys, "dialogue", "draw", "missed", "--out", out_file)
    assert code == 0 and str(out_file) in out
    image = matplotlib.image.imread(out_file)
    assert image.shape[1] > 1200 and image.shape[0] > 400
    assert [p.name for p in tmp_path.iterdir()] == ["missed.png"]  # no partial file left


def test_draw_svg_names_states_triggers_and_resolutions(capsys, tmp_path):
    out_file = tmp_path / "unreachable.svg"
    assert hrc(capsys, "dialogue", "draw", "unreachable", "--out", out_file)[0] == 0
    svg = out_file.read_text()
    assert svg.startswith("<?xml") and "<svg" in svg
    for text in ("should_i", "hand_over", ">yes<", ">no<", "resolution: robot_finish", "resolution: human_finish"):
        assert text in svg, text


def test_draw_shows_a_dialogue_s_own_intents_and_what_repeat_and_wait_do(capsys, tmp_path):
    out_file = tmp_path / "which_part.svg"
    assert hrc(capsys, "dialogue", "draw", ROOT / "data/dialogues_examples/which_part.yaml", "--out", out_file)[0] == 0
    svg = out_file.read_text()
    for text in (">pink<", ">either<", "pink: \"the pink one\"", "repeat (\"say that again\"",
                 "waits 5 s, then asks again, up to 2 times"):
        assert text in svg, text


def test_draw_refuses_an_unknown_format_and_writes_nothing(capsys, tmp_path):
    code, _, err = hrc(capsys, "dialogue", "draw", "missed", "--out", tmp_path / "missed.jpg")
    assert code == 2 and "give a file name ending in .png or .svg" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("issue, obj, wavs, resolution", [
    ("missed", "blue_leg", ["yes_us_150.wav"], "robot_retry"),
    ("missed", "blue_leg", ["no_us_150.wav", "yes_us_150.wav"], "human_finish"),
    ("missed", "blue_leg", ["no_us_150.wav", "no_gb_175.wav"], "robot_retry"),
    ("dropped", "pink_bar", ["banana_gb_150.wav", "yes_us_150.wav"], "robot_retry"),
    ("unreachable", "purple_top", ["yes_us_150.wav"], "robot_finish"),
    ("unreachable", "purple_top", ["no_us_150.wav", "yes_us_150.wav"], "human_finish"),
    ("positioning", "yellow_bar", [], "collab_finish"),
])
def test_run_json_follows_the_issue_examples(capsys, issue, obj, wavs, resolution):
    argv = ["dialogue", "run", issue, "--object", obj, "--json"] + (["--answers", answers(*wavs)] if wavs else [])
    code, out, _ = hrc(capsys, *argv)
    assert code == 0
    result = json.loads(out)
    assert (result["issue"], result["object"], result["resolution"]) == (issue, obj, resolution)
    for turn in result["turns"]:
        assert {"robot", "heard", "confidence"} <= set(turn)
        assert ("end_of_speech_to_decision_ms" in turn) == (turn["heard"] not in (None, "no_speech"))
        assert turn.get("decoded", "x") != ""             # no empty decoded '' fields
    assert len([t for t in result["turns"] if t["heard"]]) == len(wavs)


def test_run_text_prints_the_conversation(capsys):
    code, out, _ = hrc(capsys, "dialogue", "run", "dropped", "--object", "pink_bar", "--text-only",
                       "--answers", answers("banana_gb_150.wav", "yes_us_150.wav"))
    lines = out.splitlines()
    assert code == 0 and lines[0] == "robot: I dropped the pink bar. Should I try again?"
    assert lines[1].startswith("human: not_understood") and lines[2].startswith("robot: Sorry, I did not understand.")
    assert lines[-1] == "resolution: robot_retry"


def test_run_record_keeps_the_prompts(capsys, tmp_path):
    code, out, _ = hrc(capsys, "dialogue", "run", "unreachable", "--object", "purple_top", "--json",
                       "--record", tmp_path, "--answers", answers("yes_us_150.wav"))
    assert code == 0
    recorded = [w for t in json.loads(out)["turns"] for w in t["robot_wavs"]]
    assert sorted(recorded) == sorted(str(p) for p in tmp_path.glob("prompt_*.wav")) and len(recorded) == 2


@pytest.mark.parametrize("argv, message", [
    (["run", "missed", "--object", "green_leg", "--answers", "no/such.wav"], "--answers: no/such.wav: no such WAV file"),
    (["run", "melted", "--object", "green_leg"], "no dialogue for issue 'melted'"),
    (["run", "missed", "--object", "green_leg"], "it asks questions, so give the human's answers (--answers"),
    (["run", "missed", "--object", "table", "--answers", "a.wav"], "--object table: not a part of the scene"),
    (["run", "missed", "--object", "green_leg", "--voice", "vulcan_x", "--answers", str(ROOT / "audio_fixtures/yes_us_150.wav")], "unknown TTS voice 'vulcan_x'"),
    (["run", "missed", "--object", "green_leg", "--mic", "--device", "no_such_mic"], "no_such_mic"),
    (["list", "--dialogues", "no/such/dir"], "no/such/dir: no such dialogue folder"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = hrc(capsys, "dialogue", *argv)
    assert code == 2 and message in err and err.count("\n") == 1


def test_a_non_wav_answer_is_refused(capsys, tmp_path):
    fake = tmp_path / "answer.wav"
    fake.write_text("not audio")
    code, _, err = hrc(capsys, "dialogue", "run", "missed", "--object", "green_leg", "--answers", fake)
    assert code == 2 and "answer.wav" in err


def test_voices_lists_english_voices(capsys):
    code, out, _ = hrc(capsys, "dialogue", "voices", "--lang", "en")
    assert code == 0 and "gmw/en-us" in out and all(line.startswith("en") for line in out.splitlines())


def test_the_installed_command_runs_from_a_shell():
    done = subprocess.run([sys.executable, "-m", "hrc.cli", "dialogue", "run", "missed", "--object", "green_leg",
                           "--json", "--answers", answers("yes_us_150.wav")], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["resolution"] == "robot_retry"


def test_a_prompt_that_cannot_be_rendered_is_one_line_and_exit_1(capsys, tmp_path, monkeypatch):
    fake = tmp_path / "bin" / "espeak-ng"            # stands in for an espeak-ng that fails
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho 'espeak-ng: out of memory' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}:{os.environ['PATH']}")
    assert main(["dialogue", "run", "positioning", "--object", "yellow_bar"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("hrc: the dialogue failed: espeak-ng could not render")



def test_intents_shows_the_shipped_intents_and_refuses_a_bad_file_in_one_line(capsys, tmp_path):
    code, out, _ = hrc(capsys, "dialogue", "intents")
    assert code == 0 and "intents.yaml: ok: 4 intents" in out and "  yes: yes, yeah" in out
    bad = tmp_path / "intents.yaml"
    bad.write_text("intents:\n  yes: [yes]\n  no: [no, yes]\n  repeat: [what]\n  wait: [wait]\n")
    code, out, err = hrc(capsys, "dialogue", "intents", bad)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and f"{bad}:3: intents.no[1]: phrase 'yes' is also a phrase of intent 'yes'" in err
