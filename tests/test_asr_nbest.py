"""The competitor N-best margin: how far the answer is from the best other hypothesis."""

from pathlib import Path

import numpy as np

from speech.asr import YesNoRecognizer, condition
from speech.asr_decoder import COMPETITOR_PART, REJECTING, DecoderCore, nbest_features
from speech.asr_params import Calibration
from speech.audio_source import read_wav

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"


def test_margin_is_positive_when_the_answer_leads_and_negative_when_it_trails():
    leads = nbest_features("no", [("nope", -1000.0), ("go", -1300.0)], frames=100)
    trails = nbest_features("no", [("knop", -1000.0), ("no", -1050.0)], frames=100)
    assert leads == {"nbest_margin": 3.0, "nbest_has": 1.0}
    assert trails == {"nbest_margin": -0.5, "nbest_has": 1.0}


def test_a_class_missing_from_the_list_counts_below_its_last_entry_and_is_clipped():
    missing = nbest_features("yes", [("go", -1000.0), ("dough", -1200.0)], frames=100)
    assert missing == {"nbest_margin": -3.0, "nbest_has": 0.0}
    assert nbest_features("yes", [("go", -1000.0)], frames=10)["nbest_margin"] == -5.0
    assert nbest_features("yes", [], frames=50) == {"nbest_margin": 0.0, "nbest_has": 0.0}


def test_the_spoken_answer_is_in_the_competitor_list_and_the_other_is_not_closer():
    # Synthetic voices often lose to an odd dictionary word ("yest", "note"):
    # the spoken answer is still in the list, which is what the margin sees.
    core = DecoderCore(Calibration.load(), COMPETITOR_PART)
    for name, word, other in (("yes_us_150.wav", "yes", "no"), ("no_gb_175.wav", "no", "yes"),
                              ("nope_f2_140.wav", "no", "yes")):
        result = core.analyse(read_wav(FIXTURES / name).tobytes(), REJECTING)
        spoken = nbest_features(word, result["nbest"], result["competitor_frames"])
        assert spoken["nbest_has"] == 1.0, name
        assert spoken["nbest_margin"] >= nbest_features(other, result["nbest"], result["competitor_frames"])["nbest_margin"]


def test_the_recogniser_decides_with_the_margin():
    calibration = Calibration.load()
    assert {"nbest_margin", "nbest_has"} <= set(calibration.features)
    with YesNoRecognizer(recogniser="pocketsphinx") as recognizer:
        answer = recognizer.decode(read_wav(FIXTURES / "no_us_150.wav"))
    assert answer.word == "no" and answer.timings["features"]["nbest_has"] == 1.0
    conditioned = condition(read_wav(FIXTURES / "no_us_150.wav"))        # as the recogniser conditions what it hears
    in_process = DecoderCore(calibration).analyse(conditioned.tobytes(), REJECTING)
    assert np.isclose(answer.timings["features"]["nbest_margin"], in_process["features"]["nbest_margin"], atol=1e-3)
