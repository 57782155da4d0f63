"""Dialogue configs: the shipped ones load, every kind of mistake is one precise line."""

import textwrap
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kit.errors import InputError
from architecture.messages import RESOLUTIONS
from dialogue.config import DialogueConfigError, DialogueLibrary, PromptFields, load_config, parse_config

ROOT = Path(__file__).resolve().parents[1]

GOOD = textwrap.dedent("""\
    issue: wrong_part
    description: The robot picked up a part that does not belong here.
    initial: ask
    retry:
      max_tries: 2
      fallback: later
    states:
      ask:
        say: "Is the {colour} one the right part?"
      thanks:
        say: "Good, I will place the {part}."
        resolution: robot_finish
      later:
        say: "I will try again later."
        resolution: robot_retry
    transitions:
      - {trigger: yes, source: ask, dest: thanks}
      - {trigger: no, source: ask, dest: later}
    """)


def error_for(text: str, path: str = "bad.yaml") -> str:
    with pytest.raises(DialogueConfigError) as caught:
        parse_config(text, path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}:")
    return message


def test_shipped_dialogues_cover_the_paper_faults_and_motion_failure():
    library = DialogueLibrary()
    assert {"positioning", "missed", "dropped", "unreachable", "failure"} <= set(library.issues())
    for issue in library.issues():
        config = library.require(issue)
        assert config.fallback_resolution in RESOLUTIONS
        assert all(config.states[s].resolution in RESOLUTIONS for s in config.final_states)


def test_answer_words_stay_words_not_yaml_booleans():
    config = parse_config(GOOD)
    assert {t.trigger for t in config.transitions} == {"yes", "no"}


def test_config_error_is_an_input_error():
    assert issubclass(DialogueConfigError, InputError)


def test_yaml_syntax_error_names_the_line():
    message = error_for(GOOD.replace("initial: ask", "initial: [ask"))
    assert ":4: YAML syntax" in message


@pytest.mark.parametrize("old, new, expected", [
    ("dest: thanks", "dest: thankz", ":17: transitions[0].dest: unknown state 'thankz'"),
    ("initial: ask", "initial: asking", ":3: initial: unknown state 'asking'"),
    ("trigger: no,", "trigger: maybe,", ":18: transitions[1].trigger: 'maybe' has no phrases (no intent declares it)"),
    ("trigger: no,", "trigger: 'Maybe',", ":18: transitions[1].trigger: unknown trigger 'Maybe'"),
    ("trigger: no,", "trigger: repeat,", ":18: transitions[1].trigger: 'repeat' is understood by every question"),
    ("{colour} one", "{shape} one", "states.ask.say: names unknown field {shape}"),
    ("resolution: robot_finish", "resolution: robot_done", "states.thanks.resolution: 'robot_done' is not one of"),
    ("    resolution: robot_retry\n", "", ":13: states.later: is a final state (no transitions out) without a resolution"),
    ("fallback: later", "fallback: ask", ":6: retry.fallback: state 'ask' is not a final state"),
    ("fallback: later", "fallback: nowhere", ":6: retry.fallback: unknown state 'nowhere'"),
    ("max_tries: 2", "max_tries: 0", "retry.max_tries: 0 is outside 1..10; give a whole number in that range"),
    ("description:", "descripton:", "descripton: unknown field; allowed: description"),
    ("  - {trigger: no, source: ask, dest: later}\n", "", ":8: states.ask: is a question with no transition for 'no'"),
    ("source: ask, dest: thanks}", "source: ask, dest: thanks, after: shout}", "transitions[0].after: 'shout' is not one of"),
    ("say: \"I will try", "say: \"I will {try", "states.later.say: is not a valid template"),
    ("    resolution: robot_retry\n", "    resolution: robot_retry\n    question: Really?\n", ":13: states.later: has a 'question' but listens for no answer"),
    ("one the right part?\"", "one the right part?\"\n    question: \"Right {size}?\"", "states.ask.question: names unknown field {size}"),
])
def test_each_mistake_is_one_line_naming_where_and_what(old, new, expected):
    assert old in GOOD
    assert expected in error_for(GOOD.replace(old, new))


def test_a_state_nothing_reaches_is_an_error():
    orphan = GOOD.replace("transitions:\n", "  orphan:\n    say: \"Nobody comes here.\"\n    resolution: human_finish\ntransitions:\n")
    assert ":16: states.orphan: is never reached from the initial state 'ask'" in error_for(orphan)


