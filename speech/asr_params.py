"""The recogniser's decision numbers, as learned by ``hrc asr calibrate``.

They ship as data (asr_calibration.yaml beside this module), not code
constants, so recalibrating on new recordings changes no code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from kit.errors import InputError
from kit.outputs import write_atomically
from kit.schema import load
from dialogue.answers import NO, YES
from .embedding import EMBEDDING_SIZE, Preparation
from .calibration_schema import FEATURE_NAMES, CalibrationFile, mllr_numbers
from .intent_model import IntentModel
from .softmax import OTHER, SoftmaxModel

CALIBRATION_FILE = Path(__file__).with_name("asr_calibration.yaml")
EMBEDDING, FUSED = "embedding", "fused"
#: what the fused recogniser takes of PocketSphinx, beside the embedding: its calibrated belief in each answer
PS_FUSED_FEATURES = ("ps_yes", "ps_no")
# What DecoderCore measures for each clip (plus the caller's "level"): FEATURE_NAMES, from the schema.


class CalibrationError(InputError):
    """A calibration file that cannot be used; the message names file, line and field."""


class _BlockDumper(yaml.SafeDumper):
    """Writes a multi-line string (the MLLR transform) as a readable block."""


_BlockDumper.add_representer(str, lambda dumper, text: dumper.represent_scalar(
    "tag:yaml.org,2002:str", text, style="|" if "\n" in text else None))
_BlockDumper.add_representer(list, lambda dumper, items: dumper.represent_sequence(
    "tag:yaml.org,2002:seq", items, flow_style=all(isinstance(v, (int, float)) for v in items) and bool(items)))


@dataclass
class Calibration:
    """What was learned on the calibration speakers; see asr_calibration.yaml."""

    energy_gate_dbfs: float = -45.0
    trim_relative_db: float = 35.0
    trim_margin_s: float = 0.2
    decoder_options: dict = field(default_factory=dict)
    garbage_words: list[str] = field(default_factory=list)
    garbage_word_prob: float = 1e-6
    features: list[str] = field(default_factory=lambda: ["word_ascore"])
    models: dict = field(default_factory=lambda: {w: {"weights": [0.3], "bias": 7.5} for w in (YES, NO)})
    threshold: float = 0.5
    mllr_matrix: str | None = None      # an MLLR transform of the acoustic model (see asr_adapt.py)
    embedding: dict | None = None       # the speech-embedding recogniser: preparation, model, threshold
    fused: dict | None = None           # the fused recogniser: model over the embedding and PocketSphinx, threshold
    intents: dict | None = None         # the intent model (intent_model.py): pools, model, threshold, phrases
    source: str = "defaults"

    @classmethod
    def load(cls, path: str | Path = CALIBRATION_FILE) -> "Calibration":
        """A calibration file through the safe loader and :class:`CalibrationFile`; bad input is one line."""
        data = load(CalibrationFile, path, "calibration file", CalibrationError)
        calibration = cls(**data.model_dump(exclude_none=False))
        try:
            return calibration.check()
        except ValueError as err:
            raise CalibrationError(f"{path}: {' '.join(str(err).split())}; recalibrate with 'hrc asr calibrate DIR'") from None

    def save(self, path: str | Path = CALIBRATION_FILE) -> None:
        header = "# Written by 'hrc asr calibrate'; the numbers YesNoRecognizer decides with.\n"
        text = header + yaml.dump(self.__dict__, Dumper=_BlockDumper, sort_keys=False, width=100)
        write_atomically(path, lambda temporary: temporary.write_text(text))

    def check(self) -> "Calibration":
        """Raise ValueError naming the first thing a decision could not use."""
        unknown = [f for f in self.features if f not in FEATURE_NAMES]
        if unknown:
            raise ValueError(f"unknown feature {unknown[0]!r}; known: {', '.join(FEATURE_NAMES)}")
        for word in (YES, NO):
            model = self.models.get(word) if isinstance(self.models, dict) else None
            if not model or len(model.get("weights", [])) != len(self.features) or "bias" not in model:
                raise ValueError(f"models.{word} needs a bias and one weight per feature ({len(self.features)})")
        if self.mllr_matrix is not None:
            mllr_numbers(self.mllr_matrix)
        if self.fused is not None:
            self.answer_model(FUSED, EMBEDDING_SIZE + len(PS_FUSED_FEATURES))
        if self.intents is not None:
            self.intent_model()
        return self

    def intent_model(self) -> IntentModel:
        """The model the embedding recogniser decides with (the fused one too, for intents beyond yes and no)."""
        if not isinstance(self.intents, dict):
            raise ValueError("intents: no intent model; learn one with 'hrc asr calibrate'")
        try:
            return IntentModel.from_dict(self.intents)
        except ValueError as err:
            raise ValueError(f"intents: {err}") from None

    def answer_model(self, name: str, features: int | None = None) -> tuple["SoftmaxModel", float]:
        """The yes / no / other model of the ``fused`` recogniser, and its threshold."""
        section = getattr(self, name)
        if not isinstance(section, dict):
            raise ValueError(f"{name}: no model; learn one with 'hrc asr calibrate DIR'")
        try:
            model = SoftmaxModel.from_dict(section.get("model") or {}, features)
        except ValueError as err:
            raise ValueError(f"{name}.model {err}") from None
        if model.classes != [YES, NO, OTHER]:
            raise ValueError(f"{name}.model: classes must be {[YES, NO, OTHER]}, not {model.classes}")
        threshold = section.get("threshold")
        if not isinstance(threshold, (int, float)) or not 0 < threshold < 1:
            raise ValueError(f"{name}.threshold {threshold!r}: give a probability between 0 and 1")
        return model, float(threshold)

    def preparation(self) -> Preparation:
        """How the embedding recogniser's audio was prepared when it learned (the same at run time)."""
        known = set(Preparation.__dataclass_fields__)
        stored = (self.embedding or {}).get("preparation") or {}
        return Preparation(**{k: float(v) for k, v in stored.items() if k in known})

    def probability(self, word: str, features: dict) -> float:
        """How likely the clip really is ``word``, from the decoder's scores."""
        model = self.models[word]
        z = model["bias"] + sum(w * features[name] for name, w in zip(self.features, model["weights"]))
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))
