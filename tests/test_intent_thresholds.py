"""The intent model's thresholds: chosen out of fold for each question's context, under the 0.01 goal.

Fast: fixed probabilities and small Gaussian clouds, no audio.  Each test names the line whose breaking turns it red.
"""

import numpy as np
import pytest

from speech.intent_calibration import MAX_FALSE_ACCEPT, YES_NO_INTENTS, choose_threshold, learn
from speech.intent_corpus import REAL, SYNTHETIC, Sample
from speech.intent_model import IntentModel, context_key
from speech.softmax import SoftmaxModel

CLASSES = ["no:no", "other:yet", "pink:pink", "yes:yes"]


def sample(label: str, source: str = SYNTHETIC, group: str = "v") -> Sample:
    return Sample(label, group, source, label, np.zeros(160, dtype=np.int16))


def row(no=0.0, other=0.0, pink=0.0, yes=0.0) -> list[float]:
    return [no, other, pink, yes]


def test_the_goal_is_the_cap():
    """Red if MAX_FALSE_ACCEPT (speech/intent_calibration.py) goes back under the 0.01 goal, e.g. to 0.0075."""
    assert MAX_FALSE_ACCEPT == 0.01


def test_the_threshold_is_the_best_one_whose_false_accepts_stay_under_the_cap():
    """100 near-misses of which one is heard as yes at 0.55 and one at 0.75: at the cap 0.01 one false accept is allowed,
    so the threshold sits just over 0.55 (the yes at 0.6 is kept); at 0.005 it must climb over 0.75, losing that yes.
    Red if choose_threshold skips its cap check ('if any(f["false_accept"] > max_false_accept ...)')."""
    samples = [sample("yes:yes")] * 2 + [sample("other:yet")] * 100
    p = np.array([row(yes=0.95, other=0.05), row(yes=0.6, other=0.4)]
                 + [row(yes=0.55, other=0.45), row(yes=0.75, other=0.25)] + [row(other=1.0)] * 98)
    loose, figures = choose_threshold(samples, CLASSES, p, 0.01)
    strict, _ = choose_threshold(samples, CLASSES, p, 0.005)
    assert 0.55 < loose <= 0.6 and figures[SYNTHETIC]["false_accept"] == 0.01
    assert strict > 0.75


def test_each_context_is_judged_in_its_own_intents():
    """A near-miss heard as yes at 0.7 forces the yes / no threshold over 0.7; in the which-one question it is no
    answer at all, so that question keeps a threshold its pink answers (0.55) pass.  Red if choose_threshold ignores
    its ``context`` argument (always the yes / no intents)."""
    samples = [sample("yes:yes")] * 10 + [sample("pink:pink")] * 10 + [sample("other:yet")] * 50
    p = np.array([row(yes=0.9, other=0.1)] * 10 + [row(pink=0.55, other=0.45)] * 10 + [row(yes=0.7, other=0.3)] * 50)
    yes_no, _ = choose_threshold(samples, CLASSES, p, 0.01)
    which, figures = choose_threshold(samples, CLASSES, p, 0.01, ("pink", "repeat", "wait"))
    assert yes_no > 0.7
    assert which <= 0.55 and figures[SYNTHETIC]["accuracy"] == 1.0


def test_a_context_with_its_own_threshold_decides_with_it_and_others_with_the_default():
    """Red if IntentModel.decide uses ``self.threshold`` instead of ``self.threshold_for(context)``."""
    softmax = SoftmaxModel(CLASSES, np.zeros(1), np.ones(1), np.zeros((2, 4)))
    model = IntentModel(softmax, 0.9, ("duration",), {context_key(["pink", "repeat", "wait"]): 0.5})
    p = np.array(row(pink=0.6, other=0.4))
    assert model.decide(p, ["pink", "repeat", "wait"])[0] == "pink"
    assert model.decide(p, ["pink", "wait"])[0] == "other"                 # not calibrated: the default 0.9
    assert IntentModel.from_dict(model.to_dict()).thresholds == model.thresholds


@pytest.mark.parametrize("bad", [{"yes,no": 1.5}, {"yes,no": True}, ["yes,no"]])
def test_a_bad_stored_threshold_is_named(bad):
    """Red if IntentModel.from_dict stops checking ``thresholds`` (the recogniser would decide with garbage)."""
    softmax = SoftmaxModel(CLASSES, np.zeros(1), np.ones(1), np.zeros((2, 4)))
    IntentModel.from_dict(IntentModel(softmax, 0.5, ("duration",)).to_dict())          # the model itself is sound
    with pytest.raises(ValueError, match="thresholds"):
        IntentModel.from_dict({**IntentModel(softmax, 0.5, ("duration",)).to_dict(), "thresholds": bad})


def test_learning_gives_every_other_context_a_threshold_of_its_own():
    """Gaussian clouds of five classes from five speakers: learn() stores one threshold for the which-one context and
    none for the yes / no one (that is the default).  Red if learn() stops looping over ``contexts``."""
    rng = np.random.default_rng(0)
    labels = ["yes:yes", "no:no", "pink:pink", "other:yet", "repeat:what", "wait:wait"]
    samples, x = [], []
    for k, label in enumerate(labels):
        for speaker in range(5):
            for source in (REAL, SYNTHETIC):
                samples.append(sample(label, source, f"{source}{speaker}"))
                x.append(rng.normal(3.0 * np.eye(6)[k], 1.0))
    model, summary = learn(samples, np.array(x), ("mean",), contexts=[YES_NO_INTENTS, ("pink", "repeat", "wait")])
    assert set(model.thresholds) == {context_key(("pink", "repeat", "wait"))}
    assert context_key(YES_NO_INTENTS) not in model.thresholds and 0 < model.threshold < 1
    assert set(summary["contexts"]) == set(model.thresholds)
