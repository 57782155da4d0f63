"""The dialogue machines' logic, with scripted answers (the recogniser is not under test here).

The flows on real audio are in test_dialogue_flows.py; here a fake listener
makes every branch, retry limit and guard reachable cheaply.
"""

import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from transport.clock import SimClock
from dialogue.answers import ANSWER_WORDS, NO, NO_SPEECH, NOT_UNDERSTOOD, REPEAT, WAIT, YES, Answer, Utterance
from dialogue.config import DialogueLibrary, parse_config
from dialogue.machine import DialogueSession, machine_transitions, run_dialogue

LIBRARY = DialogueLibrary()


class FakeSpeaker:
    """Records prompts; each lasts one simulated second."""

    def __init__(self):
        self.said = []

    def say(self, text):
        self.said.append(text)
        return Utterance(text, None, 1.0)


class FakeAnswers:
    """Returns scripted answer words, then no speech; each answer is half a second of audio."""

    def __init__(self, *words):
        self.words = list(words)
        self.asked = 0
        self.contexts = []

    def listen(self, context=None):
        self.asked += 1
        self.contexts.append(context)
        word = self.words.pop(0) if self.words else NO_SPEECH
        return Answer(word, confidence=0.9, heard=word, latency_ms=12.0, audio_s=0.5)


def run(issue, *words, clock=None):
    speaker = FakeSpeaker()
    result = run_dialogue(LIBRARY.require(issue), "pink_bar", speaker, FakeAnswers(*words), clock)
    return result, speaker.said


@pytest.mark.parametrize("issue, words, resolution", [
    ("missed", [YES], "robot_retry"),
    ("missed", [NO, YES], "human_finish"),
    ("missed", [NO, NO], "robot_retry"),
    ("dropped", [YES], "robot_retry"),
    ("dropped", [NO, YES], "human_finish"),
    ("unreachable", [YES], "robot_finish"),
    ("unreachable", [NO, YES], "human_finish"),
    ("unreachable", [NO, NO], "robot_retry"),
    ("positioning", [], "collab_finish"),
    ("failure", [YES], "robot_retry"),
    ("failure", [NO, YES], "human_finish"),
    ("failure", [NO, NO], "robot_retry"),
])
def test_figure_3_flows(issue, words, resolution):
    result, _ = run(issue, *words)
    assert result.resolution == resolution
    assert [t.heard for t in result.turns if t.heard] == words


def test_prompts_name_the_part_and_the_final_turn_needs_no_answer():
    result, said = run("dropped", NO, YES)
    assert said[0] == "I dropped the pink bar. Should I try again?"
    assert said[1] == "Will you place the pink bar yourself?"
    assert result.turns[-1].heard is None and "Thank you" in result.turns[-1].robot


def test_not_understood_reprompts_saying_what_answers_are_expected():
    result, said = run("dropped", NOT_UNDERSTOOD, YES)
    assert result.resolution == "robot_retry" and result.final_state == "put_back"
    assert said[1] == "Sorry, I did not understand. Should I try again with the pink bar? Please answer yes or no."


def test_a_question_without_its_own_reprompt_text_is_asked_again_whole():
    said = FakeSpeaker()  # state a ("Again?") has no 'question' field
    run_dialogue(parse_config(LOOP), "x", said, FakeAnswers(NO_SPEECH, YES, YES, YES, YES, YES))
    assert said.said[1] == "I did not hear an answer. Again? Please answer yes or no."


def test_no_speech_reprompts_then_falls_back_after_max_tries():
    answers = FakeAnswers()
    speaker = FakeSpeaker()
    result = run_dialogue(LIBRARY.require("unreachable"), "purple_top", speaker, answers)
    assert answers.asked == LIBRARY.require("unreachable").retry.max_tries == 3
    assert result.final_state == "gave_up" and result.resolution == "robot_retry"
    assert sum("I did not hear an answer" in s for s in speaker.said) == 2


def test_tries_are_counted_per_question():
    result, _ = run("missed", NOT_UNDERSTOOD, NOT_UNDERSTOOD, NO, NO_SPEECH, NOT_UNDERSTOOD, YES)
    assert result.resolution == "human_finish"


def test_the_simulated_clock_advances_by_speech_and_answers():
    clock = SimClock()
    result, said = run("missed", NO, YES, clock=clock)
    assert clock.now == pytest.approx(len(said) * 1.0 + 2 * 0.5)
    assert [t.sim_t for t in result.turns][:2] == [1.5, 3.0]