def test_a_loop_that_never_listens_is_an_error():
    loop = GOOD.replace(
        "  - {trigger: yes, source: ask, dest: thanks}",
        "  - {trigger: yes, source: ask, dest: a}\n  - {trigger: next, source: a, dest: b}\n  - {trigger: next, source: b, dest: a}",
    ).replace("transitions:\n", "  a:\n    say: A\n  b:\n    say: B\ntransitions:\n", 1)
    assert "loop of 'next' transitions" in error_for(loop)


def test_unknown_callback_in_on_enter_is_named():
    text = GOOD.replace('say: "Is the {colour} one the right part?"', 'say: "Is it right?"\n    on_enter: [say, dance]')
    assert "states.ask.on_enter[1]: 'dance' is not one of" in error_for(text)


@pytest.mark.parametrize("state, on_enter, expected", [
    ("ask", "[say]", ":10: states.ask.on_enter: is a question, so it must name 'listen'"),
    ("ask", "[say, resolve, listen]", ":10: states.ask.on_enter: is a question, so 'resolve' does not belong there"),
    ("later", "[say, listen]", ":15: states.later.on_enter: is a final state, so it must name 'resolve'"),
])
def test_on_enter_must_move_the_state_on_the_way_its_kind_needs(state, on_enter, expected):
    anchor = {"ask": 'say: "Is the {colour} one the right part?"', "later": 'say: "I will try again later."'}[state]
    assert expected in error_for(GOOD.replace(anchor, f"{anchor}\n    on_enter: {on_enter}"))


def test_missing_file_is_an_input_error_naming_it(tmp_path):
    with pytest.raises(DialogueConfigError, match="nothing.yaml: no such dialogue file"):
        load_config(tmp_path / "nothing.yaml")


def test_a_new_fault_type_in_an_extra_folder_is_found_with_no_code(tmp_path):
    (tmp_path / "wrong_part.yaml").write_text(GOOD)
    library = DialogueLibrary([tmp_path])
    assert "wrong_part" in library.issues() and "missed" in library.issues()
    assert library.require("wrong_part").retry.max_tries == 2


def test_an_extra_folder_overrides_a_shipped_dialogue(tmp_path):
    (tmp_path / "my_missed.yaml").write_text(GOOD.replace("issue: wrong_part", "issue: missed"))
    assert DialogueLibrary([tmp_path]).require("missed").initial == "ask"


def test_unknown_issue_and_missing_folder_are_one_line_errors(tmp_path):
    with pytest.raises(DialogueConfigError, match="no dialogue for issue 'melted'; known: dropped"):
        DialogueLibrary().require("melted")
    with pytest.raises(DialogueConfigError, match="no such dialogue folder"):
        DialogueLibrary([tmp_path / "absent"])


def test_prompt_fields_come_from_the_object_name():
    fields = PromptFields("pink_bar", "dropped").as_dict()
    assert fields == {"object": "pink_bar", "part": "pink bar", "colour": "pink", "issue": "dropped"}


def test_a_state_given_twice_is_an_error_naming_its_line():
    twice = GOOD.replace("  later:\n", "  ask:\n    say: again\n  later:\n")
    assert ":13: key 'ask' is given twice; keep one" in error_for(twice)


def test_a_transition_may_leave_several_states():
    text = GOOD.replace("  - {trigger: no, source: ask, dest: later}", "  - {trigger: no, source: [ask, confirm], dest: later}\n  - {trigger: yes, source: thanks_q, dest: thanks}")
    text = text.replace("  - {trigger: yes, source: ask, dest: thanks}", "  - {trigger: yes, source: ask, dest: confirm}\n  - {trigger: yes, source: confirm, dest: thanks}")
    text = text.replace("  - {trigger: yes, source: thanks_q, dest: thanks}\n", "")
    text = text.replace("  later:\n", "  confirm:\n    say: \"Sure?\"\n  later:\n")
    config = parse_config(text)
    assert [(t.source, t.dest) for t in config.transitions if t.trigger == "no"] == [("ask", "later"), ("confirm", "later")]


def test_two_files_for_one_issue_in_a_folder_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text(GOOD)
    (tmp_path / "b.yaml").write_text(GOOD)
    with pytest.raises(DialogueConfigError, match="b.yaml: issue 'wrong_part' is also declared by .*a.yaml"):
        DialogueLibrary([tmp_path])


JUNK = ["", "[]", "{}", "7", "yes", "null", "[ask, {a: 1}]", "{say: 3}", "'{'", "[[1]]", "true"]


