"""The recogniser's calibration file (speech/asr_calibration.yaml) as a schema.

``hrc asr calibrate`` writes it; ``--calibration FILE`` reads a user's.
Both go through the safe YAML loader and this schema, so a string where
a number goes, NaN, an out-of-range threshold or an alias bomb is one
line naming the file, the line and the field, before any worker starts.
:meth:`speech.asr_params.Calibration.check` then checks that the shapes
fit together (one weight per feature, models of the right size).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from kit.schema import Bounds, Schema, Text, number

WEIGHT = Bounds(-1e9, 1e9)
PROBABILITY = Bounds(0.0, 1.0)
OPEN_PROBABILITY = Bounds(0.0, 1.0, low_open=True, high_open=True)
DBFS = Bounds(-120.0, 0.0)
RELATIVE_DB = Bounds(0.0, 120.0)
MARGIN_S = Bounds(0.0, 5.0)
WINDOW_S = Bounds(0.05, 10.0)
PAD_S = Bounds(0.0, 5.0)
PEAK = Bounds(0.0, 1.0, low_open=True)
SCALE = Bounds(0.0, 1e9, low_open=True)
GARBAGE_PROB = Bounds(0.0, 1.0, low_open=True)
FEATURE_NAMES = ("word_ascore", "word_frames", "utt_score", "first_phone_frames", "first_phone_score",
                 "worst_phone_score", "shortest_phone_frames", "aligned", "competitor_logit", "competitor_won",
                 "level", "nbest_margin", "nbest_has")
Weight = number(WEIGHT)
Word = Annotated[str, Field(min_length=1, max_length=40, pattern=r"^[a-z']+$")]



def mllr_numbers(text: str) -> list[float]:
    """The numbers of an MLLR file; ValueError unless it is one class of 3 streams of 13."""
    numbers = [float(token) for token in str(text).split()]
    expected = 2 + 3 * (1 + 13 * 13 + 13 + 13)
    if len(numbers) != expected or numbers[:3] != [1, 3, 13]:
        raise ValueError(f"mllr_matrix: expected one class of 3 streams of 13 ({expected} numbers), "
                         f"got {len(numbers)}; recalibrate with 'hrc asr calibrate DIR'")
    return numbers

class WordModel(Schema):
    """PocketSphinx's logistic model of one answer word over the features."""

    weights: list[Weight] = Field(max_length=len(FEATURE_NAMES), description="one weight per feature")
    bias: Weight = Field(description="the model's bias")


class SoftmaxFile(Schema):
    """A yes / no / other logistic model over standardised inputs."""

    classes: list[Annotated[str, Field(max_length=40)]] = Field(min_length=2, max_length=10, description="`yes`, `no`, `other`")
    mean: list[Weight] = Field(max_length=1000, description="each input's mean")
    scale: list[number(SCALE)] = Field(max_length=1000, description="each input's scale (above 0)")
    weights: list[Annotated[list[Weight], Field(max_length=10)]] = Field(
        max_length=1001, description="one row per input and one for the bias, one column per class")


class PreparationFile(Schema):
    """How a segment was prepared for the embedding model when it learned."""

    trim_relative_db: RELATIVE_DB.typed(default=35.0, description="keep what is this close to the loudest, dB")
    trim_margin_s: MARGIN_S.typed(default=0.2, description="and this much either side, s")
    window_s: WINDOW_S.typed(default=1.2, description="the loudest stretch kept, s")
    peak: PEAK.typed(default=0.5, description="the peak the samples are scaled to (full scale 1)")
    pad_s: PAD_S.typed(default=0.5, description="zeros each side, s")


class AnswerModelFile(Schema):
    """The `embedding` or `fused` recogniser: its model and threshold."""

    model: SoftmaxFile = Field(description="the yes / no / other model")
    threshold: OPEN_PROBABILITY.typed(description="below this probability: not understood")
    preparation: PreparationFile | None = Field(None, description="how segments are prepared (the embedding recogniser)")


