"""MLLR adaptation with SphinxTrain: the transform is well formed, fits the clips it learned from, and ships."""

import struct
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from kit.errors import InputError
from speech import asr_adapt
from speech.asr import PLAIN, REJECTING, Calibration, YesNoRecognizer
from speech.asr_adapt import Adapter, mixture_weights_from_sendump
from speech.asr_calibration import dictionary_path
from speech.asr_decoder import ANSWER_FORMS, DecoderCore
from speech.asr_params import mllr_numbers
from speech.audio_source import read_wav

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"


def spoken_fixtures():
    clips = yaml.safe_load((FIXTURES / "manifest.yaml").read_text())["clips"]
    return [(c["file"], c["text"]) for c in clips if c["says"] != "silence" and " " not in c["text"]]


@pytest.fixture(scope="module")
def transform(tmp_path_factory):
    """One transform learned on every single-word fixture (espeak-ng voices)."""
    adapter = Adapter(tmp_path_factory.mktemp("adapt"), dictionary_path())
    kept = [f"clip{i}" for i, (name, word) in enumerate(spoken_fixtures())
            if adapter.add(f"clip{i}", read_wav(FIXTURES / name), word)]
    adapter.extract()
    return adapter.transform("fixtures", kept, min_words=len(kept))


def test_the_transform_is_one_class_of_three_streams(transform):
    numbers = mllr_numbers(transform)
    rotation = np.array(numbers[3:3 + 169]).reshape(13, 13)
    assert not np.allclose(rotation, np.eye(13), atol=1e-3)      # it moved the model


def test_the_adapted_model_fits_the_clips_it_learned_from_better(transform):
    base = replace(Calibration.load(), mllr_matrix=None)
    answers = [name for name, word in spoken_fixtures() if word in ANSWER_FORMS]

    def mean_score(calibration):
        core = DecoderCore(calibration, parts="answer")
        return np.mean([core._run("answers", read_wav(FIXTURES / name).tobytes())[1] for name in answers])

    assert mean_score(replace(base, mllr_matrix=transform)) > mean_score(base)


def test_mixture_weights_come_out_of_the_sendump(tmp_path):
    import pocketsphinx

    out = tmp_path / "mixture_weights"
    mixture_weights_from_sendump(Path(pocketsphinx.get_model_path()) / "en-us" / "en-us" / "sendump", out)
    data = out.read_bytes()
    start = data.index(b"endhdr\n") + len("endhdr\n") + 4
    senones, streams, codewords, count = struct.unpack("=IIII", data[start:start + 16])
    weights = np.frombuffer(data, dtype="<f4", offset=start + 16).reshape(senones, streams, codewords)
    assert (streams, codewords, count) == (3, 128, weights.size)
    assert np.all((weights.sum(axis=2) > 0.9) & (weights.sum(axis=2) < 1.05))   # each mixture sums to 1, less quantisation


def test_a_missing_sphinxtrain_program_is_named_with_its_package(monkeypatch, tmp_path):
    monkeypatch.setattr(asr_adapt.shutil, "which", lambda program: None)
    monkeypatch.setattr(asr_adapt, "SPHINXTRAIN_DIR", tmp_path)
    with pytest.raises(InputError, match=r"program sphinx_fe not found \(Debian package sphinxbase-utils\).*--no-adapt"):
        asr_adapt.find_tools()


def test_the_shipped_calibration_adapts_the_rejecting_recogniser_only():
    shipped = Calibration.load()
    assert shipped.mllr_matrix is not None and mllr_numbers(shipped.mllr_matrix)
    with YesNoRecognizer(REJECTING) as rejecting, YesNoRecognizer(PLAIN) as plain:
        assert rejecting.calibration.mllr_matrix == shipped.mllr_matrix
        assert plain.calibration.mllr_matrix is None             # the paper's baseline stays the paper's


def test_a_bad_transform_in_a_calibration_is_refused():
    with pytest.raises(ValueError, match="mllr_matrix"):
        replace(Calibration.load(), mllr_matrix="1\n3\n13\n1.0\n").check()


def test_a_sphinxtrain_program_that_hangs_is_killed_with_one_line(tmp_path, monkeypatch):
    adapter = Adapter(tmp_path / "adapt", dictionary_path())
    hung = tmp_path / "bw"
    hung.write_text("#!/bin/sh\nexec sleep 60\n")   # stands in for a bw that never returns
    hung.chmod(0o755)
    adapter.tools["bw"] = str(hung)
    monkeypatch.setattr(asr_adapt, "TOOL_TIMEOUT_S", 1.0)
    started = time.monotonic()
    with pytest.raises(InputError, match="calibrate: bw did not finish within 1 s and was killed"):
        adapter._run("bw", "-help")
    assert time.monotonic() - started < 5
