"""The default recogniser on audio as people and programs really make it, each case decoded for real.

Every answer goes the way a scenario's answer goes: espeak-ng speaks it
into a WAV (``hrc.answers.synthesise``, raw 22,050 Hz output full of exact
digital silence), and ``ReplayListener`` endpoints and decodes it.
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest

from dialogue.answers import NO, NO_SPEECH, NOT_UNDERSTOOD, YES
from hrc.answers import synthesise
from hrc.scenario import SpokenAnswer
from speech import noise
from speech.asr import YesNoRecognizer
from speech.audio_source import SAMPLE_RATE, read_wav, resample, write_wav
from speech.listener import ReplayListener


RATES_WPM = (130, 175, 220)
ANSWERS = {"yes": YES, "no": NO}


def english_voices() -> list[str]:
    """espeak-ng's own English voices (``espeak-ng --voices=en``); MBROLA ones need voice files not installed."""
    lines = subprocess.run(["espeak-ng", "--voices=en"], capture_output=True, text=True, check=True).stdout.splitlines()
    voices = {line.split()[1] for line in lines[1:] if not line.split()[4].startswith("mb/")}
    return sorted(voices - {"variant"})


@pytest.fixture(scope="module")
def recognizer():
    with YesNoRecognizer() as r:
        yield r


@pytest.fixture(scope="module")
def spoken(tmp_path_factory):
    """text, voice, rate -> a raw espeak-ng WAV, made once per module."""
    folder = tmp_path_factory.mktemp("espeak")
    made = {}

    def speak(text: str, voice: str = "en-us", rate: int = 150) -> Path:
        key = (text, voice, rate)
        if key not in made:
            safe = f"{text}_{voice}_{rate}".replace("+", "_")
            made[key] = synthesise(SpokenAnswer(text=text, voice=voice, rate=rate), folder / f"{safe}.wav")
        return made[key]
    return speak


def heard(recognizer, path: Path) -> str:
    return ReplayListener([path], recognizer=recognizer).listen().word


def written(tmp_path: Path, name: str, pcm: np.ndarray, rate: int = SAMPLE_RATE) -> Path:
    path = tmp_path / name
    write_wav(path, pcm, rate)
    return path


@pytest.mark.parametrize("voice", ["en-us", "en-gb-scotland", "en-gb-x-gbclan", "en-029"])
@pytest.mark.parametrize("text", ["yes", "no"])
def test_raw_tts_with_exact_digital_silence_is_heard(recognizer, spoken, voice, text):
    path = spoken(text, voice)
    raw = np.frombuffer(path.read_bytes()[44:], dtype="<i2")
    assert (raw == 0).mean() > 0.2                  # the case the issue found: long runs of exact zeros
    assert heard(recognizer, path) == ANSWERS[text]


@pytest.mark.parametrize("text", ["yes", "no"])
def test_a_dc_offset_changes_nothing(recognizer, spoken, tmp_path, text):
    pcm = read_wav(spoken(text)).astype(np.int32) + 6000
    assert heard(recognizer, written(tmp_path, "dc.wav", np.clip(pcm, -32768, 32767))) == ANSWERS[text]


@pytest.mark.parametrize("rate", [8000, 16000, 22050, 44100, 48000])
@pytest.mark.parametrize("text", ["yes", "no"])
def test_answers_at_any_sample_rate(recognizer, spoken, tmp_path, rate, text):
    pcm = resample(read_wav(spoken(text, "en-gb")), SAMPLE_RATE, rate)
    assert heard(recognizer, written(tmp_path, f"{rate}.wav", pcm, rate)) == ANSWERS[text]


@pytest.mark.parametrize("text", ["yes", "no"])
def test_a_quiet_answer_at_minus_30_dbfs(recognizer, spoken, tmp_path, text):
    pcm = read_wav(spoken(text, "en-us+f3")).astype(np.float64)
    quiet = pcm * (10 ** (-30 / 20) * 32767 / np.abs(pcm).max())
    assert heard(recognizer, written(tmp_path, "quiet.wav", np.round(quiet))) == ANSWERS[text]


@pytest.mark.parametrize("text", ["yes", "no"])
def test_a_clipped_answer(recognizer, spoken, tmp_path, text):
    pcm = read_wav(spoken(text, "en-gb-x-rp")).astype(np.float64) * 12
    assert np.mean(np.abs(pcm) >= 32767) > 0.05           # really clipped
    assert heard(recognizer, written(tmp_path, "clipped.wav", np.clip(pcm, -32768, 32767))) == ANSWERS[text]


