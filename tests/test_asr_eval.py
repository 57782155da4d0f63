"""hrc asr eval / decode / calibrate on a small clip folder built from the fixtures."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from speech.asr_calibration import choose_threshold, fit_logistic, rates
from speech.asr_eval import CALIBRATION, REPORT, labelled_clips, part_of, speaker_of, summarise
from hrc.cli import main

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"


@pytest.fixture(scope="module")
def clip_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("clips")
    layout = {"yes": ["yes_us_150", "yeah_us_150", "yes_f3_130"], "no": ["no_us_150", "nope_us_150", "no_f3_130"],
              "oov": ["maybe_us_150", "purple_f3_140", "later_us_150"], "silence": ["silence_2s"]}
    for folder, stems in layout.items():
        (root / folder).mkdir()
        for stem in stems:
            shutil.copy(FIXTURES / f"{stem}.wav", root / folder / f"{stem}.wav")
    return root


def test_eval_json_has_the_figures_and_a_confusion_table(clip_dir, capsys):
    assert main(["asr", "eval", str(clip_dir), "--json"]) == 0
    out = capsys.readouterr()
    report = json.loads(out.out)
    assert {"accuracy", "false_accept", "ms_per_clip", "folders", "confusion"} <= set(report)
    assert report["clips"] == 10 and report["folders"]["yes"]["clips"] == 3
    assert report["accuracy"] == 1.0 and report["false_accept"] == 0.0
    assert report["confusion"]["silence"]["no_speech"] == 1
    assert "10/10 clips" in out.err                   # progress goes to stderr


def test_plain_grammar_accepts_what_the_rejecting_one_refuses(clip_dir, capsys):
    assert main(["asr", "eval", str(clip_dir), "--json", "--grammar", "plain"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["false_accept_by_folder"]["oov"] == 1.0


def test_eval_text_output_prints_the_table(clip_dir, capsys):
    assert main(["asr", "eval", str(clip_dir)]) == 0
    out = capsys.readouterr().out
    assert "accuracy" in out and "not_understood" in out and out.count("\n") >= 6


@pytest.mark.parametrize("make", [lambda p: p / "missing", lambda p: p])
def test_a_bad_clip_folder_is_one_line_and_exit_2(tmp_path, capsys, make):
    assert main(["asr", "eval", str(make(tmp_path))]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "yes/" in err


@pytest.mark.parametrize("recogniser", ["embedding", "fused", "pocketsphinx"])
def test_each_recogniser_is_chosen_by_name_and_named_in_the_figures(clip_dir, capsys, recogniser):
    assert main(["asr", "eval", str(clip_dir), "--json", "--recogniser", recogniser]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["recogniser"] == recogniser and report["grammar"] == "rejecting"
    assert report["accuracy"] >= 5 / 6 and report["false_accept"] <= 1 / 4


def test_the_default_recogniser_is_named_in_the_figures(clip_dir, capsys):
    assert main(["asr", "eval", str(clip_dir), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["recogniser"] == "embedding"


def test_the_plain_grammar_with_the_embedding_recogniser_is_one_line_and_exit_2(capsys):
    argv = ["asr", "decode", str(FIXTURES / "no_us_150.wav"), "--grammar", "plain", "--recogniser", "embedding"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--recogniser" in err and "plain" in err


def test_decode_keeps_its_line_format_with_a_recogniser(capsys):
    assert main(["asr", "decode", str(FIXTURES / "yes_gb_175.wav"), "--recogniser", "pocketsphinx"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{FIXTURES / 'yes_gb_175.wav'}: yes (confidence ")
    assert line.endswith(" ms; context yes_no: yes, no, repeat, wait)")


def test_decode_prints_each_file(capsys):
    assert main(["asr", "decode", str(FIXTURES / "no_us_150.wav")]) == 0
    assert "no_us_150.wav: no" in capsys.readouterr().out


def test_decode_of_a_missing_file_is_exit_2(tmp_path, capsys):
    assert main(["asr", "decode", str(tmp_path / "nope.wav")]) == 2
    assert "no such answer file" in capsys.readouterr().err


def test_speakers_never_straddle_the_split():
    a = Path("yes/0a7c2a8d_nohash_0.wav")
    b = Path("oov/left_0a7c2a8d_nohash_3.wav")
    assert speaker_of(a) == speaker_of(b) == "0a7c2a8d"
    assert part_of(a) == part_of(b)
    parts = {part_of(Path(f"yes/{i:08x}_nohash_0.wav")) for i in range(0, 40 * 7919, 7919)}
    assert parts == {CALIBRATION, REPORT}


def test_labelled_clips_keeps_only_the_asked_part(clip_dir):
    everything = labelled_clips(clip_dir)
    halves = [labelled_clips(clip_dir, p) for p in (CALIBRATION, REPORT)]
    total = sum(len(v) for v in everything.values())
    assert sum(len(v) for h in halves for v in h.values()) == total


def test_summary_counts_answers_and_false_accepts():
    from collections import Counter
    confusion = {"yes": Counter(yes=9, no=1), "no": Counter(no=10), "oov": Counter(no=1, not_understood=3)}
    s = summarise(confusion, 0.24, 24)
    assert s["accuracy"] == 0.95 and s["false_accept"] == 0.25 and s["ms_per_clip"] == 10.0


def test_logistic_fit_separates_and_threshold_respects_the_target():
    rng = np.random.default_rng(0)
    x = np.r_[rng.normal(2, 1, (200, 2)), rng.normal(-2, 1, (200, 2))]
    y = np.r_[np.ones(200), np.zeros(200)]
    w, b = fit_logistic(x, y)
    p = 1 / (1 + np.exp(-(x @ w + b)))
    assert ((p > 0.5) == (y == 1)).mean() > 0.95
    rows = [{"folder": "yes" if t else "oov", "word": "yes"} for t in y]
    threshold = choose_threshold(rows, list(p), 0.02)
    assert rates(rows, list(p), threshold)[1] <= 0.02


@pytest.mark.parametrize("text", ["features: [\n", "features: [word_ascore, level]\nmodels: {}\n"])
def test_a_bad_calibration_file_is_one_line_and_exit_2(tmp_path, capsys, text):
    bad = tmp_path / "cal.yaml"
    bad.write_text(text)
    assert main(["asr", "decode", str(FIXTURES / "yes_us_150.wav"), "--calibration", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cal.yaml" in err


def test_calibrate_writes_a_calibration_that_eval_can_use(clip_dir, tmp_path, capsys):
    out = tmp_path / "mine.yaml"
    assert main(["asr", "calibrate", str(clip_dir), "--out", str(out), "--no-adapt", "--quick"]) == 0
    assert json.loads(capsys.readouterr().out)["written"] == str(out)
    assert main(["asr", "eval", str(clip_dir), "--json", "--calibration", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["clips"] == 10


def test_calibrate_is_deterministic_and_learns_every_recogniser(clip_dir, tmp_path, capsys):
    first, second = tmp_path / "a.yaml", tmp_path / "b.yaml"
    for out in (first, second):
        assert main(["asr", "calibrate", str(clip_dir), "--out", str(out), "--no-adapt", "--quick"]) == 0
    out = capsys.readouterr().out
    summary, _ = json.JSONDecoder().raw_decode(out[out.rindex('{\n  "written"'):])    # the second run's summary
    assert summary["fused"]["rows"] > summary["pocketsphinx"]["clips"]          # noisy copies were learned from too
    assert first.read_bytes() == second.read_bytes()
    from speech.asr_params import Calibration
    calibration = Calibration.load(first).check()
    assert {"yes", "no", "repeat", "wait"} <= set(calibration.intent_model().intents)
    assert calibration.answer_model("fused")[0].mean.shape == (98,)


def test_calibrate_refuses_to_adapt_on_too_few_words(clip_dir, tmp_path, capsys):
    out = tmp_path / "mine.yaml"
    assert main(["asr", "calibrate", str(clip_dir), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "labelled words" in err and "--no-adapt" in err
    assert not out.exists()


def test_one_unreadable_clip_is_named_and_left_out_the_rest_is_scored(clip_dir, tmp_path, capsys):
    clips = tmp_path / "clips"
    shutil.copytree(clip_dir, clips)
    (clips / "yes" / "broken.wav").write_bytes(b"")
    assert main(["asr", "eval", str(clips), "--json"]) == 1  # figures over fewer clips than given: not a clean 0
    out = capsys.readouterr()
    report = json.loads(out.out)
    assert report["clips"] == 10 and report["accuracy"] == 1.0 and report["folders"]["yes"]["clips"] == 3
    assert report["unreadable"] == [f"{clips / 'yes' / 'broken.wav'}: not a readable WAV file (the file is empty); "
                                    "give a 16-bit PCM WAV"]
    assert f"hrc: skipped {clips / 'yes' / 'broken.wav'}: not a readable WAV file" in out.err


def test_a_part_that_leaves_out_a_whole_answer_class_is_refused(tmp_path, capsys):
    names = (f"speaker{i}.wav" for i in range(100))
    report_only = [n for n in names if part_of(Path(n)) == REPORT][:2]
    for folder in ("yes", "no"):
        (tmp_path / folder).mkdir()
    shutil.copy(FIXTURES / "yes_us_150.wav", tmp_path / "yes" / report_only[0])       # yes: report speakers only
    shutil.copy(FIXTURES / "no_us_150.wav", tmp_path / "no" / report_only[1])
    calibration_speaker = next(f"other{i}.wav" for i in range(100) if part_of(Path(f"other{i}.wav")) == CALIBRATION)
    shutil.copy(FIXTURES / "no_gb_175.wav", tmp_path / "no" / calibration_speaker)
    assert main(["asr", "eval", str(tmp_path), "--part", "calibration"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the calibration part has no clips in yes/" in err
