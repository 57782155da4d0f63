"""Dialogue configs: the shipped ones load, every kind of mistake is one precise line."""

import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kit.errors import InputError
from architecture.messages import RESOLUTIONS
from dialogue.config import DialogueConfigError, DialogueLibrary, PromptFields, load_config, parse_config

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
    ("dest: thanks", "dest: thankz", "transition 1 dest: unknown state 'thankz'"),
    ("initial: ask", "initial: asking", "field 'initial': unknown state 'asking'"),
    ("trigger: no,", "trigger: maybe,", "transition 2: unknown trigger 'maybe'"),
    ("{colour} one", "{shape} one", "state 'ask' say: prompt names unknown field {shape}"),
    ("resolution: robot_finish", "resolution: robot_done", "state 'thanks': resolution 'robot_done' is not one of"),
    ("    resolution: robot_retry\n", "", "state 'later': is a final state (no transitions out) without a resolution"),
    ("fallback: later", "fallback: ask", "retry fallback: state 'ask' is not a final state"),
    ("fallback: later", "fallback: nowhere", "retry fallback: unknown state 'nowhere'"),
    ("max_tries: 2", "max_tries: 0", "retry max_tries: 0 is outside 1..10; give a whole number in that range"),
    ("description:", "descripton:", "top level: unknown field 'descripton'"),
    ("  - {trigger: no, source: ask, dest: later}\n", "", "state 'ask': is a question with no transition for 'no'"),
    ("source: ask, dest: thanks}", "source: ask, dest: thanks, after: shout}", "transition 1 after: unknown callback 'shout'"),
    ("say: \"I will try", "say: \"I will {try", "state 'later' say: prompt"),
    ("    resolution: robot_retry\n", "    resolution: robot_retry\n    question: Really?\n", "state 'later': has a 'question' but listens for no answer"),
    ("one the right part?\"", "one the right part?\"\n    question: \"Right {size}?\"", "state 'ask' question: prompt names unknown field {size}"),
])
def test_each_mistake_is_one_line_naming_where_and_what(old, new, expected):
    assert old in GOOD
    assert expected in error_for(GOOD.replace(old, new))


def test_a_state_nothing_reaches_is_an_error():
    orphan = GOOD.replace("transitions:\n", "  orphan:\n    say: \"Nobody comes here.\"\n    resolution: human_finish\ntransitions:\n")
    assert "state 'orphan': is never reached from the initial state 'ask'" in error_for(orphan)


def test_a_loop_that_never_listens_is_an_error():
    loop = GOOD.replace(
        "  - {trigger: yes, source: ask, dest: thanks}",
        "  - {trigger: yes, source: ask, dest: a}\n  - {trigger: next, source: a, dest: b}\n  - {trigger: next, source: b, dest: a}",
    ).replace("transitions:\n", "  a:\n    say: A\n  b:\n    say: B\ntransitions:\n", 1)
    assert "loop of 'next' transitions" in error_for(loop)


def test_unknown_callback_in_on_enter_is_named():
    text = GOOD.replace('say: "Is the {colour} one the right part?"', 'say: "Is it right?"\n    on_enter: [say, dance]')
    assert "state 'ask' on_enter: unknown callback 'dance'" in error_for(text)


@pytest.mark.parametrize("state, on_enter, expected", [
    ("ask", "[say]", "state 'ask' on_enter: is a question, so it must name 'listen'"),
    ("ask", "[say, resolve, listen]", "state 'ask' on_enter: is a question, so 'resolve' does not belong there"),
    ("later", "[say, listen]", "state 'later' on_enter: is a final state, so it must name 'resolve'"),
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
