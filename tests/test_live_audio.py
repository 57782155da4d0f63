"""The real audio path: paplay into a PulseAudio null sink, sounddevice records its monitor.

The sink stands in for the room: what is played into it is exactly what
the robot's "microphone" (device ``pulse``) hears.  The fixture starts the
PulseAudio server (scripts/null_sink.sh) when none answers, and fails, not
skips, when it cannot: a live path that silently does not run proves
nothing.  The test then adds a null sink of its own and points the pulse
device at its monitor (PULSE_SOURCE), so that other audio played to the
shared robot_ear sink at the same time (another test's TTS) is not in
this test's room.
"""

import os
import subprocess
from pathlib import Path

import pytest

from dialogue.answers import NO, NO_SPEECH, YES
from speech.endpoint import Endpointing
from speech.listener import MicrophoneListener

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "audio_fixtures"
SINK = f"hrc_asr_test_{os.getpid()}"

pytestmark = pytest.mark.live_audio


def _pulse_answers() -> bool:
    try:
        return subprocess.run(["pactl", "info"], capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


@pytest.fixture(scope="module")
def null_sink():
    started = False
    if not _pulse_answers():
        subprocess.run([str(ROOT / "scripts" / "null_sink.sh"), "start"], capture_output=True, timeout=30)
        started = True
        if not _pulse_answers():
            pytest.fail("the PulseAudio null sink could not be started (scripts/null_sink.sh start); "
                        "install pulseaudio pulseaudio-utils libasound2-plugins")
    module = subprocess.run(["pactl", "load-module", "module-null-sink", f"sink_name={SINK}"],
                            capture_output=True, text=True, timeout=10)
    if module.returncode != 0:
        pytest.fail(f"pactl could not add a null sink: {module.stderr.strip()}")
    previous = os.environ.get("PULSE_SOURCE")
    os.environ["PULSE_SOURCE"] = f"{SINK}.monitor"
    import sounddevice

    sounddevice._terminate()                   # PortAudio lists devices once: look again now
    sounddevice._initialize()
    if not any(d["name"] == "pulse" for d in sounddevice.query_devices()):
        pytest.fail("PortAudio does not list the 'pulse' device; is libasound2-plugins installed?")
    yield SINK
    if previous is None:
        os.environ.pop("PULSE_SOURCE", None)
    else:
        os.environ["PULSE_SOURCE"] = previous
    subprocess.run(["pactl", "unload-module", module.stdout.strip()], capture_output=True, timeout=10)
    if started:
        subprocess.run([str(ROOT / "scripts" / "null_sink.sh"), "stop"], capture_output=True, timeout=30)


@pytest.fixture(scope="module")
def microphone(null_sink):
    with MicrophoneListener(device="pulse", endpointing=Endpointing(max_wait_s=4.0)) as listener:
        yield listener.open()


def play(sink: str, wav: Path) -> subprocess.Popen:
    return subprocess.Popen(["paplay", f"--device={sink}", str(wav)])


@pytest.mark.parametrize("clip, word", [("yes_us_150.wav", YES), ("no_gb_175.wav", NO)])
def test_an_answer_played_into_the_room_is_heard(null_sink, microphone, clip, word):
    player = play(null_sink, FIXTURES / clip)
    answer = microphone.listen()
    player.wait(10)
    assert answer.word == word, (answer.heard, answer.timings)
    assert answer.timings["ended_by"] == "silence"
    assert 0 < answer.latency_ms < 3000


def test_the_robot_does_not_hear_itself_while_muted(null_sink, microphone):
    """The robot "says" yes while its microphone is muted; then nobody answers."""
    with microphone.muted():
        player = play(null_sink, FIXTURES / "yes_us_150.wav")
        player.wait(10)
    dropped_before = microphone.source.dropped_frames
    quiet = MicrophoneListener(source=microphone.source, recognizer=microphone.recognizer,
                               endpointing=Endpointing(max_wait_s=1.0))
    assert quiet.listen().word == NO_SPEECH
    assert dropped_before > 20                 # the robot's own voice was dropped, not zeroed


def test_nobody_answering_ends_in_no_speech_within_the_wait(null_sink, microphone):
    quiet = MicrophoneListener(source=microphone.source, recognizer=microphone.recognizer,
                               endpointing=Endpointing(max_wait_s=1.0))
    answer = quiet.listen()
    assert answer.word == NO_SPEECH and 0.9 <= answer.audio_s <= 1.2


def test_a_missing_device_is_one_line_naming_it():
    from kit.errors import InputError

    with pytest.raises(InputError, match="no-such-device") as err:
        MicrophoneListener(device="no-such-device").open()
    assert "--device" in str(err.value) and "\n" not in str(err.value)


def test_hrc_talk_asks_and_prints_what_it_heard(null_sink, monkeypatch, capsys):
    """The human answers "no" once the question has been asked."""
    import json

    from speech import tts
    from hrc.cli import main

    players = []
    original_say = tts.TtsSpeaker.say

    def say_then_answer(self, text):
        utterance = original_say(self, text)
        players.append(play(null_sink, FIXTURES / "no_us_150.wav"))
        return utterance

    monkeypatch.setattr(tts.TtsSpeaker, "say", say_then_answer)
    assert main(["talk", "--device", "pulse", "--text-only", "--json", "--wait", "4"]) == 0
    players[0].wait(10)
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("robot: Should I do it?")
    assert json.loads(lines[-1])["heard"] == NO


def test_hrc_talk_with_a_missing_device_is_one_line_and_exit_2(capsys):
    from hrc.cli import main

    assert main(["talk", "--device", "no-such-device", "--text-only"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no-such-device" in err and "--list-devices" in err


def test_hrc_talk_lists_the_pulse_device(null_sink, capsys):
    from hrc.cli import main

    assert main(["talk", "--list-devices"]) == 0
    assert "pulse" in capsys.readouterr().out


def test_heard_answers_are_kept_as_wavs_when_asked(null_sink, microphone, tmp_path):
    from speech.audio_source import read_wav

    keeping = MicrophoneListener(source=microphone.source, recognizer=microphone.recognizer, record_dir=tmp_path)
    player = play(null_sink, FIXTURES / "nope_us_150.wav")
    answer = keeping.listen()
    player.wait(10)
    assert answer.word == NO
    assert Path(answer.wav_path) == tmp_path / "answer_001.wav"
    assert 0.3 < len(read_wav(answer.wav_path)) / 16000 < 3.0


def test_hrc_talk_hears_an_answer_given_before_the_question_is_asked(null_sink, monkeypatch, capsys):
    """No deaf seconds at start: the human says "no" while the recogniser is still loading.

    The answer is played, to its end, the moment the microphone is open and before the question.
    Red if hrc talk stops keeping the backlog (MicrophoneSource.keep_backlog) or opens the
    microphone after the recogniser: the answer would be drained and heard as no_speech.
    """
    import json

    from speech import microphone
    from hrc.cli import main

    original = microphone.MicrophoneSource.keep_backlog

    def answer_at_once(self):
        original(self)
        play(null_sink, FIXTURES / "no_us_150.wav").wait(10)

    monkeypatch.setattr(microphone.MicrophoneSource, "keep_backlog", answer_at_once)
    assert main(["talk", "--device", "pulse", "--text-only", "--json", "--wait", "3"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out.strip().splitlines()[-1])
    assert result["heard"] == NO and result["end_of_speech_to_decision_ms"] > 0
    assert "[listening: say yes / no" in captured.err and "[microphone pulse on" in captured.err
