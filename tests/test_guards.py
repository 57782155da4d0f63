"""Fast guards of behaviours that a mutation once broke with no fast test turning red (issue #16).

Each test names the mutation it catches; each was applied by hand and seen red, then reverted.
"""

from dataclasses import replace
from types import SimpleNamespace

import pytest

from architecture.checker import LeafEvent, check_run
from architecture.dryrun import FakeBehavior
from architecture.loader import NodeSpec
from architecture.messages import Issue, issue_topic, resolution_topic
from architecture.nodes import And, Leaf, Or, Then
from architecture.tree import TaskTree
from dialogue.answers import NO, NO_SPEECH, Answer, Utterance
from dialogue.config import DialogueLibrary
from dialogue.machine import run_dialogue
from transport.bus import InProcessBus


def leaf(name, potential=1.0):
    return Leaf(name, FakeBehavior(name, potential), "PickAndPlace", name)


# -- the checker -------------------------------------------------------------------------------------

def test_the_checker_sees_a_leaf_started_again_after_it_was_done():
    """Mutation: architecture/checker.py 'if event.leaf in done:' (started) -> 'if False:'."""
    spec = NodeSpec("THEN", "t", children=[NodeSpec("leaf", "a", behavior="PickAndPlace", object="a")])
    events = [LeafEvent("a", "started"), LeafEvent("a", "done"), LeafEvent("a", "started")]
    assert check_run(spec, events) == ["a started again after it was done"]


# -- the tree ----------------------------------------------------------------------------------------

def tick_until(tree, condition, limit=200):
    for _ in range(limit):
        if condition():
            return
        tree.tick()
    raise AssertionError("the tree never got there")


def test_a_retry_forgets_the_issues_of_the_attempt_so_a_stale_answer_is_not_applied_to_the_next():
    """Mutation: architecture/tree.py _deactivate without 'leaf.open_issues.clear()': the late answer to the
    first attempt's minor issue (human_finish) then finished the second attempt."""
    bus = InProcessBus()
    a = leaf("a")
    tree = TaskTree(Then("t", [a, leaf("b")]), bus)
    tick_until(tree, lambda: a.active)
    for issue in (Issue("positioning", "a", 5, pauses=False), Issue("dropped", "a", 5)):
        bus.publish(issue_topic("a"), {**issue.to_payload(), "node": "a"})
    tick_until(tree, lambda: a.paused)
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "robot_retry", "issue": "dropped"})
    tick_until(tree, lambda: a.attempts == 2 and a.active)  # reset and started again, in one tick
    assert a.attempts == 2 and a.open_issues == {}
    bus.publish(resolution_topic("a"), {"node": "a", "resolution": "human_finish", "issue": "positioning"})
    tree.tick()
    assert not a.done, "the first attempt's answer finished the second attempt"
    assert tree.run(200) and [m.payload.get("by") for m in bus.on("a/state") if m.payload["event"] == "done"] == [None]


@pytest.mark.parametrize("goal", [And, Or])
def test_a_tie_goes_to_the_earlier_child(goal):
    """Mutation: architecture/nodes.py _best_nominee '>' -> '>=' (the later child won ties)."""
    tree = TaskTree(goal("g", [leaf("first", 2.0), leaf("second", 2.0), leaf("third", 1.0)]), InProcessBus())
    assert tree.run(500)
    assert tree.done_order[0] == "first"


# -- the fault monitor ---------------------------------------------------------------------------------

class ForearmFrames:
    """Stands in for the cameras: each forearm check is the next scripted held / not held."""

    def __init__(self, held):
        self.held_frames = list(held)

    def held(self, name):
        from perception.held import HeldCheck

        held = self.held_frames.pop(0)
        return HeldCheck(held=held, score=0.6 if held else 0.0, visible_pixels=400, grasp_pixel=(160.0, 120.0))


def missed_after(frames, confirm_frames):
    """The number of forearm frames after which missed fired (None: it never did)."""
    from sim.monitor import FaultMonitor, load_faults

    world = SimpleNamespace(now=0.0)
    config = replace(load_faults(), confirm_frames=confirm_frames)
    monitor = FaultMonitor(world, "pink_bar", faults=config, cameras=ForearmFrames(frames))
    pnp = SimpleNamespace(step_index=3, gripper_closed=True)
    for n in range(1, len(frames) + 1):
        world.now += config.forearm_period_s
        issue = monitor.check(pnp)
        if issue is not None:
            assert issue.issue == "missed"
            return n
    return None


@pytest.mark.parametrize("confirm_frames", [1, 2, 3, 5])
def test_missed_needs_confirm_frames_not_held_frames_in_a_row(confirm_frames):
    """Mutation: sim/monitor.py _never_held without '>= monitor.config.confirm_frames' (or a fixed count)."""
    assert missed_after([False] * 8, confirm_frames) == confirm_frames


def test_a_part_seen_held_is_never_missed():
    assert missed_after([False, True, False, False, False, False], 2) is None


# -- the dropped dialogue's no / no path ----------------------------------------------------------------

class TextListener:
    """Answers with the words given, as if heard (the recogniser is not under test here)."""

    def __init__(self, *words):
        self.words = list(words)

    def listen(self, context=None):
        word = self.words.pop(0) if self.words else NO_SPEECH
        return Answer(word, confidence=0.9, heard=word, audio_s=0.5)


class TextSpeaker:
    def __init__(self):
        self.said = []

    def say(self, text):
        self.said.append(text)
        return Utterance(text, None, 1.0)


def test_dropped_no_then_no_says_it_will_retry_later():
    """Mutation: dialogue/configs/dropped.yaml '{trigger: no, source: will_you, dest: later}' changed or removed
    (dest thank: human_finish; dest gave_up or no transition: the fallback's words) - guarded before only by a
    two-minute end-to-end run."""
    speaker = TextSpeaker()
    result = run_dialogue(DialogueLibrary().require("dropped"), "pink_bar", speaker, TextListener(NO, NO))
    assert result.resolution == "robot_retry"
    assert speaker.said == ["I dropped the pink bar. Should I try again?", "Will you place the pink bar yourself?",
                            "All right. I will try again later."]


# -- the recogniser's answer threshold ---------------------------------------------------------------------

CLASSES = ["yes:yes", "yes:sure", "no:no", "other:yesterday"]


def verdict(p, context=("yes", "no"), threshold=0.7):
    """The intent model's decision on fixed phrase probabilities: the decision is under test, not the model."""
    import numpy as np
    from speech.intent_model import decide

    return decide(CLASSES, np.array(p), context, threshold)[0]


def test_an_intent_under_the_threshold_is_other_and_one_at_it_is_heard():
    """Mutation: speech/intent_model.py decide 'narrowed[best] < max(threshold, ...)' -> '< 0.0' (every guess taken)."""
    assert verdict([0.40, 0.29, 0.10, 0.21]) == "other"                   # yes sums to 0.69, under 0.7
    assert verdict([0.45, 0.30, 0.05, 0.20]) == "yes"                     # its phrases summed: 0.75
    assert verdict([0.05, 0.05, 0.10, 0.80], threshold=0.05) == "other"   # other beats every intent


def test_an_intent_outside_the_question_is_other():
    """Mutation: narrow() keeping intents outside the context ('key = intent') turns this red."""
    assert verdict([0.05, 0.05, 0.85, 0.05], context=("yes",), threshold=0.5) == "other"
