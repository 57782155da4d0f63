"""YesNoRecognizer on real decodes: words, rejection, the watchdog, the baseline.

Most of these are about the PocketSphinx machinery (its workers, features
and watchdog), so they ask for that recogniser by name; the default
(speech-embedding) recogniser has tests of its own at the end.
"""

from pathlib import Path

import numpy as np
import pytest

from dialogue.answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES
from speech.asr import DEFAULT_RECOGNISER, Calibration, YesNoRecognizer, loudest_frame_dbfs
from speech.audio_source import read_wav


FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"


@pytest.fixture(scope="module")
def recognizer():
    with YesNoRecognizer(recogniser="pocketsphinx") as r:
        yield r


def test_decodes_yes_and_no_with_confidence_and_timings(recognizer):
    yes = recognizer.decode(read_wav(FIXTURES / "yes_us_150.wav"))
    no = recognizer.decode(read_wav(FIXTURES / "no_us_150.wav"))
    assert (yes.word, no.word) == (YES, NO)
    assert yes.confidence > 0.5 and no.confidence > 0.5
    assert yes.timings["decode_ms"] > 0 and yes.timings["recognise_ms"] >= yes.timings["decode_ms"]


def test_same_clip_decodes_the_same_after_a_different_history(recognizer):
    clip = read_wav(FIXTURES / "nope_f2_140.wav")
    first = recognizer.decode(clip)
    for other in ("maybe_us_150.wav", "yes_us_150_snr20.wav", "hello_gb_160.wav"):
        recognizer.decode(read_wav(FIXTURES / other))
    again = recognizer.decode(clip)
    assert (again.word, again.timings["features"]) == (first.word, first.timings["features"])


def test_quiet_audio_is_no_speech_without_decoding(recognizer):
    quiet = np.random.default_rng(1).normal(0, 30, 16000).astype(np.int16)
    assert loudest_frame_dbfs(quiet) < recognizer.calibration.energy_gate_dbfs
    answer = recognizer.decode(quiet)
    assert answer.word == NO_SPEECH and answer.timings["rejected_by"] == "energy"


def test_loud_noise_is_not_an_answer(recognizer):
    noise = np.random.default_rng(2).normal(0, 3000, 16000).astype(np.int16)
    assert recognizer.decode(noise).word in (NOT_UNDERSTOOD, NO_SPEECH)


def test_plain_grammar_cannot_reject_another_word():
    with YesNoRecognizer(grammar="plain") as plain:
        answer = plain.decode(read_wav(FIXTURES / "purple_f3_140.wav"))
    assert answer.word in (YES, NO)


def test_a_hung_decode_answers_not_understood_and_the_next_one_works():
    with YesNoRecognizer(timeout_s=0.5, recogniser="pocketsphinx") as r:
        assert r.worker.request(("stall", 30.0)) is None
        assert r.worker.restarts == 1
        assert r.decode(read_wav(FIXTURES / "yes_us_150.wav")).word == YES


def test_watchdog_turns_a_stalled_worker_into_not_understood():
    with YesNoRecognizer(timeout_s=0.5, recogniser="pocketsphinx") as r:
        r.worker.timeout_s = 0.0                 # no decode can answer in no time
        answer = r.decode(read_wav(FIXTURES / "yes_us_150.wav"))
    assert answer.word == NOT_UNDERSTOOD and answer.timings["rejected_by"] == "watchdog"


def test_unknown_grammar_is_refused():
    with pytest.raises(ValueError, match="grammar"):
        YesNoRecognizer(grammar="yes|no|maybe")


def test_calibration_round_trips_through_its_file(tmp_path):
    cal = Calibration.load()
    cal.save(tmp_path / "cal.yaml")
    again = Calibration.load(tmp_path / "cal.yaml")
    assert again == cal
    assert not list(tmp_path.glob("*.part"))


def test_two_worker_decode_gives_the_features_calibration_saw(recognizer):
    """Calibration decodes conditioned clips in-process with both searches; answers use two workers."""
    from speech.asr import condition
    from speech.asr_decoder import DecoderCore

    core = DecoderCore(recognizer.calibration)
    for name in ("nope_f2_140.wav", "table_us_160.wav", "yes_gb_175.wav"):
        pcm = read_wav(FIXTURES / name)
        live = recognizer.decode(pcm).timings["features"]
        offline = core.analyse(condition(pcm).tobytes(), "rejecting")["features"]
        assert {k: round(v, 3) for k, v in offline.items()} == {k: v for k, v in live.items() if k != "level"}


@pytest.fixture(scope="module")
def default():
    with YesNoRecognizer() as r:
        yield r


def test_the_default_recogniser_is_the_embedding_model_with_no_decoder_process(default):
    assert default.recogniser == DEFAULT_RECOGNISER == "embedding"
    assert default.worker is None and default.helper is None
    answer = default.decode(read_wav(FIXTURES / "no_gb_175.wav"))
    assert answer.word == NO and answer.timings["model"]["class"] == NO
    assert answer.confidence >= default.intent_model.threshold
    assert answer.confidence == pytest.approx(answer.timings["model"]["probability"], abs=1e-3)


@pytest.mark.xfail(strict=True, reason="known #15 defect, measured: the phrase model takes espeak-ng's 'banana' for 'no' "
                   "(it does so with or without the word model); see the README's speech-to-intent figures")
def test_another_word_is_rejected_by_the_other_class(default):
    answer = default.decode(read_wav(FIXTURES / "banana_gb_150.wav"))
    assert answer.word == NOT_UNDERSTOOD and answer.timings["rejected_by"] in ("other", "confidence")


def test_the_embedding_decodes_a_clip_the_same_after_a_different_history(default):
    clip = read_wav(FIXTURES / "nope_f2_140.wav")
    first = default.decode(clip)
    for other in ("maybe_us_150.wav", "yes_us_150_snr20.wav"):
        default.decode(read_wav(FIXTURES / other))
    assert default.decode(clip).timings["model"] == first.timings["model"]


def test_fused_hears_with_both_models():
    with YesNoRecognizer(recogniser="fused") as fused:
        assert fused.worker is not None and fused.embedding is not None
        yes = fused.decode(read_wav(FIXTURES / "yes_gb_175.wav"))
        other = fused.decode(read_wav(FIXTURES / "table_us_160.wav"))
    assert yes.word == YES and yes.timings["pocketsphinx"]["word"] == YES
    assert other.word == NOT_UNDERSTOOD


@pytest.mark.parametrize("grammar, recogniser, match", [("plain", "embedding", "cannot go with"),
                                                        ("rejecting", "whisper", "expected one of")])
def test_impossible_recognisers_are_refused(grammar, recogniser, match):
    with pytest.raises(ValueError, match=match):
        YesNoRecognizer(grammar=grammar, recogniser=recogniser)


def test_every_recogniser_has_a_model_in_the_shipped_calibration():
    calibration = Calibration.load().check()
    model, threshold = calibration.answer_model("fused")
    assert model.classes == ["yes", "no", "other"] and 1 / 3 < threshold < 1
    intents = calibration.intent_model()
    assert {"yes", "no", "repeat", "wait"} <= set(intents.intents) and 0 < intents.threshold < 1
