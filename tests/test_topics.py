"""Every topic is declared once in hrc/topics.py, and every topic a run publishes is one of them."""

import ast
from pathlib import Path

import pytest

from hrc.topics import MAY_PUBLISH, ROLES, TOPICS, declared, payload_problems
from transport.bus import InProcessBus

ROOT = Path(__file__).resolve().parents[1]
#: what the project's code is (tests and the benchmarks' own toy topics aside)
CODE = [path for package in ("architecture", "transport", "kit", "dialogue", "speech", "perception", "sim", "hrc")
        for path in sorted((ROOT / package).rglob("*.py"))]


def string_literals(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.value


def test_each_topic_name_is_written_out_in_one_place_only():
    """Breaks when a topic's name is typed out a second time (as TURN_TOPIC was, in the recorder and in progress.py)."""
    for topic in TOPICS:
        if "*" in topic.key or "/" not in topic.key:
            continue  # built by a function (issue_topic(node)), or one word that is also a role's name ("dialogue")
        written = [str(path.relative_to(ROOT)) for path in CODE if topic.key in set(string_literals(path))]
        assert len(written) <= 1, f"{topic.key!r} is written out in {written}; name it once and import it"


def test_publish_and_subscribe_calls_with_a_literal_topic_use_a_declared_one():
    offenders = []
    for path in CODE:
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr in ("publish", "subscribe", "publish_media", "subscribe_media") and node.args
                    and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
                if declared(node.args[0].value.replace("*", "x")) is None and node.args[0].value not in {t.key for t in TOPICS}:
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.args[0].value}")
    assert offenders == []


def test_every_role_has_its_topics_and_a_role_outside_them_is_refused():
    assert set(MAY_PUBLISH) == set(ROLES) and all(MAY_PUBLISH.values())
    bus = InProcessBus(may_publish=MAY_PUBLISH)
    bus.view("robot").publish("pink_bar/issue", {"issue": "dropped", "object": "pink_bar", "step": 4})
    with pytest.raises(ValueError, match="a dialogue may not publish on pink_bar/command"):
        bus.view("dialogue").publish("pink_bar/command", {"node": "pink_bar", "command": "stop", "seq": 1})
    assert [(m.role, m.seq) for m in bus.messages] == [("robot", 1)]


def test_a_payload_is_checked_against_its_declared_type():
    assert payload_problems("pink_bar/step", {"node": "pink_bar", "seq": 1, "status": "running", "step_index": 2}) == []
    assert payload_problems("pink_bar/step", {"node": "pink_bar", "seq": 1, "status": "running", "colour": 1}) == [
        "pink_bar/step: no 'step_index' (StepPayload)", "pink_bar/step: 'colour' is not a field of StepPayload"]
    assert payload_problems("no/such/topic", {}) == ["no/such/topic: not declared in hrc/topics.py"]


@pytest.mark.slow
def test_every_message_of_the_paper_scenario_is_declared_and_fits_its_payload_type(paper_in_process):
    """The run's bus enforces the role policy as it goes; here every payload is checked against its type too."""
    problems = sorted({problem for m in paper_in_process.messages for problem in payload_problems(m.topic, m.payload)})
    assert problems == []
    published = {m.role for m in paper_in_process.messages}
    assert published == set(ROLES)  # every part published through its own role


def test_the_topology_picture_shows_every_topic_that_crosses_processes():
    """docs/distributed.png is drawn from the catalogue: a topic between two processes missing from it turns this red."""
    from hrc.topology import flows
    from hrc.topics import BUS, RECORDER, TREE

    drawn = {label.split(" ")[0].replace("<node>", "*") for labels in flows().values() for label in labels}
    crossing = {t.key for t in TOPICS if t.role != BUS
                and any((TREE if listener == RECORDER else listener) != t.role for listener in t.listeners)}
    assert crossing and drawn == crossing
