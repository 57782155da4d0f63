"""The dialogue manager as a bus node: issues in on `dialogue`, resolutions out."""

from pathlib import Path

import pytest

from transport.bus import InProcessBus
from transport.clock import SimClock
from architecture.messages import DIALOGUE_TOPIC, Issue
from dialogue.answers import NO_SPEECH, Answer
from speech.asr import YesNoRecognizer
from dialogue.config import DialogueLibrary
from speech.listener import ReplayListener
from dialogue.manager import TURN_TOPIC, WARNING_TOPIC, DialogueManager
from speech.tts import PromptFailed, TtsSpeaker
from tests.test_dialogue_machine import FakeSpeaker

FIXTURES = Path(__file__).resolve().parent.parent / "audio_fixtures"

# The paper's section 4.1 scenario: (node, issue, object, step, answers, resolution)
SCENARIO = [
    ("pick_pink_bar", "dropped", "pink_bar", 5, ["no_us_150.wav", "yes_gb_175.wav"], "human_finish"),
    ("pick_yellow_bar", "dropped", "yellow_bar", 4, ["yes_us_150.wav"], "robot_retry"),
    ("pick_yellow_bar", "positioning", "yellow_bar", 5, [], "collab_finish"),
    ("pick_blue_leg", "missed", "blue_leg", 3, ["yeah_us_150.wav"], "robot_retry"),
    ("pick_blue_leg", "positioning", "blue_leg", 5, [], "collab_finish"),
    ("pick_purple_top", "unreachable", "purple_top", 0, ["yes_f3_130.wav"], "robot_finish"),
]


class FakeSilence:
    def listen(self, context=None):
        return Answer(NO_SPEECH, 1.0, audio_s=6.0)


class FakeBrokenMicrophone:
    def listen(self, context=None):
        raise OSError("input device vanished")


def publish_issue(bus, node, issue, obj, step=1):
    bus.publish(DIALOGUE_TOPIC, Issue(issue, obj, step, issue != "positioning", node).to_payload())
    bus.spin()


def test_the_papers_scenario_over_the_bus_with_real_audio(tmp_path):
    clock = SimClock()
    bus = InProcessBus(clock)
    wavs = [FIXTURES / w for *_, answers, _ in SCENARIO for w in answers]
    with YesNoRecognizer() as recognizer:
        manager = DialogueManager(bus, DialogueLibrary(), TtsSpeaker(out_dir=tmp_path), ReplayListener(wavs, recognizer=recognizer), clock)
        for node, issue, obj, step, _, _ in SCENARIO:
            publish_issue(bus, node, issue, obj, step)
    resolutions = [(m.topic, m.payload["resolution"], m.payload["issue"], m.payload["object"]) for m in bus.on("*/resolution")]
    assert resolutions == [(f"{node}/resolution", res, issue, obj) for node, issue, obj, _, _, res in SCENARIO]
    assert len(manager.sessions) == len(SCENARIO) and manager.warnings == []
    assert clock.now > 20  # the conversation took simulated time: prompts and answers
    turns = bus.on(TURN_TOPIC)
    assert {"node", "issue", "object", "robot", "heard", "confidence"} <= set(turns[0].payload)
    assert [t.payload["heard"] for t in turns if t.payload["node"] == "pick_pink_bar"] == ["no", "yes", None]


def test_each_turn_is_published_before_the_resolution():
    bus = InProcessBus()
    DialogueManager(bus, DialogueLibrary(), FakeSpeaker(), FakeSilence())
    publish_issue(bus, "pick_x", "missed", "green_leg")
    topics = [m.topic for m in bus.messages]
    assert topics[0] == DIALOGUE_TOPIC and topics[-1] == "pick_x/resolution"
    assert topics[1:-1] == [TURN_TOPIC] * 4  # three unanswered questions and the closing words
    assert bus.messages[-1].payload["resolution"] == "robot_retry"


def test_an_issue_with_no_dialogue_speaks_nothing_resolves_and_warns():
    bus = InProcessBus()
    speaker = FakeSpeaker()
    manager = DialogueManager(bus, DialogueLibrary(), speaker, FakeSilence())
    publish_issue(bus, "pick_x", "overheated", "green_leg")
    assert speaker.said == []
    assert bus.on("pick_x/resolution")[0].payload["resolution"] == "robot_retry"
    assert "no dialogue for issue 'overheated'" in manager.warnings[0]
    assert [m.payload["warning"] for m in bus.on(WARNING_TOPIC)] == manager.warnings  # the report reads it there


def test_a_broken_listener_frees_the_node_with_the_fallback_and_is_a_failure():
    bus = InProcessBus()
    manager = DialogueManager(bus, DialogueLibrary(), FakeSpeaker(), FakeBrokenMicrophone())
    publish_issue(bus, "pick_x", "unreachable", "orange_top")
    assert bus.on("pick_x/resolution")[0].payload["resolution"] == "robot_retry"
    assert manager.warnings == [] and "input device vanished" in manager.failures[0]


class FakeFailingSpeaker:
    """A speaker whose prompt cannot be rendered (what a killed espeak-ng raises)."""

    def say(self, text):
        raise PromptFailed("espeak-ng did not render 'I missed' within 10 s; killed it")


def test_a_failed_prompt_is_a_failed_dialogue_not_a_silent_fallback():
    bus = InProcessBus()
    manager = DialogueManager(bus, DialogueLibrary(), FakeFailingSpeaker(), FakeSilence())
    publish_issue(bus, "pick_x", "missed", "blue_leg")
    assert bus.on("pick_x/resolution")[0].payload["resolution"] == "robot_retry"  # the arm is freed all the same
    assert manager.failures == ["pick_x: dialogue 'missed' for blue_leg failed (espeak-ng did not render 'I missed' "
                                "within 10 s; killed it); resolved robot_retry"]
    assert manager.sessions[0]["failed"].startswith("dialogue 'missed' for blue_leg failed")


def test_a_new_fault_type_from_an_extra_folder_runs_on_the_bus(tmp_path):
    (tmp_path / "wrong_part.yaml").write_text(
        "issue: wrong_part\ninitial: ask\nretry: {fallback: done}\n"
        "states:\n  ask: {say: 'Is the {part} wrong?'}\n  done: {say: 'I will swap it.', resolution: robot_retry}\n"
        "  keep: {say: 'I keep it.', resolution: robot_finish}\n"
        "transitions:\n  - {trigger: yes, source: ask, dest: done}\n  - {trigger: no, source: ask, dest: keep}\n"
    )
    bus = InProcessBus()
    speaker = FakeSpeaker()
    with YesNoRecognizer() as recognizer:
        DialogueManager(bus, DialogueLibrary([tmp_path]), speaker, ReplayListener([FIXTURES / "no_us_150.wav"], recognizer=recognizer))
        publish_issue(bus, "pick_x", "wrong_part", "red_block")
    assert speaker.said[0] == "Is the red block wrong?"
    assert bus.on("pick_x/resolution")[0].payload["resolution"] == "robot_finish"


@pytest.mark.parametrize("issue", ["missed", "positioning"])
def test_sessions_keep_a_transcript(issue):
    bus = InProcessBus()
    manager = DialogueManager(bus, DialogueLibrary(), FakeSpeaker(), FakeSilence())
    publish_issue(bus, "pick_x", issue, "green_leg", step=3)
    session = manager.sessions[0]
    assert session["node"] == "pick_x" and session["step"] == 3 and session["issue"] == issue
    assert session["turns"][0]["robot"].startswith(("I missed the green leg", "The green leg needs"))