class EmbeddingFile(Schema):
    """How the embedding recognisers prepare a segment."""

    preparation: PreparationFile | None = Field(None, description="how segments are prepared for the embedding model")


Packed = Annotated[str, Field(max_length=4_000_000, pattern=r"^[A-Za-z0-9+/=]*$")]


class PackedSoftmaxFile(Schema):
    """A softmax of many classes with its numbers packed as base64 of little-endian float32."""

    classes: list[Annotated[str, Field(max_length=200)]] = Field(min_length=2, max_length=5000,
                                                                 description="'intent:phrase' names")
    packed: Literal["float32-base64"] = Field(description="how the numbers are stored")
    shape: list[Annotated[int, Field(ge=1, le=100_000)]] = Field(min_length=2, max_length=2,
                                                                 description="rows (features + 1) x classes")
    mean: Packed = Field(description="feature means")
    scale: Packed = Field(description="feature scales")
    weights: Packed = Field(description="weights, row-major")


class IntentsFile(Schema):
    """The intent model (speech/intent_model.py): pools, the phrase softmax, the threshold."""

    pools: list[Literal["mean", "thirds", "max", "duration"]] = Field(min_length=1, max_length=4,
                                                                      description="how the frames are pooled")
    threshold: OPEN_PROBABILITY.typed(
        description="below this probability: not understood (the yes / no question, and any context not in thresholds)")
    thresholds: dict[Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*(,[a-z][a-z0-9_]*)*$", max_length=2000)],
                     number(OPEN_PROBABILITY)] = Field(
        {}, max_length=1000, description="each question's context (its intents, sorted, comma-separated): "
                                         "the threshold chosen out of fold for it")
    model: PackedSoftmaxFile = Field(description="the phrase classes' softmax")
    words: SoftmaxFile | None = Field(None, description="the word model: yes / no / other over the mean pool, learned "
                                                        "from real recordings; raises the phrase classes yes:yes and "
                                                        "no:no to its belief")


class CalibrationFile(Schema):
    """The numbers the yes / no recognisers decide with (`speech/asr_calibration.yaml`, `hrc asr calibrate --out`)."""

    energy_gate_dbfs: DBFS.typed(default=-45.0, description="segments quieter than this are no speech, dBFS")
    trim_relative_db: RELATIVE_DB.typed(default=35.0, description="PocketSphinx: trim what is quieter, dB")
    trim_margin_s: MARGIN_S.typed(default=0.2, description="PocketSphinx: margin kept either side, s")
    decoder_options: dict[Annotated[str, Field(pattern=r"^-?[a-z_]{1,40}$")], str | int | float | bool] = Field(
        {}, max_length=50, description="extra PocketSphinx options")
    garbage_words: list[Word] = Field([], max_length=10_000, description="confusable words PocketSphinx may hear instead")
    garbage_word_prob: GARBAGE_PROB.typed(default=1e-6, description="their prior probability")
    features: list[Literal[FEATURE_NAMES]] = Field(["word_ascore"], min_length=1, max_length=len(FEATURE_NAMES),
                                                   description="what PocketSphinx's word models look at")
    models: dict[Literal["yes", "no"], WordModel] = Field(
        default_factory=lambda: {w: WordModel(weights=[0.3], bias=7.5) for w in ("yes", "no")},
        description="PocketSphinx's model of each answer word")
    threshold: PROBABILITY.typed(default=0.5, description="PocketSphinx: below this, not understood")
    mllr_matrix: Annotated[str, Field(max_length=200_000)] | None = Field(None, description="an MLLR transform of the acoustic model")
    embedding: EmbeddingFile | None = Field(None, description="how the embedding recognisers prepare audio")
    fused: AnswerModelFile | None = Field(None, description="the embedding and PocketSphinx fused")
    intents: IntentsFile | None = Field(None, description="the intent model of the embedding (default) recogniser")
    source: Text = Field("defaults", description="what it was learned from")

    @field_validator("mllr_matrix")
    @classmethod
    def _mllr(cls, text: str | None) -> str | None:
        if text is not None:
            mllr_numbers(text)  # a ValueError saying what is wrong
        return text
