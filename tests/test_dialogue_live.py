"""A spoken dialogue on a real audio path: the PulseAudio null sink is the room.

The robot's prompts are played into the sink through sounddevice while its
microphone (the sink's monitor) is muted; the human's answers are fixture
WAVs played into the same sink with paplay.  Runs in real time (~10 s).
"""

import subprocess
from pathlib import Path

import pytest

from dialogue.config import DialogueLibrary
from speech.listener import MicrophoneListener
from dialogue.machine import run_dialogue
from speech.tts import TtsSpeaker

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "audio_fixtures"
pytestmark = [pytest.mark.live_audio, pytest.mark.slow]


class AnswersPlayedIntoTheRoom:
    """A person answering: each listen() plays the next WAV into the sink while the microphone listens."""

    def __init__(self, microphone, wavs):
        self.microphone = microphone
        self.wavs = list(wavs)

    def listen(self, context=None):
        player = subprocess.Popen(["paplay", str(FIXTURES / self.wavs.pop(0))]) if self.wavs else None
        try:
            return self.microphone.listen(context)
        finally:
            if player:
                player.wait(timeout=10)


def test_a_live_dialogue_through_the_null_sink(null_sink, tmp_path):
    with MicrophoneListener(device=null_sink).open() as microphone:
        speaker = TtsSpeaker(rate=260, live=True, device=null_sink, mute=microphone.muted, out_dir=tmp_path)
        human = AnswersPlayedIntoTheRoom(microphone, ["no_us_150.wav", "yes_us_150.wav"])
        result = run_dialogue(DialogueLibrary().require("unreachable"), "purple_top", speaker, human)
        dropped = microphone.source.dropped_frames
    assert [t.heard for t in result.turns] == ["no", "yes", None]
    assert result.resolution == "human_finish"
    spoken_s = sum(u.duration_s for u in speaker.utterances)
    # the microphone dropped (did not hear) the robot while it spoke: most of the prompts' frames
    assert dropped * 0.03 > 0.6 * spoken_s
