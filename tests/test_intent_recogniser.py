"""Speech to intent, decoded for real: phrases synthesised by espeak-ng and flite, real recordings, the shipped model.

Each test names the line whose breaking turns it red.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from dialogue.answers import NO, NOT_UNDERSTOOD, YES, YES_NO, Context, context
from dialogue.config import DialogueLibrary
from hrc.cli import main
from kit.errors import InputError
from speech import pooling, synthetic
from speech.asr import YesNoRecognizer
from speech.audio_source import read_wav
from speech.phrase_eval import REJECT, read_phrase_set, tally, PhraseCase
from speech.softmax import SoftmaxModel

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "data" / "dialogues_examples"
DEV = Path(os.environ.get("HRC_SPEECH_DEV", ROOT.parent / "shared" / "speech_commands_dev"))
needs_dev = pytest.mark.skipif(not (DEV / "yes").is_dir(), reason=f"no real recordings at {DEV}")


@pytest.fixture(scope="module")
def recogniser():
    with YesNoRecognizer() as shared:            # the model loads once for the module
        yield shared


@pytest.fixture(scope="module")
def which_part() -> Context:
    return DialogueLibrary([EXAMPLES]).require("which_part").context("which")


def heard(recogniser, text: str, voice: str, asked: Context = YES_NO, rate: int = 160) -> str:
    return recogniser.decode(synthetic.spoken(synthetic.Take(text, voice, rate)), asked).intent


@pytest.mark.parametrize("text, voice, meant", [
    ("sure", "en-US", YES), ("of course", "en-GB-scotland+f3", YES), ("go ahead", "en", YES),
    ("yes please", "flite:slt", YES), ("no thanks", "en-US+m3", NO), ("not now", "en-GB-x-rp", NO),
    ("nope", "flite:rms", NO),
])
def test_phrases_that_mean_yes_or_no_are_understood(recogniser, text, voice, meant):
    """Red if the intent model's phrase classes are not summed into their intent (intent_model.narrow)."""
    assert heard(recogniser, text, voice) == meant


@pytest.mark.parametrize("text, voice", [("yesterday", "en-US"), ("nobody", "en-GB-scotland"),
                                         ("i don't know", "en-US+f3"), ("yes and no", "en")])
def test_near_misses_are_not_understood(recogniser, text, voice):
    """Red if the order-aware pools are dropped (pooling.pooled) or near-misses leave the corpus (near_misses.yaml)."""
    assert heard(recogniser, text, voice) == NOT_UNDERSTOOD


def test_a_dialogue_with_its_own_intents_is_understood_in_its_context(recogniser, which_part):
    """Red if decode ignores the context it is given (asr.YesNoRecognizer.decode -> require(context))."""
    assert heard(recogniser, "the pink one", "en-US", which_part) == "pink"
    assert heard(recogniser, "the yellow bar", "en-GB-scotland", which_part) == "yellow"


def test_speech_outside_the_context_is_not_understood(recogniser, which_part):
    """'yellow' is an intent of which_part, not of a yes / no question: red if the probability of intents outside
    the context is not given to other (intent_model.narrow)."""
    pcm = synthetic.spoken(synthetic.Take("yellow", "en-US", 160))
    assert recogniser.decode(pcm, which_part).intent == "yellow"
    assert recogniser.decode(pcm, YES_NO).intent == NOT_UNDERSTOOD
    sure = synthetic.spoken(synthetic.Take("sure", "en-US", 160))
    assert recogniser.decode(sure, which_part).intent == NOT_UNDERSTOOD


def test_an_intent_the_model_never_learned_is_one_line_naming_it_and_the_command(recogniser):
    """Red if IntentModel.require stops checking the context's intents against its classes."""
    unknown = context("fruit", {"banana": ("a banana",)})
    with pytest.raises(InputError, match=r"intent 'banana'.*hrc asr calibrate --dialogues DIR") as err:
        recogniser.decode(np.zeros(16000, dtype=np.int16), unknown)
    assert "\n" not in str(err.value)


