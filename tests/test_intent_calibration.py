"""The intent model's thresholds, chosen out of fold for each question's context under the 0.01 goal, and its word model.

Fast: fixed probabilities and small Gaussian clouds, no audio.  Each test names the line whose breaking turns it red.
"""

import numpy as np
import pytest

from dialogue.answers import NO, YES
from speech.intent_calibration import MAX_FALSE_ACCEPT, YES_NO_INTENTS, caps, choose_threshold, fit_words, learn, verdicts
from speech.intent_corpus import REAL, SYNTHETIC, Sample
from speech.intent_model import IntentModel, context_key, decide, raised
from speech.softmax import SoftmaxModel

CLASSES = ["no:no", "other:yet", "pink:pink", "yes:yes"]


def sample(label: str, source: str = SYNTHETIC, group: str = "v") -> Sample:
    return Sample(label, group, source, label, np.zeros(160, dtype=np.int16))


def row(no=0.0, other=0.0, pink=0.0, yes=0.0) -> list[float]:
    return [no, other, pink, yes]


def test_the_goal_is_the_cap():
    """Red if MAX_FALSE_ACCEPT (speech/intent_calibration.py) goes back under the 0.01 goal, e.g. to 0.0075, or
    synthesised speech gets a cap other than its own goal (97 % rejected)."""
    assert MAX_FALSE_ACCEPT == 0.01 and caps() == {REAL: 0.01, SYNTHETIC: 0.03}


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


@pytest.mark.parametrize("near_misses_from, over", [(SYNTHETIC, False), (REAL, True)])
def test_synthesised_near_misses_are_held_to_their_own_goal_real_speakers_to_theirs(near_misses_from, over):
    """Two near-misses in 100 heard as yes at 0.55: from synthesised voices that is within their 0.03 goal, so the
    threshold stays low enough (0.5) for the quiet synthesised yeses; from real speakers it is over 0.01, so the
    threshold climbs over 0.55.  Red if choose_threshold holds every source to one cap (``cap(source)``)."""
    samples = ([sample("yes:yes", REAL)] * 10 + [sample("other:down", REAL)] * 98 + [sample("yes:yes")] * 10
               + [sample("other:yet")] * 98 + [sample("other:yet", near_misses_from)] * 2)
    p = np.array([row(yes=0.9, other=0.1)] * 10 + [row(other=1.0)] * 98 + [row(yes=0.5, other=0.2, no=0.3)] * 10
                 + [row(other=1.0)] * 98 + [row(yes=0.55, other=0.45)] * 2)
    threshold, _ = choose_threshold(samples, CLASSES, p)
    assert (threshold > 0.55) == over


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


# The word model: the single words yes / no, learned from real recordings only, raising their phrase classes.

def test_the_word_model_raises_only_its_own_words_phrase_class_and_never_lowers_it():
    """Red if intent_model.raised takes the lower of the two beliefs (np.minimum) or raises another class."""
    p = np.array([row(other=0.7, yes=0.3), row(other=0.1, yes=0.9)])
    q = np.array([[0.9, 0.0, 0.1], [0.2, 0.0, 0.8]])                     # the word model: yes, no, other
    out = raised(CLASSES, p, ["yes", "no", "other"], q)
    assert np.allclose(out.sum(axis=1), 1.0)
    assert out[0, CLASSES.index("yes:yes")] > out[0, CLASSES.index("other:yet")]       # raised to 0.9, renormalised
    assert np.allclose(out[1], p[1])                                                    # already surer: untouched


def test_the_word_model_learns_from_the_real_recordings_only():
    """Synthesised "yes" sits where real people's "no" is: a word model that learned from it would hear a real "no"
    as yes.  Red if fit_words stops keeping only ``s.source == REAL`` samples."""
    rng = np.random.default_rng(1)
    centres = {"yes:yes": np.r_[4.0, 0.0], "no:no": np.r_[0.0, 4.0], "other:down": np.r_[-4.0, -4.0]}
    samples, x = [], []
    for label, centre in centres.items():
        for k in range(30):
            samples.append(sample(label, REAL, f"speaker{k}"))
            x.append(rng.normal(centre, 0.5))
    for k in range(300):                                          # many synthesised yeses, at the real "no"
        samples.append(sample("yes:yes", SYNTHETIC, "voice"))
        x.append(rng.normal(centres["no:no"], 0.5))
    x = np.c_[np.array(x), np.zeros((len(x), 94))]                # the mean pool's 96 numbers
    words = fit_words(samples, x, ("mean",))
    heard = words.probabilities(np.r_[centres["no:no"], np.zeros(94)])[0]
    assert words.classes[int(np.argmax(heard))] == NO


def test_a_stored_word_model_reads_back_and_needs_the_mean_pool():
    """Red if IntentModel.to_dict drops ``words`` or from_dict stops refusing a word model without the mean pool."""
    phrases = SoftmaxModel(CLASSES, np.zeros(96), np.ones(96), np.zeros((97, 4)))
    words = SoftmaxModel([YES, NO, "other"], np.zeros(96), np.ones(96), np.zeros((97, 3)))
    model = IntentModel(phrases, 0.5, ("mean",), words=words)
    again = IntentModel.from_dict(model.to_dict())
    assert again.words is not None and again.words.classes == [YES, NO, "other"]
    with pytest.raises(ValueError, match="words"):
        IntentModel.from_dict({**model.to_dict(), "pools": ["max"]})


def test_calibrations_verdicts_are_the_recognisers_decisions():
    """Calibration judges thresholds with verdicts (all rows at once); the recogniser decides with decide, row by row.
    Red if the two part ways (say verdicts forgets that an intent must also beat other)."""
    rng = np.random.default_rng(3)
    p = rng.dirichlet(np.ones(len(CLASSES)) * 0.5, size=400)
    for context in (YES_NO_INTENTS, ("pink", "repeat", "wait"), ("yes",)):
        for threshold in (0.3, 0.5, 0.8):
            expected = [decide(CLASSES, row, context, threshold)[0] for row in p]
            assert verdicts(CLASSES, p, context, threshold) == expected
