"""The espeak-ng fixtures: manifest complete, files as described, regenerable."""

import wave
from pathlib import Path

import yaml

from speech.audio_source import read_wav

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"
MANIFEST = yaml.safe_load((FIXTURES / "manifest.yaml").read_text())["clips"]


def test_manifest_lists_every_wav_and_only_those():
    listed = {c["file"] for c in MANIFEST}
    assert listed == {p.name for p in FIXTURES.glob("*.wav")}


def test_manifest_entries_have_the_documented_fields():
    for clip in MANIFEST:
        assert set(clip) == {"file", "says", "text", "voice", "rate", "noise"}
        assert clip["says"] in {"yes", "no", "other", "silence"}


def test_every_answer_kind_is_covered_by_several_voices():
    for says in ("yes", "no", "other"):
        voices = {c["voice"] for c in MANIFEST if c["says"] == says}
        assert len(voices) >= 3, says
    assert any(c["says"] == "silence" for c in MANIFEST)
    assert any(c["noise"] not in ("none",) and c["says"] in ("yes", "no") for c in MANIFEST)


def test_fixtures_are_16khz_mono_16bit_and_small():
    total = 0
    for clip in MANIFEST:
        with wave.open(str(FIXTURES / clip["file"])) as wav:
            assert (wav.getframerate(), wav.getnchannels(), wav.getsampwidth()) == (16000, 1, 2)
            assert wav.getnframes() / 16000 < 3.0
        total += (FIXTURES / clip["file"]).stat().st_size
    assert total < 3_000_000


def test_generator_reproduces_a_clip_exactly(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("fixture_generate", FIXTURES / "generate.py")
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)
    stem, says, text, voice, rate, noise = generate.CLIPS[0]
    pcm = generate.build_clip(stem, text, voice, rate, noise, tmp_path)
    assert (pcm == read_wav(FIXTURES / f"{stem}.wav")).all()