@settings(max_examples=300, deadline=None)
@given(line=st.integers(min_value=0, max_value=GOOD.count("\n") - 1), junk=st.sampled_from(JUNK), keep_key=st.booleans())
def test_any_damaged_config_is_accepted_or_refused_in_one_line_never_a_crash(line, junk, keep_key):
    lines = GOOD.splitlines()
    key, _, _ = lines[line].partition(":")
    lines[line] = f"{key}: {junk}" if keep_key and ":" in lines[line] else junk
    try:
        parse_config("\n".join(lines), "fuzz.yaml")
    except DialogueConfigError as err:
        assert "\n" not in str(err) and str(err).startswith("fuzz.yaml:")


# -- a dialogue's own intents ----------------------------------------------------

OWN = GOOD.replace("retry:\n", 'intents:\n  done: ["done", "it is there", "finished"]\n  '
                               'later_on: ["later", "not yet"]\nretry:\n').replace(
    "  - {trigger: no, source: ask, dest: later}\n",
    "  - {trigger: no, source: ask, dest: later}\n  - {trigger: done, source: placed, dest: thanks}\n"
    "  - {trigger: later_on, source: placed, dest: later}\n").replace(
    "  - {trigger: yes, source: ask, dest: thanks}", "  - {trigger: yes, source: ask, dest: placed}").replace(
    "  later:\n", '  placed:\n    say: "Put it in place and say done."\n  later:\n')


def test_own_intents_load_and_give_each_question_its_context():
    config = parse_config(OWN)
    assert config.own_intents == {"done": ("done", "it is there", "finished"), "later_on": ("later", "not yet")}
    assert set(config.context("placed").intents) == {"done", "later_on", "repeat", "wait"}
    assert set(config.context("ask").intents) == {"yes", "no", "repeat", "wait"}


@pytest.mark.parametrize("old, new, expected", [
    ('"finished"]', '"finished", "sure"]', ":5: intents.done[3]: phrase 'sure' is also a phrase of the shipped intent 'yes'"),
    ('"not yet"]', '"not yet", "Finished"]', ":6: intents.later_on[2]: phrase 'finished' is also a phrase of intent 'done'"),
    ('"finished"]', '"finished", "done"]', ":5: intents.done[3]: phrase 'done' is listed twice"),
    ('"finished"]', '"finished", "4 ever"]', ":5: intents.done[3]: phrase '4 ever' has the digit '4'; write numbers as words"),
    ('"finished"]', '"finished", "done & dusted"]', ":5: intents.done[3]: phrase 'done & dusted' has '&', which is not a letter"),
    ('"finished"]', '"finished", "готово"]', ":5: intents.done[3]: phrase 'готово' has 'г', which is not a Latin letter"),
    ('"finished"]', '"finished", "..."]', ":5: intents.done[3]: phrase '...' has '.', which is not a letter"),
    ('"finished"]', '"finished", 3]', ":5: intents.done[3]: phrase 3 is not text"),
    ('  done: ["done",', '  yes: ["done",', ":5: intents.yes: is a shipped intent"),
    ('  done: ["done",', '  next: ["done",', ":5: intents.next: is reserved for the machine"),
    ('  done: ["done", "it is there", "finished"]', '  done: []', ":5: intents.done: [] has too few items"),
    ("  - {trigger: later_on, source: placed, dest: later}\n", "", ":6: intents.later_on: is declared but no transition triggers on it"),
    ("trigger: done,", "trigger: ready,", ":24: transitions[2].trigger: 'ready' has no phrases"),
    ("  - {trigger: no, source: ask, dest: later}\n", "", ":11: states.ask: is a question with no transition for 'no'"),
])
def test_own_intent_mistakes_are_one_line_naming_the_line(old, new, expected):
    assert old in OWN
    assert expected in error_for(OWN.replace(old, new))


def test_a_question_of_own_intents_needs_no_yes_or_no():
    """Red if _check_question demands yes and no of every question again."""
    assert "yes" not in parse_config(OWN).answers("placed")


@pytest.mark.parametrize("section, expected", [
    ("wait: {seconds: 0.5}", ":1: wait.seconds: 0.5 is outside 1..60"),
    ("wait: {seconds: 61}", ":1: wait.seconds: 61 is outside 1..60"),
    ("wait: {max: 11}", ":1: wait.max: 11 is outside 0..10"),
    ("repeat: {max: -1}", ":1: repeat.max: -1 is outside 0..10"),
    ("repeat: {say: \"{nonsense}\"}", ":1: repeat.say: names unknown field {nonsense}"),
    ("wait: {sleep: 3}", ":1: wait.sleep: unknown field"),
    ("repeat: 3", ":1: repeat: expected a mapping of fields (max, say)"),
])
def test_repeat_and_wait_bounds_are_checked(section, expected):
    assert expected in error_for(section + "\n" + GOOD)


