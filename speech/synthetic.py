"""Speech made by text-to-speech engines, for learning intents and for judging the recogniser.

A :class:`Take` is one phrase in one voice at one rate and pitch.  The
voices are espeak-ng's own English ones (no MBROLA files), each with or
without one of its voice variants (``en-us+f3``), and, as voices from
elsewhere that nothing learns from, flite's (``flite:slt``).  A take can
be put in a room: convolved with a seeded synthetic impulse response (a
direct path, then noise under an exponential decay, as a small room's
reverberation looks), and given a quiet noise floor.  Everything is drawn
from generators seeded by the take itself, so the same take is always the
same samples, whatever else is rendered beside it.
"""

from __future__ import annotations

import hashlib
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kit.errors import InputError
from .audio_source import SAMPLE_RATE, _riff_pcm, read_wav, resample

FLITE_PREFIX = "flite:"
#: espeak-ng voice variants a take may use (``voice+variant``); "" is the voice as it is
VARIANTS = ("", "m1", "m2", "m3", "m4", "m5", "m6", "m7", "f1", "f2", "f3", "f4", "f5", "klatt", "klatt2",
            "klatt3", "klatt4", "croak", "grandma", "grandpa", "Andy", "Annie", "linda", "steph", "iven", "max")
RATES = (120, 140, 160, 175, 190, 210)
PITCHES = (30, 40, 50, 60, 70)
RENDER_TIMEOUT_S = 20.0
#: reverberation times (s) and the noise floor (dB under the speech's power) a take in a room gets
RT60_RANGE_S = (0.1, 0.6)
FLOOR_DB_RANGE = (30.0, 50.0)
LEAD_S = 0.25
FLITE_THREADS = 4


@dataclass(frozen=True)
class Take:
    text: str
    voice: str              # an espeak-ng voice ("en-us", "en-us+f3") or a flite one ("flite:slt")
    rate: int = 175         # words per minute (espeak-ng only)
    pitch: int = 50         # 0-99 (espeak-ng only)

    def seed(self, purpose: str = "") -> int:
        key = f"{purpose}|{self.text}|{self.voice}|{self.rate}|{self.pitch}".encode()
        return int.from_bytes(hashlib.sha256(key).digest()[:8], "little")

    @property
    def base_voice(self) -> str:
        """The voice without its variant: what a held-out voice split groups by."""
        return self.voice.split("+", 1)[0]


@lru_cache(maxsize=1)
def espeak_voices() -> tuple[str, ...]:
    """espeak-ng's own English voices by file name (``en``, ``en-GB-scotland``, ``en-US``), MBROLA ones left out."""
    try:
        listing = subprocess.run(["espeak-ng", "--voices=en"], capture_output=True, text=True, check=True,
                                 timeout=RENDER_TIMEOUT_S).stdout.splitlines()
    except (OSError, subprocess.SubprocessError) as err:
        raise InputError(f"espeak-ng: cannot list voices ({err}); run ./scripts/install.sh") from None
    voices = set()
    for line in listing[1:]:
        fields = line.split()
        if len(fields) >= 5 and not fields[4].startswith("mb/") and fields[1] != "variant":
            voices.add(fields[4].rsplit("/", 1)[-1])     # the voice file's name: the program and the library take it
    return tuple(sorted(voices))


@lru_cache(maxsize=1)
def flite_voices() -> tuple[str, ...]:
    """flite's built-in voices as ``flite:NAME``; none if flite is not installed."""
    try:
        out = subprocess.run(["flite", "-lv"], capture_output=True, text=True, timeout=RENDER_TIMEOUT_S).stdout
    except (OSError, subprocess.SubprocessError):
        return ()
    names = out.split(":", 1)[-1].split()
    return tuple(FLITE_PREFIX + n for n in names if n != "awb_time")


def render(take: Take) -> np.ndarray:
    """The take as 16 kHz int16 samples, exactly as the engine speaks it."""
    if take.voice.startswith(FLITE_PREFIX):
        return _flite(take)
    command = ["espeak-ng", "-v", take.voice, "-s", str(take.rate), "-p", str(take.pitch), "--stdout", take.text]
    try:
        blob = subprocess.run(command, capture_output=True, check=True, timeout=RENDER_TIMEOUT_S).stdout
        _, _, rate, data = _riff_pcm(_sized(blob))
    except (OSError, subprocess.SubprocessError, ValueError) as err:
        raise InputError(f"espeak-ng could not say {take.text!r} in voice {take.voice!r} ({err}); "
                         "list voices with 'espeak-ng --voices=en'") from None
    return resample(np.frombuffer(data, dtype="<i2"), rate)


def _sized(blob: bytes) -> bytes:
    """espeak-ng streams its WAV to stdout with placeholder sizes: fill them in from the bytes received."""
    if len(blob) < 44 or blob[:4] != b"RIFF":
        raise ValueError("no WAV on espeak-ng's output")
    data_at = blob.find(b"data", 12)
    if data_at < 0:
        raise ValueError("no data chunk")
    data_len = len(blob) - data_at - 8
    data_len -= data_len % 2
    return (b"RIFF" + (data_at + data_len).to_bytes(4, "little") + blob[8:data_at + 4]
            + data_len.to_bytes(4, "little") + blob[data_at + 8:data_at + 8 + data_len])


