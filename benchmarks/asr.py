"""Yes/no recognition on real people: every recogniser side by side, in one run.

    hrc bench asr [--splits 30] [--quick] [--json]

All figures come from ../shared/speech_commands_dev (real recordings, CC
BY 4.0, read from there, never copied into the repository):

1. held out: the report half of the speakers, which calibration never
   heard, decoded clip by clip by each recogniser in turn (so all see the
   same machine load): fused, embedding, PocketSphinx, and the paper's
   plain ``yes | no``;
2. speaker cross-validation: the embedding model (``--fused-cv``: and
   the fused one) relearned on a random half of the dev speakers and
   judged on the other half, as many times as ``--splits`` says;
3. noise: the report half with white and with babble noise at 10 dB SNR
   (babble: twelve other calibration speakers' non-answer words at once);
4. espeak-ng: every English voice at three rates, yes and no, spoken the
   way a scenario's ``say:`` answer is, and the audio fixtures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
DEV = Path(os.environ.get("HRC_SPEECH_DEV", ROOT.parent / "shared" / "speech_commands_dev"))
TARGETS = {"accuracy": ">= 0.985", "false_accept": "<= 0.01", "ms_per_clip": "< 30 (default recogniser)",
           "noise_10db": "accuracy >= 0.95, false accepts <= 0.02", "espeak": ">= 97 % right, 0 opposite"}
RECOGNISERS = ("fused", "embedding", "pocketsphinx", "plain")
NOISE_SNR_DB = 10.0


def recognizers():
    from speech.asr import YesNoRecognizer

    return {name: YesNoRecognizer("plain") if name == "plain" else YesNoRecognizer(recogniser=name)
            for name in RECOGNISERS}


def side_by_side(clips: dict[str, list], load, label: str) -> dict[str, dict]:
    """Each clip through every recogniser in turn; ``load(folder, path)`` gives its samples."""
    from speech.asr_eval import stderr_progress, summarise

    confusion = {name: {f: Counter() for f in clips} for name in RECOGNISERS}
    seconds = dict.fromkeys(RECOGNISERS, 0.0)
    total = sum(len(p) for p in clips.values())
    progress = stderr_progress(label)
    done = 0
    live = recognizers()
    try:
        for r in live.values():
            r.warm_up()
        for folder, paths in clips.items():
            for path in paths:
                pcm = load(folder, path)
                for name, recognizer in live.items():
                    t0 = time.perf_counter()
                    confusion[name][folder][recognizer.decode(pcm).word] += 1
                    seconds[name] += time.perf_counter() - t0
                done += 1
                progress(done, total)
    finally:
        for r in live.values():
            r.close()
    return {name: summarise(confusion[name], seconds[name], total) for name in RECOGNISERS}


def held_out() -> dict[str, dict]:
    from speech.asr_eval import REPORT, labelled_clips
    from speech.audio_source import read_wav

    return side_by_side(labelled_clips(DEV, REPORT), lambda folder, path: read_wav(path), "held out")


def in_noise(kind: str) -> dict[str, dict]:
    """The report half with noise the recognisers never learned from (a seed of its own)."""
    from speech import noise
    from speech.asr_eval import CALIBRATION, REPORT, labelled_clips
    from speech.audio_source import read_wav

    clips = labelled_clips(DEV, REPORT)
    talk = [read_wav(p) for f, paths in labelled_clips(DEV, CALIBRATION).items() if f == "oov" for p in paths]
    answer_power = float(np.median([noise.power(read_wav(p)) for p in clips["yes"] + clips["no"]]))
    rng = np.random.default_rng(1010)

    def noisy(folder: str, path) -> np.ndarray:
        pcm = read_wav(path)
        sound = noise.white(len(pcm), rng) if kind == "white" else noise.babble(talk, len(pcm), rng)
        return noise.mix(pcm, sound, NOISE_SNR_DB, answer_power if folder == "silence" else None)

    return side_by_side(clips, noisy, f"{kind} noise")


def cross_validation(splits: int, fused: bool = False) -> dict[str, dict]:
    """The embedding (and with ``fused``, the fused) model relearned on random halves of the dev speakers.

    Each split learns exactly as ``hrc asr calibrate`` does (noisy copies,
    speaker-folded out-of-fold threshold) on one half and is judged on the
    other half's recordings as they are.  The fused inputs need PocketSphinx
    on every clip and copy (slow), and its part uses the shipped MLLR
    transform, learned on the calibration half, so the fused figure is
    slightly flattered; the embedding's is not.
    """
    from speech.asr_calibration import embedding_rows

    if fused:
        from speech.asr_calibration import clip_rows
        from speech.asr_eval import ALL
        from speech.asr_params import Calibration

        rows, vectors = clip_rows(DEV, ALL, Calibration.load())
    else:
        rows, vectors = embedding_rows(DEV)
    speakers = np.array(sorted({r["speaker"] for r in rows}))
    rng = np.random.default_rng(2026)
    figures: dict[str, list] = {"embedding": [], "fused": []} if fused else {"embedding": []}
    for _ in range(splits):
        half = set(rng.choice(speakers, len(speakers) // 2, replace=False))
        train = [i for i, r in enumerate(rows) if r["speaker"] in half]
        test = [i for i, r in enumerate(rows) if r["speaker"] not in half and r["noise"] is None]
        for name in figures:
            x_train, x_test = _split_inputs(name, rows, vectors, train, test)
            figures[name].append(_judge([rows[i] for i in train], x_train, [rows[i] for i in test], x_test))
    return {name: {"splits": splits, "accuracy_mean": round(float(np.mean([a for a, _ in f])), 4),
                   "accuracy_sd": round(float(np.std([a for a, _ in f])), 4),
                   "false_accept_mean": round(float(np.mean([b for _, b in f])), 4),
                   "false_accept_sd": round(float(np.std([b for _, b in f])), 4)} for name, f in figures.items()}


def _split_inputs(name: str, rows, vectors, train: list[int], test: list[int]):
    """What the named model learns from and is judged on, for one split."""
    if name == "embedding":
        return vectors[train], vectors[test]
    from speech.asr import ps_fused_features
    from speech.asr_calibration import _models, _probability, clean, fused_inputs, out_of_fold

    train_rows = [rows[i] for i in train]
    ps_models = _models(clean(train_rows), 3.0)
    ps_test = [ps_fused_features(rows[i]["word"], _probability(ps_models[rows[i]["word"]], rows[i])
                                 if rows[i]["word"] else 0.0) for i in test]
    return (fused_inputs(train_rows, vectors[train], out_of_fold(clean(train_rows), 3.0, apply_to=train_rows)),
            np.c_[vectors[test], ps_test])


def _judge(train_rows, x_train, test_rows, x_test) -> tuple[float, float]:
    """(accuracy, false accepts) on the test rows of a model learned as calibration learns it."""
    from speech.asr_calibration import answer_model, as_scored, rates
    from speech.softmax import SoftmaxModel

    learned, _ = answer_model(train_rows, x_train)
    model = SoftmaxModel.from_dict(learned["model"])
    p = model.probabilities(x_test)
    verdicts = [(model.classes[j], float(row[j])) for row, j in zip(p, p.argmax(axis=1))]
    return rates(*as_scored(test_rows, verdicts), learned["threshold"])


def espeak_sweep(rates=(130, 175, 220)) -> dict[str, dict]:
    """Every English espeak-ng voice (its own, not MBROLA's) at three rates, yes and no, as a scenario speaks them."""
    import subprocess

    from hrc.answers import synthesise
    from hrc.scenario import SpokenAnswer
    from speech.listener import ReplayListener

    lines = subprocess.run(["espeak-ng", "--voices=en"], capture_output=True, text=True, check=True).stdout.splitlines()
    voices = sorted({ln.split()[1] for ln in lines[1:] if not ln.split()[4].startswith("mb/")} - {"variant"})
    with tempfile.TemporaryDirectory() as folder:
        wavs = {(v, r, t): synthesise(SpokenAnswer(text=t, voice=v, rate=r), Path(folder) / f"{v}_{r}_{t}.wav")
                for v in voices for r in rates for t in ("yes", "no")}
        out = {}
        for name, recognizer in recognizers().items():
            with recognizer:
                heard = {k: ReplayListener([w], recognizer=recognizer).listen().word for k, w in wavs.items()}
            wrong = {f"{v} {r} {t}": w for (v, r, t), w in heard.items() if w != t}
            out[name] = {"combinations": len(heard), "right": len(heard) - len(wrong),
                         "opposite": sum(w in ("yes", "no") for w in wrong.values()), "wrong": wrong}
    return out


def fixtures_check() -> dict:
    from speech.asr import YesNoRecognizer
    from speech.listener import ReplayListener

    clips = yaml.safe_load((ROOT / "audio_fixtures" / "manifest.yaml").read_text())["clips"]
    expected = {"yes": {"yes"}, "no": {"no"}, "other": {"not_understood", "no_speech"}, "silence": {"no_speech"}}
    with YesNoRecognizer() as recognizer:
        listener = ReplayListener([ROOT / "audio_fixtures" / c["file"] for c in clips], recognizer=recognizer)
        wrong = [c["file"] for c in clips if listener.listen().word not in expected[c["says"]]]
    return {"clips": len(clips), "wrong": wrong}


def _table(title: str, figures: dict[str, dict]) -> str:
    lines = [title, f"  {'recogniser':<13} {'accuracy':>8} {'yes':>6} {'no':>6} {'false_acc':>9} {'oov':>6} "
                    f"{'silence':>7} {'ms/clip':>8}"]
    for name, r in figures.items():
        fa = r["false_accept_by_folder"]
        lines.append(f"  {name:<13} {r['accuracy']:>8.3f} {r['folders']['yes']['rate']:>6.3f} "
                     f"{r['folders']['no']['rate']:>6.3f} {r['false_accept']:>9.3f} {fa.get('oov', float('nan')):>6.3f} "
                     f"{fa.get('silence', float('nan')):>7.3f} {r['ms_per_clip']:>8.1f}")
    return "\n".join(lines)


def report(figures: dict) -> str:
    lines = [f"real recordings: {DEV}; targets {TARGETS}", _table("held-out speakers (report half):", figures["held_out"])]
    default = figures["held_out"]["embedding"]["ms_per_clip"]
    lines.append("  time against the plain grammar, clip by clip: " + ", ".join(
        f"{n} {r['ms_per_clip'] / figures['held_out']['plain']['ms_per_clip']:.2f}x" for n, r in figures["held_out"].items()
        if n != "plain") + f" (embedding {default:.1f} ms/clip on one thread)")
    for name, cv in figures.get("cross_validation", {}).items():
        lines.append(f"speaker cross-validation, {name}: accuracy {cv['accuracy_mean']:.3f} +- {cv['accuracy_sd']:.3f}, "
                     f"false accepts {cv['false_accept_mean']:.3f} +- {cv['false_accept_sd']:.3f} "
                     f"({cv['splits']} random speaker halves)")
    for kind in ("white", "babble"):
        if kind in figures.get("noise", {}):
            lines.append(_table(f"report half, {kind} noise at {NOISE_SNR_DB:g} dB SNR:", figures["noise"][kind]))
    for name, sweep in figures.get("espeak", {}).items():
        lines.append(f"espeak-ng voices x rates x yes/no, {name}: {sweep['right']}/{sweep['combinations']} right, "
                     f"{sweep['opposite']} as the opposite answer" + (f"; missed {sorted(sweep['wrong'])}" if sweep["wrong"] else ""))
    fixtures = figures["fixtures"]
    lines.append(f"audio fixtures through the replay path (default recogniser): "
                 f"{fixtures['clips'] - len(fixtures['wrong'])}/{fixtures['clips']} as labelled")
    return "\n".join(lines)


def measure(splits: int = 30, quick: bool = False, fused_cv: bool = False) -> dict:
    figures = {"held_out": held_out(), "fixtures": fixtures_check()}
    figures["cross_validation"] = cross_validation(5 if quick else splits, fused_cv)
    if not quick:
        figures["noise"] = {kind: in_noise(kind) for kind in ("white", "babble")}
        figures["espeak"] = espeak_sweep()
    return figures


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="hrc bench asr", description=__doc__.split("\n\n")[0])
    parser.add_argument("--splits", type=int, default=30, help="random speaker halves for cross-validation (default 30)")
    parser.add_argument("--quick", action="store_true", help="5 splits, no noise and no espeak-ng sweep")
    parser.add_argument("--fused-cv", action="store_true",
                        help="cross-validate the fused model too (decodes every clip and copy with PocketSphinx: slow)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON only")
    args = parser.parse_args(argv or [])
    if not (DEV / "yes").is_dir():
        print(f"asr: skipped: no real recordings at {DEV} (set HRC_SPEECH_DEV to a folder with yes/ no/ oov/ silence/)")
        return
    if args.splits < 1:
        raise SystemExit(f"hrc bench asr: --splits {args.splits}: give 1 or more")
    figures = measure(args.splits, args.quick, args.fused_cv)
    print(json.dumps(figures, indent=2) if args.json else report(figures))
    if not args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