def test_repeat_and_wait_have_sane_defaults_and_can_be_tuned():
    default = parse_config(GOOD)
    assert (default.repeat.max, default.wait.seconds, default.wait.max) == (3, 5.0, 2)
    tuned = parse_config("wait: {seconds: 12, max: 1, say: Sure.}\n" + GOOD)
    assert (tuned.wait.seconds, tuned.wait.max, tuned.wait.say) == (12.0, 1, "Sure.")


def test_the_library_gives_every_intent_its_dialogues_use(tmp_path):
    (tmp_path / "placing.yaml").write_text(OWN)
    intents = DialogueLibrary([tmp_path]).intents()
    assert {"yes", "no", "repeat", "wait", "done", "later_on"} == set(intents)
    assert intents["done"] == ("done", "it is there", "finished") and "go ahead" in intents["yes"]
    assert {c.name for c in DialogueLibrary([tmp_path]).contexts()} >= {"wrong_part.placed", "missed.should_i"}


def test_a_phrase_two_dialogues_give_two_intents_is_refused(tmp_path):
    (tmp_path / "a.yaml").write_text(OWN)
    (tmp_path / "b.yaml").write_text(OWN.replace("issue: wrong_part", "issue: other").replace("done", "ready")
                                     .replace('"it is there", ', ""))
    with pytest.raises(DialogueConfigError, match=r"a.yaml: intent 'done': phrase 'finished' is also a phrase of intent 'ready' in .*b.yaml"):
        DialogueLibrary([tmp_path])


def test_the_example_dialogue_with_its_own_intents_loads():
    config = load_config(ROOT / "data/dialogues_examples/which_part.yaml", sayable=True)
    assert set(config.context("which").answers) == {"pink", "yellow", "either"}


# -- phrases espeak-ng can say (real espeak-ng) ------------------------------------

def test_espeak_refuses_words_it_would_spell_and_says_the_shipped_phrases():
    """Red if unsayable() stops telling a word espeak-ng doubts and then reads ("thanks") from one it spells ("tv")."""
    from dialogue.answers import SHIPPED_INTENTS
    from dialogue.intents import unsayable

    shipped = [p for phrases in SHIPPED_INTENTS.values() for p in phrases]
    problems = unsayable(shipped + ["tv", "shh now", "zzz", "okay then", "no thanks"])
    assert sorted(problems) == ["shh now", "tv", "zzz"]
    assert "would spell 'shh' letter by letter" in problems["shh now"]


def test_check_asks_espeak_and_names_the_phrase_s_line():
    with pytest.raises(DialogueConfigError, match=r"bad.yaml:5: intents.done\[3\]: phrase 'tv': espeak-ng \(en-us\) would spell 'tv'"):
        parse_config(OWN.replace('"finished"]', '"finished", "tv"]'), "bad.yaml", sayable=True)
    parse_config(OWN.replace('"finished"]', '"finished", "tv"]'), "bad.yaml")  # loading for a run does not ask espeak-ng


@settings(max_examples=300, deadline=None)
@given(phrase=st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40))
def test_any_phrase_is_accepted_as_words_or_refused_in_one_line_naming_its_line(phrase):
    """Whatever a person types as a phrase: it loads as lower-case words, or one line names file:line and why."""
    import json

    text = OWN.replace('"finished"]', f'"finished", {json.dumps(phrase)}]')
    try:
        config = parse_config(text, "fuzz.yaml")
    except DialogueConfigError as err:
        assert "\n" not in str(err) and str(err).startswith("fuzz.yaml:")
        return
    added = config.own_intents["done"][3:]
    assert all(p == " ".join(p.split()) and p == p.lower() and not any(c.isdigit() for c in p) for p in added)


def test_the_whole_machine_is_checked_by_the_schema_itself():
    """Red if the whole-machine checks move out of DialogueFile again (a file the schema passes would then hold
    a state nothing reaches)."""
    from dialogue.schema import DialogueFile
    from kit.schema import parse

    orphan = GOOD.replace("transitions:\n", "  orphan:\n    say: \"Nobody comes here.\"\n    resolution: human_finish\ntransitions:\n")
    with pytest.raises(InputError, match="bad.yaml:16: states.orphan: is never reached from the initial state 'ask'"):
        parse(DialogueFile, orphan, "bad.yaml", yes_no_words=True)
    assert [(t.trigger, t.source, t.dest) for t in parse(DialogueFile, GOOD, "good.yaml", yes_no_words=True).edges] == [
        ("yes", "ask", "thanks"), ("no", "ask", "later")]