@pytest.fixture(scope="module")
def babble_sources(spoken):
    """Other people talking: sentences with no answer word in them, in eight voices."""
    lines = ["the cabinet has four legs and a top", "please pass the screwdriver over there",
             "where did you put the purple panel", "it is almost time for lunch today"]
    voices = ["en-us", "en-gb", "en-us+f2", "en-gb-x-rp", "en-029", "en-us+m3", "en-gb-scotland", "en-us+f4"]
    return [read_wav(spoken(line, voice, 160)) for line in lines for voice in voices]


BABBLE_DEFECT = pytest.mark.xfail(strict=True, reason="known #15 defect, measured: the noise goal is not met (real clips in "
                                  "babble at 12 dB 0.842); en-gb 'no' in 10 dB babble is not understood")


@pytest.mark.parametrize("text,voice,kind", [
    pytest.param(text, voice, kind, id=f"{text}-{voice}-{kind}",
                 marks=[BABBLE_DEFECT] if (text, voice, kind) == ("no", "en-gb", "babble") else [])
    for text in ("yes", "no") for voice in ("en-us", "en-gb") for kind in ("white", "babble")])
def test_answers_in_noise_at_10_db_snr(recognizer, spoken, babble_sources, tmp_path, kind, voice, text):
    pcm = read_wav(spoken(text, voice))
    pcm = np.concatenate([np.zeros(4000, np.int16), pcm, np.zeros(8000, np.int16)])
    rng = np.random.default_rng(10)
    sound = noise.white(len(pcm), rng) if kind == "white" else noise.babble(babble_sources, len(pcm), rng)
    speech_power = noise.power(read_wav(spoken(text, voice)))
    noisy = noise.mix(pcm, sound, 10.0, reference_power=speech_power)
    assert heard(recognizer, written(tmp_path, "noisy.wav", noisy)) == ANSWERS[text]


@pytest.mark.parametrize("kind", ["white", "babble"])
def test_noise_alone_is_not_an_answer(recognizer, babble_sources, tmp_path, kind):
    rng = np.random.default_rng(11)
    n = 2 * SAMPLE_RATE
    sound = noise.white(n, rng) if kind == "white" else noise.babble(babble_sources, n, rng)
    pcm = noise.mix(np.zeros(n), sound, 10.0, reference_power=3000.0 ** 2)
    assert heard(recognizer, written(tmp_path, "noise.wav", pcm)) in (NOT_UNDERSTOOD, NO_SPEECH)


@pytest.mark.parametrize("surround", ["room noise", "long silence"])
@pytest.mark.parametrize("text", ["yes", "no"])
def test_an_answer_inside_a_long_segment_is_classified_as_the_answer_alone(recognizer, spoken, surround, text):
    """The endpointed segment may be seconds long: the answer in it decides, as if it stood alone."""
    word = read_wav(spoken(text, "en-gb"))
    rng = np.random.default_rng(12)
    side = 3 * SAMPLE_RATE // 2
    if surround == "room noise":
        around = lambda: np.round(rng.normal(0, 10 ** (-50 / 20) * 32767, side)).astype(np.int16)  # noqa: E731
    else:
        around = lambda: np.zeros(side, np.int16)  # noqa: E731
    segment = np.concatenate([around(), word, around()])
    assert len(segment) > 3 * SAMPLE_RATE
    alone, inside = recognizer.decode(word), recognizer.decode(segment)
    assert inside.word == alone.word == ANSWERS[text]
    assert min(inside.confidence, alone.confidence) >= recognizer.intent_model.threshold


def test_every_english_espeak_voice_at_three_rates(recognizer, spoken):
    """The issue's target: >= 97 % of voice x rate x answer heard right, none heard as the opposite."""
    voices = english_voices()
    assert len(voices) >= 8
    results = {(v, r, t): heard(recognizer, spoken(t, v, r)) for v in voices for r in RATES_WPM for t in ANSWERS}
    wrong = {k: w for k, w in results.items() if w != ANSWERS[k[2]]}
    opposite = {k: w for k, w in wrong.items() if w in (YES, NO)}
    assert opposite == {}
    assert 1 - len(wrong) / len(results) >= 0.97, wrong


@pytest.mark.parametrize("variant", ["f1", "f2", "f3", "f4", "m1", "m2", "m3", "m4"])
def test_scenario_voice_variants_are_heard(recognizer, spoken, variant):
    """Scenarios name voices like en-us+f3 (pink bar's answer in the paper's variants)."""
    for text in ANSWERS:
        assert heard(recognizer, spoken(text, f"en-us+{variant}")) == ANSWERS[text], text
