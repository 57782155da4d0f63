"""The robot's voice: espeak-ng, each prompt rendered to a WAV.

Every prompt becomes a file in ``out_dir`` (the run's record) and its
length is how long the robot speaks in simulated time.  Live, the file is
played on the speaker while the microphone is muted (the listener supplies
``mute``) so that the robot does not answer itself.  Text-only mode prints
the prompt and estimates its length from the word count.

A prompt is rendered by the ``espeak-ng`` program, not by pyttsx3's
``runAndWait``: that returns before espeak's own thread has written the
WAV often enough to matter (the first prompt of a process was missing in 13
of 40 ``hrc dialogue run`` calls on a loaded 2-core machine) and cannot be
interrupted.  A child process has written its file when it exits, always
writes the same bytes for the same text, voice and rate, and is killed
after ``RENDER_TIMEOUT_S``.  A prompt that cannot be rendered or played
raises :class:`PromptFailed`, which the dialogue manager reports as a
failed dialogue.  pyttsx3 still lists the voices (its ids are espeak-ng's
voice files, which the program takes with ``-v``).

Waits, each bounded: the render (``RENDER_TIMEOUT_S``, then the process is
killed) and live playback (the prompt's length plus ``PLAY_MARGIN_S``, then
playback is stopped).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import subprocess
import sys
import tempfile
import time
import wave
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, ContextManager, TextIO

import numpy as np

from kit.errors import InputError
from dialogue.answers import SpeechFailed, Utterance

#: espeak-ng's default, words per minute
DEFAULT_RATE = 200
_PAUSE_S = 0.3
#: a prompt renders in ~30 ms; a render still running after this has hung
RENDER_TIMEOUT_S = 10.0
#: live playback may take this much longer than the prompt before it counts as stuck
PLAY_MARGIN_S = 2.0
_PLAY_POLL_S = 0.02


class TtsError(InputError):
    """A voice, rate or audio device the robot cannot speak with."""


class PromptFailed(SpeechFailed):
    """A prompt that was not rendered or not played to its end."""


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
                self._print(text)       # spoken aloud, and shown: a person may not catch every word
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
        final = self._reserve_prompt_path()
        partial = final.with_name(f".{final.stem}.part.wav")
        try:
            render_wav(text, partial, self.voice.id if self.voice else None, self.rate or DEFAULT_RATE)
            os.replace(partial, final)
        except BaseException:
            partial.unlink(missing_ok=True)
            final.unlink(missing_ok=True)    # the reserved name: no empty prompt left in the record
            raise
        return Utterance(text, str(final), wav_duration(final))

    def _reserve_prompt_path(self) -> Path:
        """prompt_001.wav, prompt_002.wav, ...: the next free number, claimed by an exclusive create.

        Never over an earlier run's record in the same folder, nor over the
        prompt of another process writing into it at the same time (two
        ``--record DIR`` sharing a folder): a number another process has
        just taken fails the create and the next is tried.
        """
        taken = [int(p.stem[7:]) for p in self.out_dir.glob("prompt_*.wav") if p.stem[7:].isdigit()]
        number = max(taken, default=0) + 1
        while True:
            path = self.out_dir / f"prompt_{number:03d}.wav"
            try:
                os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
                return path
            except FileExistsError:
                number += 1

    def play(self, wav_path: str) -> None:
        """Play one rendered prompt on the speaker, the microphone muted meanwhile.

        Bounded: a device that takes more than the prompt's length plus
        ``PLAY_MARGIN_S`` is stopped and the prompt counts as failed.
        """
        from .microphone import AlsaMessages

        AlsaMessages.install()       # ALSA's underrun lines are counted, not printed between the prompts
        import sounddevice

        with wave.open(wav_path, "rb") as wav:
            rate = wav.getframerate()
            samples = np.frombuffer(wav.readframes(wav.getnframes()), dtype=np.int16)
        name = self.device if self.device is not None else "the default output"
        muted = self.mute() if self.mute else contextlib.nullcontext()
        try:
            with muted:
                sounddevice.play(samples, rate, device=self.device)
                bound_s = len(samples) / rate + PLAY_MARGIN_S
                if not _playback_ends(sounddevice, bound_s):
                    sounddevice.stop()
                    raise PromptFailed(f"audio output {name} did not finish playing {Path(wav_path).name} "
                                       f"within {bound_s:.1f} s; stopped it")
        except (sounddevice.PortAudioError, ValueError) as err:
            raise TtsError(
                f"audio output device {name} cannot play ({err}); choose one with --device (see 'python -m sounddevice')"
            ) from None


def _playback_ends(sounddevice, bound_s: float) -> bool:
    """Whether the stream ``sounddevice.play`` started finishes within ``bound_s`` wall seconds
    (sounddevice's own ``wait`` has no timeout)."""
    deadline = time.monotonic() + bound_s
    while sounddevice.get_stream().active:
        if time.monotonic() > deadline:
            return False
        time.sleep(_PLAY_POLL_S)
    return True


def render_wav(text: str, path: Path, voice: str | None, rate_wpm: int, timeout_s: float | None = None) -> None:
    """Speak ``text`` into the WAV ``path`` with the espeak-ng program, within ``timeout_s``
    (``RENDER_TIMEOUT_S`` by default)."""
    timeout_s = RENDER_TIMEOUT_S if timeout_s is None else timeout_s
    command = ["espeak-ng", "-s", str(int(rate_wpm)), "-w", str(path), "--stdin"]
    if voice:
        command[1:1] = ["-v", voice]
    try:
        done = subprocess.run(command, input=text, capture_output=True, text=True, timeout=timeout_s)
    except FileNotFoundError:
        raise TtsError("espeak-ng is not installed; run ./scripts/install.sh (it installs espeak-ng)") from None
    except subprocess.TimeoutExpired:
        raise PromptFailed(f"espeak-ng did not render {text[:40]!r} within {timeout_s:.0f} s; killed it") from None
    if done.returncode != 0 or not _has_audio(path):
        reason = (done.stderr.strip().splitlines() or [f"exit {done.returncode}, no audio written"])[-1]
        raise PromptFailed(f"espeak-ng could not render {text[:40]!r}: {reason[:160]}")


def _has_audio(path: Path) -> bool:
    try:
        with wave.open(str(path), "rb") as wav:
            return wav.getnframes() > 0
    except (OSError, EOFError, wave.Error):
        return False
