"""`hrc talk` without a microphone: what it imports before it listens, and how it reports an answer."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dialogue.answers import Answer

ROOT = Path(__file__).resolve().parent.parent


def test_hrc_talk_imports_only_its_own_command():
    """Importing every command (the simulator, OpenCV, Zenoh) took seconds before talk could listen.

    Red if hrc.cli.main builds the whole parser again for one command.
    """
    probe = ("import sys; from hrc.cli import build_parser; build_parser('talk'); "
             "print(sorted(m for m in ('cv2', 'pybullet', 'zenoh', 'architecture.loader') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.stdout.strip() == "[]", done.stderr


@pytest.mark.parametrize("answer, json_expected, text_expected", [
    (Answer("no", 0.9, heard="no", latency_ms=42.0, timings={"speech_end_s": 1.2}),
     {"heard": "no", "decoded": "no", "end_of_speech_to_decision_ms": 42.0}, "decided 42 ms after the end of speech"),
    (Answer("no_speech", 1.0, timings={"rejected_by": "no_speech_in_time", "waited_s": 6.0}),
     {"heard": "no_speech"}, "no speech within 6 s"),
    (Answer("no_speech", 1.0, latency_ms=1.0, timings={"rejected_by": "energy", "speech_end_s": 0.4}),
     {"heard": "no_speech"}, "too quiet to be speech (energy)"),
])
def test_hrc_talk_names_its_delay_and_prints_no_empty_fields(answer, json_expected, text_expected):
    from hrc.commands.talk import answer_line

    data = json.loads(answer_line("Q?", answer, as_json=True))
    assert {k: v for k, v in data.items() if k not in ("question", "confidence")} == json_expected
    text = answer_line("Q?", answer, as_json=False)
    assert text_expected in text and "''" not in text
