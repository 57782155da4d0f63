"""Regenerate the WAV answers in this folder and their manifest.yaml.

    .venv/bin/python audio_fixtures/generate.py [--check]

espeak-ng speaks each answer; it is resampled to 16 kHz mono and framed
by low-level room noise (0.4 s before, 0.8 s after) so that the endpointer
sees a real start and end of speech, as it would at a microphone.  All
noise is seeded by the file name, so the same espeak-ng gives the same
files.  ``--check`` regenerates into a temporary folder and reports the
files whose audio differs (a different espeak-ng build can).

Synthetic voices are recognised worse than people: these files are for
flow tests (dialogue, replay, live path), not for judging accuracy.
"""

from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tempfile
import wave
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from speech.audio_source import SAMPLE_RATE, read_wav, write_wav  # noqa: E402

ROOM_NOISE_DBFS = -60.0
LEAD_S, TAIL_S = 0.4, 0.8

# (file stem, says, text, voice, words per minute, noise: none or SNR in dB)
CLIPS = [
    ("yes_us_150", "yes", "yes", "en-us", 150, "none"),
    ("yes_gb_175", "yes", "yes", "en-gb", 175, "none"),
    ("yes_f3_130", "yes", "yes", "en-us+f3", 130, "none"),
    ("yes_m3_190", "yes", "yes", "en-gb-x-rp+m3", 190, "none"),
    ("yeah_us_150", "yes", "yeah", "en-us", 150, "none"),
    ("yeah_f2_140", "yes", "yeah", "en-gb+f2", 140, "none"),
    ("yes_us_150_snr20", "yes", "yes", "en-us", 150, "20"),
    ("no_us_150", "no", "no", "en-us", 150, "none"),
    ("no_gb_175", "no", "no", "en-gb", 175, "none"),
    ("no_f3_130", "no", "no", "en-us+f3", 130, "none"),
    ("no_m3_190", "no", "no", "en-gb-x-rp+m3", 190, "none"),
    ("nope_us_150", "no", "nope", "en-us", 150, "none"),
    ("nope_f2_140", "no", "nope", "en-gb+f2", 140, "none"),
    ("no_us_150_snr20", "no", "no", "en-us", 150, "20"),
    ("maybe_us_150", "other", "maybe", "en-us", 150, "none"),
    ("hello_gb_160", "other", "hello", "en-gb", 160, "none"),
    ("purple_f3_140", "other", "purple", "en-us+f3", 140, "none"),
    ("later_us_150", "other", "later", "en-us", 150, "none"),
    ("banana_gb_150", "other", "banana", "en-gb", 150, "none"),
    ("table_us_160", "other", "table", "en-us", 160, "none"),
    ("silence_2s", "silence", "", "", 0, "none"),
    ("silence_room_-45", "silence", "", "", 0, "room-45"),
]


def seed_of(stem: str) -> int:
    return int.from_bytes(hashlib.sha256(stem.encode()).digest()[:4], "little")


def speak(text: str, voice: str, rate: int, workdir: Path) -> np.ndarray:
    out = workdir / "speech.wav"
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(rate), "-w", str(out), text], check=True)
    return read_wav(out).astype(np.float64)


def noise(n: int, dbfs: float, rng: np.random.Generator) -> np.ndarray:
    return rng.normal(0.0, 32768.0 * 10 ** (dbfs / 20), n)


def build_clip(stem: str, text: str, voice: str, rate: int, noise_kind: str, workdir: Path) -> np.ndarray:
    rng = np.random.default_rng(seed_of(stem))
    if not text:
        level = float(noise_kind.removeprefix("room")) if noise_kind.startswith("room") else ROOM_NOISE_DBFS
        return _to_int16(noise(int(2.0 * SAMPLE_RATE), level, rng))
    speech = speak(text, voice, rate, workdir)
    lead, tail = int(LEAD_S * SAMPLE_RATE), int(TAIL_S * SAMPLE_RATE)
    clip = np.concatenate([np.zeros(lead), speech, np.zeros(tail)])
    if noise_kind == "none":
        clip += noise(len(clip), ROOM_NOISE_DBFS, rng)
    else:
        speech_rms = np.sqrt(np.mean(speech[np.abs(speech) > 100] ** 2))
        clip += rng.normal(0.0, speech_rms / 10 ** (float(noise_kind) / 20), len(clip))
    return _to_int16(clip)


def _to_int16(x: np.ndarray) -> np.ndarray:
    return np.clip(np.round(x), -32768, 32767).astype(np.int16)


def manifest_text(entries: list[dict]) -> str:
    import yaml

    header = ("# What each fixture WAV says.  says: yes | no | other | silence.\n"
              "# Regenerate with: .venv/bin/python audio_fixtures/generate.py\n")
    return header + yaml.safe_dump({"clips": entries}, sort_keys=False)


def generate(target: Path) -> list[dict]:
    entries = []
    with tempfile.TemporaryDirectory() as work:
        for stem, says, text, voice, rate, noise_kind in CLIPS:
            pcm = build_clip(stem, text, voice, rate, noise_kind, Path(work))
            write_wav(target / f"{stem}.wav", pcm)
            entries.append({"file": f"{stem}.wav", "says": says, "text": text, "voice": voice or "none",
                            "rate": rate, "noise": noise_kind})
    tmp = target / "manifest.yaml.part"
    tmp.write_text(manifest_text(entries))
    tmp.replace(target / "manifest.yaml")
    return entries


def _samples(path: Path) -> bytes:
    with wave.open(str(path), "rb") as wav:
        return wav.readframes(wav.getnframes())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="regenerate elsewhere and compare")
    args = parser.parse_args(argv)
    if not args.check:
        entries = generate(HERE)
        print(f"wrote {len(entries)} clips and manifest.yaml to {HERE}")
        return 0
    with tempfile.TemporaryDirectory() as other:
        entries = generate(Path(other))
        differ = [e["file"] for e in entries if _samples(Path(other) / e["file"]) != _samples(HERE / e["file"])]
    print("all fixtures reproduce exactly" if not differ else f"differ: {', '.join(differ)}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
