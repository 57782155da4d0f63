"""The robot's voice: pyttsx3 on espeak-ng, each prompt rendered to a WAV.

Every prompt becomes a file in ``out_dir`` (the run's record) and its
length is how long the robot speaks in simulated time.  Live, the file is
played on the speaker while the microphone is muted (the listener supplies
``mute``) so that the robot does not answer itself.  Text-only mode prints
the prompt and estimates its length from the word count.

Pitfalls handled here: pyttsx3's espeak driver prints "Audio saved to ..."
on stdout (it would corrupt ``--json``), sets voices by name or language
but silently ignores an unknown one or an espeak identifier such as
``gmw/en-us``, applies a rate change late unless espeak is synchronised
first, and never returns from ``runAndWait`` on empty text.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import sys
import tempfile
import wave
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, ContextManager, TextIO

import numpy as np

from architecture.errors import InputError
from dialogue.answers import Utterance

#: pyttsx3's espeak default, words per minute
DEFAULT_RATE = 200
_PAUSE_S = 0.3


class TtsError(InputError):
    """A voice, rate or audio device the robot cannot speak with."""


@dataclass(frozen=True)
class Voice:
    id: str
    name: str
    language: str

    def matches(self, wanted: str) -> bool:
        wanted = wanted.lower()
        return wanted in (self.id.lower(), self.id.rsplit("/", 1)[-1].lower(), self.name.lower(), self.language.lower())


_ENGINE = None


def _engine():
    """One pyttsx3 engine for the process: init costs, and espeak is process-global anyway."""
    global _ENGINE
    if _ENGINE is None:
        import pyttsx3

        _ENGINE = pyttsx3.init("espeak")
        atexit.register(_release_engine)
    return _ENGINE


def _release_engine() -> None:
    """Drop the engine while modules still exist; pyttsx3's __del__ fails at interpreter teardown."""
    global _ENGINE
    _ENGINE = None


def _synchronize() -> None:
    """Let espeak apply queued voice/rate changes before the next synthesis.

    Without it a rate change often lands one prompt late (measured: a
    prompt asked at 300 wpm came out at the previous prompt's 100 wpm).
    """
    from pyttsx3.drivers import _espeak

    _espeak.Synchronize()


def list_voices() -> list[Voice]:
    return [Voice(v.id, v.name, (v.languages or [""])[0]) for v in _engine().getProperty("voices")]


def find_voice(wanted: str) -> Voice:
    for voice in list_voices():
        if voice.matches(wanted):
            return voice
    raise TtsError(f"unknown TTS voice {wanted!r}; list the voices with 'hrc dialogue voices' (use an id, name or language, e.g. en-us)")


def estimate_duration(text: str, rate_wpm: int = DEFAULT_RATE) -> float:
    """Seconds to say ``text`` at ``rate_wpm``, plus the pause espeak adds at the end."""
    return len(text.split()) * 60.0 / rate_wpm + _PAUSE_S if text.strip() else 0.0


def wav_duration(path: str | Path) -> float:
    with wave.open(str(path), "rb") as wav:
        return wav.getnframes() / float(wav.getframerate())


class TtsSpeaker:
    """Implements dialogue.answers.Speaker with espeak-ng through pyttsx3."""

    def __init__(
        self,
        voice: str | None = None,
        rate: int | None = None,
        out_dir: str | Path | None = None,
        live: bool = False,
        text_only: bool = False,
        device: str | int | None = None,
        mute: Callable[[], ContextManager] | None = None,
        stream: TextIO | None = None,
    ) -> None:
        if rate is not None and not 40 <= int(rate) <= 500:
            raise TtsError(f"TTS rate {rate} is out of range; give words per minute between 40 and 500")
        self.rate = int(rate) if rate is not None else None
        self.voice = find_voice(voice) if voice else None
        self.live = live
        self.text_only = text_only
        self.device = device
        self.mute = mute
        self.stream = stream
        self.out_dir = Path(out_dir) if out_dir else None   # a temp folder on first render
        self.utterances: list[Utterance] = []

    def say(self, text: str) -> Utterance:
        if self.text_only:
            utterance = self._print(text)
        else:
            utterance = self._render(text)
            if self.live and utterance.wav_path:
                self.play(utterance.wav_path)
        self.utterances.append(utterance)
        return utterance

    def _print(self, text: str) -> Utterance:
        print(f"robot: {text}", file=self.stream or sys.stdout, flush=True)
        return Utterance(text, None, estimate_duration(text, self.rate or DEFAULT_RATE))

    def _render(self, text: str) -> Utterance:
        if not text.strip():
            return Utterance(text, None, 0.0)
        if self.out_dir is None:
            self.out_dir = Path(tempfile.mkdtemp(prefix="hrc-tts-"))
        self.out_dir.mkdir(parents=True, exist_ok=True)
        final = self._next_prompt_path()
        partial = final.with_name(f".{final.stem}.part.wav")
        engine = _engine()
        if self.voice:
            engine.setProperty("voice", self.voice.name)
        engine.setProperty("rate", self.rate or DEFAULT_RATE)
        _synchronize()
        with contextlib.redirect_stdout(io.StringIO()):
            engine.save_to_file(text, str(partial))
            engine.runAndWait()
        os.replace(partial, final)
        return Utterance(text, str(final), wav_duration(final))

    def _next_prompt_path(self) -> Path:
        """prompt_001.wav, prompt_002.wav, ...: never over an earlier run's record in the same folder."""
        taken = [int(p.stem[7:]) for p in self.out_dir.glob("prompt_*.wav") if p.stem[7:].isdigit()]
        return self.out_dir / f"prompt_{max(taken, default=0) + 1:03d}.wav"

    def play(self, wav_path: str) -> None:
        """Play one rendered prompt on the speaker, the microphone muted meanwhile."""
        import sounddevice

        with wave.open(wav_path, "rb") as wav:
            rate = wav.getframerate()
            samples = np.frombuffer(wav.readframes(wav.getnframes()), dtype=np.int16)
        muted = self.mute() if self.mute else contextlib.nullcontext()
        try:
            with muted:
                sounddevice.play(samples, rate, device=self.device, blocking=True)
        except (sounddevice.PortAudioError, ValueError) as err:
            name = self.device if self.device is not None else "the default output"
            raise TtsError(
                f"audio output device {name} cannot play ({err}); choose one with --device (see 'python -m sounddevice')"
            ) from None