def _flite(take: Take) -> np.ndarray:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory(prefix="hrc-flite-") as folder:
        out = Path(folder) / "take.wav"
        try:
            subprocess.run(["flite", "-voice", take.voice[len(FLITE_PREFIX):], "-t", take.text, "-o", str(out)],
                           capture_output=True, check=True, timeout=RENDER_TIMEOUT_S)
        except (OSError, subprocess.SubprocessError) as err:
            raise InputError(f"flite could not say {take.text!r} in voice {take.voice!r} ({err}); "
                             "run ./scripts/install.sh (it installs flite)") from None
        return read_wav(out)


def in_room(pcm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The samples as heard across a room: reverberation, a lead and a tail, and a quiet noise floor."""
    x = np.asarray(pcm, dtype=np.float64)
    x = np.convolve(x, impulse_response(rng))[: len(x) + int(0.3 * SAMPLE_RATE)]
    lead = np.zeros(int(LEAD_S * SAMPLE_RATE))
    x = np.concatenate([lead, x, lead])
    floor_db = float(rng.uniform(*FLOOR_DB_RANGE))
    speech_power = float(np.mean(x ** 2)) + 1e-9
    x = x + rng.standard_normal(len(x)) * np.sqrt(speech_power / 10 ** (floor_db / 10))
    peak = np.abs(x).max()
    if peak > 0:
        x = x * (float(rng.uniform(0.2, 0.8)) * 32767 / peak)
    return np.clip(np.round(x), -32768, 32767).astype(np.int16)


def impulse_response(rng: np.random.Generator) -> np.ndarray:
    """A seeded synthetic room: the direct path, then noise decaying by 60 dB over a random RT60."""
    rt60 = float(rng.uniform(*RT60_RANGE_S))
    n = int(rt60 * SAMPLE_RATE)
    t = np.arange(n) / SAMPLE_RATE
    tail = rng.standard_normal(n) * np.exp(-6.9078 * t / rt60) * float(rng.uniform(0.05, 0.3))
    tail[: int(0.002 * SAMPLE_RATE)] = 0.0           # the first reflection arrives a little after the direct sound
    tail[0] = 1.0
    return tail / np.sqrt(np.sum(tail ** 2))


def spoken(take: Take, room: bool = True) -> np.ndarray:
    """The take rendered, and (by default) put in its own seeded room."""
    pcm = render(take)
    return in_room(pcm, np.random.default_rng(take.seed("room"))) if room else pcm


def spoken_all(takes: list[Take], room: bool = True) -> list[np.ndarray]:
    """Many takes, each in its own seeded room: espeak-ng's in one batch (espeak_batch.py), flite's one by one.

    The same list always gives the same samples (a take rendered alone by
    :func:`spoken` may differ from its batch twin by a few samples).
    """
    from .espeak_batch import render_batch

    batch = [t for t in takes if not t.voice.startswith(FLITE_PREFIX)]
    try:
        rendered = iter(render_batch([(t.text, t.voice, t.rate, t.pitch) for t in batch]))
    except (OSError, RuntimeError, subprocess.SubprocessError) as err:
        raise InputError(f"espeak-ng could not render {len(batch)} takes ({err}); run ./scripts/install.sh") from None
    others = [t for t in takes if t.voice.startswith(FLITE_PREFIX)]
    with ThreadPoolExecutor(FLITE_THREADS) as pool:          # a process each: they overlap, and each is deterministic
        flite = iter(list(pool.map(_flite, others)))
    out = []
    for take in takes:
        pcm = next(flite) if take.voice.startswith(FLITE_PREFIX) else resample(*next(rendered))
        out.append(in_room(pcm, np.random.default_rng(take.seed("room"))) if room else pcm)
    return out


def takes_of(text: str, voices: tuple[str, ...], per_voice: int, purpose: str = "") -> list[Take]:
    """``per_voice`` takes of ``text`` in each voice: each a seeded variant, rate and pitch.

    The first take of a voice is the voice as it is at its usual rate; the
    others draw from VARIANTS, RATES and PITCHES (espeak-ng voices only).
    """
    takes = []
    for voice in voices:
        if voice.startswith(FLITE_PREFIX):
            takes.append(Take(text, voice))
            continue
        rng = np.random.default_rng(Take(text, voice).seed("takes" + purpose))
        for i in range(per_voice):
            if i == 0:
                takes.append(Take(text, voice, 175, 50))
                continue
            variant = VARIANTS[int(rng.integers(len(VARIANTS)))]
            takes.append(Take(text, f"{voice}+{variant}" if variant else voice, int(rng.choice(RATES)),
                              int(rng.choice(PITCHES))))
    return takes
