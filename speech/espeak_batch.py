"""Many espeak-ng takes in one go: the library (libespeak-ng) driven in a fresh process of its own.

Starting the ``espeak-ng`` program once per take costs a process start
each, which on a loaded machine was 150 ms a take (thousands of takes at
calibration).  In-process the library renders a word in about 20 ms, but
it keeps state from one utterance to the next (a take spoken twice in a
row differs by a few samples), so the batch runs in a fresh child process:
the same list of takes always comes back as the same samples, whatever ran
before in the caller.  The child reads the takes as JSON on stdin and
writes each take's int16 samples, preceded by their count, on stdout.
"""

from __future__ import annotations

import ctypes
import json
import subprocess
import sys

import numpy as np

LIBRARY = "libespeak-ng.so.1"
AUDIO_OUTPUT_SYNCHRONOUS, ESPEAK_RATE, ESPEAK_PITCH, ENDPAUSE = 2, 1, 3, 0x1000
TIMEOUT_S_PER_TAKE = 2.0


def render_batch(takes: list[tuple[str, str, int, int]]) -> list[tuple[np.ndarray, int]]:
    """(text, voice, rate, pitch) each -> (int16 samples, sample rate), rendered in order in a fresh process."""
    if not takes:
        return []
    payload = json.dumps([list(t) for t in takes]).encode()
    done = subprocess.run([sys.executable, "-m", __spec__.name if __spec__ else "speech.espeak_batch"],
                          input=payload, capture_output=True, timeout=30 + TIMEOUT_S_PER_TAKE * len(takes))
    if done.returncode != 0:
        raise RuntimeError(done.stderr.decode(errors="replace").strip().splitlines()[-1] if done.stderr else
                           f"espeak-ng batch exited with {done.returncode}")
    blob, out, at = done.stdout, [], 0
    for _ in takes:
        rate, n = (int(v) for v in np.frombuffer(blob[at:at + 8], dtype="<i4"))
        at += 8
        out.append((np.frombuffer(blob[at:at + 2 * n], dtype="<i2").copy(), rate))
        at += 2 * n
    return out


def _serve() -> None:
    lib = ctypes.CDLL(LIBRARY)
    chunks: list[np.ndarray] = []

    @ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.c_void_p)
    def collect(wav, n, _events):
        if wav and n > 0:
            chunks.append(np.ctypeslib.as_array(wav, shape=(n,)).copy())
        return 0

    rate = lib.espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, None, 0)
    if rate <= 0:
        raise SystemExit("espeak-ng: the library would not start; run ./scripts/install.sh")
    lib.espeak_SetSynthCallback(collect)
    out = sys.stdout.buffer
    for text, voice, wpm, pitch in json.loads(sys.stdin.buffer.read()):
        if lib.espeak_SetVoiceByName(voice.encode()) != 0:
            raise SystemExit(f"espeak-ng has no voice {voice!r}; list voices with 'espeak-ng --voices=en'")
        lib.espeak_SetParameter(ESPEAK_RATE, int(wpm), 0)
        lib.espeak_SetParameter(ESPEAK_PITCH, int(pitch), 0)
        chunks.clear()
        data = text.encode()
        lib.espeak_Synth(data, len(data) + 1, 0, 0, 0, ENDPAUSE, None, None)
        pcm = np.concatenate(chunks).astype("<i2") if chunks else np.zeros(0, dtype="<i2")
        out.write(np.array([rate, len(pcm)], dtype="<i4").tobytes() + pcm.tobytes())
    out.flush()


if __name__ == "__main__":
    _serve()