@needs_dev
def test_real_recordings_are_heard_as_their_intent(recogniser):
    """Real speakers: red if the real clips leave the corpus (intent_corpus.real_rows)."""
    for folder, expected in (("yes", YES), ("no", NO)):
        clips = sorted((DEV / folder).glob("*.wav"))[:6]
        assert sum(recogniser.decode(read_wav(p)).intent == expected for p in clips) >= 5
    others = sorted((DEV / "oov").glob("*.wav"))[:10] + sorted((DEV / "silence").glob("*.wav"))[:4]
    assert sum(recogniser.decode(read_wav(p)).intent in (YES, NO) for p in others) <= 1


def test_decode_prints_the_intent_in_the_context_asked(tmp_path, capsys):
    """Red if --context is not passed on to the recogniser (hrc/commands/asr.py run_decode)."""
    wav = tmp_path / "pink.wav"
    from speech.audio_source import write_wav
    write_wav(wav, synthetic.spoken(synthetic.Take("the pink one", "en-US", 160)))
    assert main(["asr", "decode", str(wav), "--context", "pink,yellow", "--dialogues", str(EXAMPLES)]) == 0
    assert ": pink (" in capsys.readouterr().out
    assert main(["asr", "decode", str(wav)]) == 0
    assert ": not_understood (" in capsys.readouterr().out
    assert main(["asr", "decode", str(wav), "--context", "banana"]) == 2
    assert "no intent 'banana'" in capsys.readouterr().err


def test_order_survives_pooling_where_the_mean_forgets_it():
    """Red if the thirds pool is dropped: reversed frames have the same mean but not the same pooled vector."""
    frames = np.random.default_rng(0).normal(size=(12, 96))
    assert np.allclose(pooling.pooled(frames, ("mean",)), pooling.pooled(frames[::-1], ("mean",)))
    assert not np.allclose(pooling.pooled(frames), pooling.pooled(frames[::-1]))
    assert pooling.pooled(frames).shape == (pooling.size(pooling.POOLS),)


def test_a_packed_model_reads_back_the_same():
    x = np.random.default_rng(1).normal(size=(60, 5))
    labels = ["yes:yes", "other:x", "no:no"] * 20
    model = SoftmaxModel.fit_lda(x, labels, sorted(set(labels)))
    again = SoftmaxModel.from_dict(json.loads(json.dumps(model.to_dict(packed=True))), features=5)
    assert np.allclose(again.probabilities(x), model.probabilities(x), atol=1e-5)


def test_a_phrase_set_with_a_meaning_outside_its_context_is_refused(tmp_path):
    bad = tmp_path / "set.yaml"
    bad.write_text("context: [yes, no]\nphrases:\n  the pink one: pink\n")
    with pytest.raises(InputError, match="set.yaml: phrase 'the pink one' means 'pink'"):
        read_phrase_set(bad, {**DialogueLibrary([EXAMPLES]).intents()})


def test_the_tally_counts_an_answer_heard_as_its_opposite():
    take = synthetic.Take("sure", "en-US")
    cases = [PhraseCase(take, YES), PhraseCase(take, YES), PhraseCase(take, REJECT)]
    report = tally(cases, [YES, NO, NOT_UNDERSTOOD])
    assert (report["understood"], report["opposite"], report["rejected"]) == (1, 1, 1)


@pytest.mark.slow
@needs_dev
def test_calibration_is_deterministic_and_learns_a_new_dialogue_with_no_recording(tmp_path, capsys):
    """Two quick calibrations give the same bytes, and which_part's intents (never recorded) get a model."""
    first, second = tmp_path / "a.yaml", tmp_path / "b.yaml"
    for out in (first, second):
        assert main(["asr", "calibrate", str(DEV), "--intents-only", "--quick", "--dialogues", str(EXAMPLES),
                     "--out", str(out)]) == 0
    assert first.read_bytes() == second.read_bytes()
    from speech.asr_params import Calibration
    model = Calibration.load(first).check().intent_model()
    assert {"pink", "yellow", "either", YES, NO, "repeat", "wait"} <= set(model.intents)
    assert "yesterday" in model.phrases["other"]