def test_positioning_asks_nothing():
    answers = FakeAnswers(YES)
    run_dialogue(LIBRARY.require("positioning"), "yellow_bar", FakeSpeaker(), answers)
    assert answers.asked == 0


LOOP = textwrap.dedent("""\
    issue: stubborn
    initial: a
    max_turns: 5
    retry: {max_tries: 2, fallback: stop}
    states:
      a: {say: "Again?"}
      stop: {say: "Enough.", resolution: robot_retry}
    transitions:
      - {trigger: yes, source: a, dest: a}
      - {trigger: no, source: a, dest: a}
    """)


def test_a_dialogue_that_could_loop_forever_stops_at_max_turns():
    answers = FakeAnswers(*[YES] * 100)
    result = run_dialogue(parse_config(LOOP), "x", FakeSpeaker(), answers)
    assert answers.asked == 5 and result.final_state == "stop"
    assert any("max_turns" in w for w in result.warnings)


def test_a_refused_transition_ends_in_the_fallback_resolution_with_a_warning():
    text = LOOP.replace("{trigger: yes, source: a, dest: a}", "{trigger: yes, source: a, dest: stop, unless: tries_left}")
    result = run_dialogue(parse_config(text), "x", FakeSpeaker(), FakeAnswers(YES))
    assert result.final_state == "a" and result.resolution == "robot_retry"
    assert "without a resolution" in result.warnings[0]


def test_generated_transitions_cover_every_question_and_retry_trigger():
    config = LIBRARY.require("missed")
    rows = machine_transitions(config)
    for question in ("should_i", "will_you"):
        for trigger in (NOT_UNDERSTOOD, NO_SPEECH):
            dests = [r["dest"] for r in rows if r["source"] == question and r["trigger"] == trigger]
            assert dests == [None, "gave_up"]


def test_session_implements_every_callback_a_config_may_name():
    from dialogue.config import CALLBACKS

    for name in CALLBACKS:
        assert callable(getattr(DialogueSession, name)), name


@settings(max_examples=60, deadline=None)
@given(issue=st.sampled_from(LIBRARY.issues()), words=st.lists(st.sampled_from(ANSWER_WORDS + (REPEAT, WAIT)), max_size=30))
def test_any_answers_end_in_a_declared_resolution(issue, words):
    config = LIBRARY.require(issue)
    answers = FakeAnswers(*words)
    result = run_dialogue(config, "blue_leg", FakeSpeaker(), answers)
    assert result.final_state in config.final_states
    assert result.resolution == config.states[result.final_state].resolution
    assert answers.asked <= config.max_turns


# -- repeat and wait: generated for every question, not counted as tries ------

def test_repeat_says_the_question_again_and_is_not_a_try():
    """Three not-understood answers exhaust missed's 3 tries; two repeats among them must not.

    Red if DialogueSession.listen counts repeat as a try (``if answer.intent in RETRY_TRIGGERS``
    widened), or if the generated repeat transition in machine_transitions is removed.
    """
    result, said = run("missed", REPEAT, NOT_UNDERSTOOD, REPEAT, NOT_UNDERSTOOD, YES)
    assert result.resolution == "robot_retry" and result.final_state == "put_back"
    assert said[1] == said[0] == "I missed the pink bar. Should I try to pick it up again?"
    assert [t.heard for t in result.turns if t.heard] == [REPEAT, NOT_UNDERSTOOD, REPEAT, NOT_UNDERSTOOD, YES]


def test_wait_advances_the_clock_by_the_bound_then_asks_again():
    """Red if wait_then_ask stops advancing the clock by config.wait.seconds, or stops asking again."""
    clock = SimClock()
    config = LIBRARY.require("missed")
    result, said = run("missed", WAIT, YES, clock=clock)
    # prompts 1 s each: question, "I will wait", question again, final; two answers of 0.5 s; and the wait
    assert clock.now == pytest.approx(len(said) * 1.0 + 2 * 0.5 + config.wait.seconds)
    assert said[1:3] == ["All right, I will wait.", "Should I try to pick up the pink bar again?"]
    assert result.turns[1].waited_s == config.wait.seconds and result.turns[1].robot == " ".join(said[1:3])
    assert result.resolution == "robot_retry"


def test_a_live_listener_is_asked_to_let_the_wait_pass():
    class Pausing(FakeAnswers):
        paused = []

        def pause(self, seconds):
            self.paused.append(seconds)

    answers = Pausing(WAIT, NO, YES)
    run_dialogue(LIBRARY.require("missed"), "pink_bar", FakeSpeaker(), answers)
    assert answers.paused == [LIBRARY.require("missed").wait.seconds]


