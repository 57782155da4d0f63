"""The speech-embedding model, how audio is made ready for it, and the yes / no / other model."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from kit.errors import InputError
from speech import embedding
from speech.asr_params import Calibration
from speech.audio_source import read_wav
from speech.embedding import EMBEDDING_SIZE, Preparation, SpeechEmbedding, model_path
from speech.softmax import SoftmaxModel

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "audio_fixtures"


@pytest.fixture(scope="module")
def model():
    return SpeechEmbedding()


def test_the_model_is_read_from_the_installed_package_not_the_repository():
    path = model_path()
    assert path.name == "speech-embedding.onnx" and "site-packages" in str(path) and path.stat().st_size > 2_000_000
    copies = [p for p in ROOT.rglob("*") if p.suffix in (".onnx", ".tflite", ".pb")
              and not {".venv", ".git"} & set(p.relative_to(ROOT).parts)]
    assert copies == []


def test_torch_stays_out_of_the_environment():
    """local-wake is installed without its dependencies, which would pull in torch."""
    assert importlib.util.find_spec("torch") is None
    assert importlib.util.find_spec("librosa") is None


def test_a_missing_model_package_is_one_line_naming_it_and_the_fix(monkeypatch):
    monkeypatch.setattr(embedding, "MODEL_PACKAGE", "no_such_package_here")
    with pytest.raises(InputError, match="local-wake.*install.sh"):
        model_path()


def test_a_corrupt_model_file_is_one_line(tmp_path):
    bad = tmp_path / "speech-embedding.onnx"
    bad.write_bytes(b"not a model")
    with pytest.raises(InputError, match="speech-embedding.onnx: not a loadable ONNX model"):
        SpeechEmbedding(path=bad)


def test_one_embedding_per_80_ms_of_padded_audio(model):
    frames = model.frames(Preparation().prepare(read_wav(FIXTURES / "yes_us_150.wav")))
    assert frames.shape[1] == EMBEDDING_SIZE and frames.shape[0] >= 10
    assert np.isfinite(frames).all() and frames.std() > 0


def test_level_and_dc_offset_do_not_change_what_the_model_sees():
    pcm = read_wav(FIXTURES / "no_us_150.wav").astype(np.float64)
    prepared = Preparation().prepare(pcm)
    quiet_with_offset = Preparation().prepare(np.round(pcm * 0.05) + 2000)
    assert np.abs(prepared).max() == pytest.approx(0.5, abs=1e-6)
    assert len(quiet_with_offset) == len(prepared)
    assert np.corrcoef(prepared, quiet_with_offset)[0, 1] > 0.99


def test_a_long_segment_is_cut_to_its_loudest_stretch():
    prep = Preparation()
    rng = np.random.default_rng(3)
    word = read_wav(FIXTURES / "yes_gb_175.wav").astype(np.float64)
    long = np.concatenate([rng.normal(0, 300, 48000), word * 3, rng.normal(0, 300, 48000)])
    kept = prep.prepare(long)
    assert len(kept) <= int((prep.window_s + 2 * prep.pad_s) * 16000)


def test_softmax_learns_three_classes_and_round_trips_through_its_dict():
    rng = np.random.default_rng(0)
    centres = {"yes": [2, 0], "no": [-2, 0], "other": [0, 2]}
    x = np.vstack([rng.normal(c, 0.5, (40, 2)) for c in centres.values()])
    labels = [k for k in centres for _ in range(40)]
    model = SoftmaxModel.fit(x, labels, list(centres), l2=1.0)
    assert [model.decide(np.array(c))[0] for c in centres.values()] == list(centres)
    again = SoftmaxModel.from_dict(model.to_dict(), features=2)
    assert np.allclose(again.probabilities(x), model.probabilities(x), atol=1e-4)
    assert np.allclose(model.probabilities(x).sum(axis=1), 1.0)
    refit = SoftmaxModel.fit(x, labels, list(centres), l2=1.0)
    assert np.array_equal(refit.weights, model.weights)          # deterministic


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(weights=[[0.0] * 3] * 2), "do not fit"),
    (lambda d: d["mean"].__setitem__(0, float("nan")), "finite"),
    (lambda d: d.pop("scale"), "needs classes"),
])
def test_a_broken_stored_model_is_refused_with_a_reason(change, message):
    model = SoftmaxModel.fit(np.eye(3), ["yes", "no", "other"], ["yes", "no", "other"])
    data = model.to_dict()
    change(data)
    with pytest.raises(ValueError, match=message):
        SoftmaxModel.from_dict(data, features=3)


def test_a_calibration_whose_intent_model_has_the_wrong_size_is_refused():
    calibration = Calibration.load()
    calibration.intents = dict(calibration.intents, model=dict(calibration.intents["model"], shape=[5, 2]))
    with pytest.raises(ValueError, match="intents: "):
        calibration.check()
