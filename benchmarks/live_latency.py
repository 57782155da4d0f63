"""End of speech -> decision over the live audio path (PulseAudio null sink).

Each yes/no fixture is played into a private null sink with paplay while a
MicrophoneListener on device ``pulse`` listens, as in a real exchange.
Two latencies per answer:

* ``decision_ms``: from the moment the endpointer knew speech had ended to
  the recogniser's answer (decoding, the worker round trip);
* ``after_speech_ms``: from the end of speech itself (the VAD's speech end,
  in stream time; frames arrive in real time) to the answer, which adds
  the endpointer's wait for enough non-speech to be sure.

Goal: p90 of after_speech_ms under 300 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "audio_fixtures"
ROUNDS = 2
SINK = f"hrc_latency_{os.getpid()}"          # a room of its own: no one else's TTS in it


def _pulse_up() -> bool:
    try:
        return subprocess.run(["pactl", "info"], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _ensure_sink() -> bool:
    """Start the null sink if needed; True if this benchmark started it."""
    if _pulse_up():
        return False
    subprocess.run([str(ROOT / "scripts" / "null_sink.sh"), "start"], capture_output=True, timeout=30)
    if not _pulse_up():
        raise RuntimeError("no PulseAudio server and scripts/null_sink.sh start failed")
    return True


def listen_rounds(rounds: int = ROUNDS) -> dict:
    """Play every yes/no fixture into the private sink and time each answer (main() sets the sink up)."""
    from speech.listener import MicrophoneListener

    clips = [c for c in yaml.safe_load((FIXTURES / "manifest.yaml").read_text())["clips"] if c["says"] in ("yes", "no")]
    decision, after_speech, right = [], [], 0
    with MicrophoneListener(device="pulse") as listener:
        listener.open()
        for _ in range(rounds):
            for clip in clips:
                player = subprocess.Popen(["paplay", f"--device={SINK}", str(FIXTURES / clip["file"])])
                answer = listener.listen()
                player.wait(10)
                right += answer.word == clip["says"]
                if "speech_end_s" in answer.timings:
                    decision.append(answer.latency_ms)
                    waited = answer.audio_s - answer.timings["speech_end_s"]
                    after_speech.append(1000 * waited + answer.latency_ms)
    return {
        "answers": len(clips) * rounds,
        "heard_right": right,
        "decision_ms": _stats(decision),
        "after_speech_ms": _stats(after_speech),
        "goal_p90_after_speech_ms": 300,
    }


def _stats(values: list[float]) -> dict:
    if not values:
        return {}
    v = np.array(values)
    return {"n": len(v), "p50": round(float(np.percentile(v, 50)), 1), "p90": round(float(np.percentile(v, 90)), 1),
            "max": round(float(v.max()), 1)}


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(prog="python -m benchmarks live_latency", description=__doc__.splitlines()[0]).parse_args(argv or [])
    import sounddevice

    try:
        started = _ensure_sink()
    except RuntimeError as err:
        print(f"live_latency: skipped: {err}")
        return
    module = subprocess.run(["pactl", "load-module", "module-null-sink", f"sink_name={SINK}"],
                            capture_output=True, text=True, timeout=10).stdout.strip()
    os.environ["PULSE_SOURCE"] = f"{SINK}.monitor"
    sounddevice._terminate()                   # see the pulse device if the sink just started
    sounddevice._initialize()
    try:
        figures = listen_rounds()
    finally:
        os.environ.pop("PULSE_SOURCE", None)
        subprocess.run(["pactl", "unload-module", module], capture_output=True, timeout=10)
        if started:
            subprocess.run([str(ROOT / "scripts" / "null_sink.sh"), "stop"], capture_output=True, timeout=30)
    d, a = figures["decision_ms"], figures["after_speech_ms"]
    print(f"live path, {figures['answers']} answers, {figures['heard_right']} heard right")
    print(f"  end of speech known -> decision: p50 {d.get('p50')} ms, p90 {d.get('p90')} ms, max {d.get('max')} ms")
    print(f"  end of speech -> decision:       p50 {a.get('p50')} ms, p90 {a.get('p90')} ms, max {a.get('max')} ms "
          f"(goal p90 < 300 ms)")
    print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