def test_a_repeat_loop_still_ends():
    """Someone who only ever says "what?": repeats run out, then tries, then the fallback.

    Red if the repeats_left condition goes (the repeat transition would fire forever, up to max_turns only).
    """
    answers = FakeAnswers(*[REPEAT] * 100)
    config = LIBRARY.require("missed")
    result = run_dialogue(config, "pink_bar", FakeSpeaker(), answers)
    assert result.final_state == "gave_up" and result.resolution == "robot_retry"
    assert answers.asked == config.repeat.max + config.retry.max_tries < config.max_turns
    assert any("counted as not understood" in w for w in result.warnings)


def test_a_wait_loop_still_ends():
    answers = FakeAnswers(*[WAIT] * 100)
    config = LIBRARY.require("missed")
    clock = SimClock()
    result = run_dialogue(config, "pink_bar", FakeSpeaker(), answers, clock)
    assert result.resolution == "robot_retry" and answers.asked == config.wait.max + config.retry.max_tries
    assert clock.now < config.max_turns * (config.wait.seconds + 2)


def test_repeat_and_wait_bounds_are_per_question():
    result, _ = run("missed", REPEAT, REPEAT, REPEAT, NO, REPEAT, REPEAT, REPEAT, YES)
    assert result.resolution == "human_finish" and not result.warnings


def test_each_question_listens_in_its_own_context():
    answers = FakeAnswers(NO, YES)
    run_dialogue(LIBRARY.require("missed"), "pink_bar", FakeSpeaker(), answers)
    assert [c.name for c in answers.contexts] == ["missed.should_i", "missed.will_you"]
    assert set(answers.contexts[0].intents) == {YES, NO, REPEAT, WAIT}


OWN = textwrap.dedent("""\
    issue: which_part
    initial: which
    intents:
      pink: ["the pink one", "pink"]
      yellow: ["the yellow one"]
    wait: {seconds: 2, max: 1}
    retry: {max_tries: 2, fallback: later}
    states:
      which: {say: "Which one, the pink bar or the yellow bar?"}
      pink_it: {say: "The pink bar.", resolution: robot_finish}
      yellow_it: {say: "The yellow bar.", resolution: robot_finish}
      later: {say: "Later.", resolution: robot_retry}
    transitions:
      - {trigger: pink, source: which, dest: pink_it}
      - {trigger: yellow, source: which, dest: yellow_it}
    """)


def test_an_answer_outside_the_question_s_context_is_not_understood():
    """A listener that ignores the context (the yes/no recogniser asked "which part?") must not stall the machine.

    Red if DialogueSession.listen fires the out-of-context intent: no transition takes it, and the dialogue
    would end in state 'which' without a resolution.
    """
    result = run_dialogue(parse_config(OWN), "x", FakeSpeaker(), FakeAnswers(YES, "pink"))
    assert result.final_state == "pink_it" and [t.heard for t in result.turns if t.heard] == [YES, "pink"]
    assert "heard 'yes' in state 'which'" in result.warnings[0]


def test_a_dialogue_s_own_intents_drive_it_with_no_code():
    clock = SimClock()
    answers = FakeAnswers(WAIT, WAIT, "yellow")
    result = run_dialogue(parse_config(OWN), "x", FakeSpeaker(), answers, clock)
    assert set(answers.contexts[0].intents) == {"pink", "yellow", REPEAT, WAIT}
    assert answers.contexts[0].intents["pink"] == ("the pink one", "pink")
    # the second wait is beyond wait.max = 1: one try of two gone, then yellow
    assert result.final_state == "yellow_it" and len(result.warnings) == 1
    assert sum(t.waited_s for t in result.turns) == 2


def test_repeat_and_wait_show_in_the_run_s_transcript(tmp_path):
    """The turns of a wait and a repeat, through the report a run writes (hrc/report.py)."""
    from hrc.report import Report

    clock = SimClock()
    result = run_dialogue(LIBRARY.require("missed"), "pink_bar", FakeSpeaker(), FakeAnswers(REPEAT, WAIT, YES), clock)
    report = Report(tmp_path / "run")
    report.write_transcript([{**result.to_json(), "step": 3}])
    text = (report.path / "transcript.txt").read_text()
    assert "heard as:   repeat" in text and "heard as:   wait" in text
    assert "it waited 5 s before asking again" in text
