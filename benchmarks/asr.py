"""Speech to intent on real people and on voices never learned from: every recogniser side by side, in one run.

    hrc bench asr [--splits 30] [--quick] [--cache DIR] [--report-half] [--json]

Real recordings come from ../shared/speech_commands_dev (CC BY 4.0, read
from there, never copied into the repository).  The intent model is
relearned inside the benchmark exactly as ``hrc asr calibrate`` learns it
(the same corpus: real clips of all speakers with noisy copies, every
phrase of the shipped and example dialogues and the near-misses spoken by
every espeak-ng voice), minus what each figure holds out:

1. real speakers: speaker cross-validation, ``--splits`` splits (five
   speaker folds, reshuffled; each split learns on four fifths of the
   speakers and all the synthesised speech, and is judged on the other
   fifth's recordings as they are, in the yes / no question);
2. held-out voices: four folds of the eight espeak-ng voices (each learns
   on the real clips and six voices, and is judged on fresh takes of
   every phrase in the other two), in the yes / no question and in
   which_part's "the pink bar or the yellow bar?"; mean pooling against
   the order-aware pools on the same folds;
3. noise: white and babble at 6, 12, 18 and 24 dB SNR on the held-out
   speakers' clips and the held-out voices' phrases;
4. voices from elsewhere: flite's voices (nothing learned from them)
   through every recogniser as shipped, in the yes / no question, and
   the decoding speed;
5. the audio fixtures through the replay path, and with
   ``--report-half``, held out in the old sense: the report half of the
   speakers through fused, PocketSphinx and the paper's plain grammar
   (their numbers were learned on the calibration half).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
DEV = Path(os.environ.get("HRC_SPEECH_DEV", ROOT.parent / "shared" / "speech_commands_dev"))
EXAMPLES = ROOT / "data" / "dialogues_examples"
TARGETS = {"real": "accuracy >= 0.985 at false accepts <= 0.01",
           "voices": ">= 97 % in-context understood, >= 97 % others rejected, 0 opposite",
           "noise": "mean accuracy >= 0.95, false accepts <= 0.02", "speed": "< 30 ms per second of audio"}
RECOGNISERS = ("embedding", "fused", "pocketsphinx", "plain")
SNRS_DB = (6.0, 12.0, 18.0, 24.0)
NOISES = ("white", "babble")
VOICE_FOLDS = 4
TEST_TAKES = 1                      # fresh takes per held-out voice and phrase
#: noise is added to every this-many-th clean real clip and held-out voice take (each at 8 conditions)
NOISY_EVERY_CLIP, NOISY_EVERY_TAKE = 2, 8
#: voices of flite the PocketSphinx-based recognisers decode (each clip ~0.2 s of CPU); the embedding gets all
SLOW_RECOGNISER_VOICES = 2


def dialogues():
    """(intents, prompts, which_part's question context) of the shipped and example dialogues."""
    from hrc.commands.asr import dialogue_material

    intents, prompts, library = dialogue_material([str(EXAMPLES)])
    return intents, prompts, library.require("which_part").context("which")


class Features:
    """Pooled embeddings of sample audio, as calibration embeds them, cached on disk when a folder is given."""

    def __init__(self, cache: Path | None) -> None:
        from speech.asr_params import Calibration
        from speech.embedding import SpeechEmbedding

        self.embedding = SpeechEmbedding(Calibration.load().preparation())
        self.cache = cache

    def of(self, samples, label: str) -> np.ndarray:
        from speech.asr_eval import stderr_progress
        from speech.intent_calibration import embed

        return embed(samples, self.embedding, progress=stderr_progress(f"asr bench ({label})"), cache=self.cache)


def corpus(quick: bool, features: Features):
    """Calibration's samples and their pooled embeddings."""
    from speech.intent_corpus import babble_sources, learning_phrases, real_rows, real_samples, synthetic_samples

    intents, prompts, _ = dialogues()
    rows = real_rows(DEV, quick)
    positives, negatives = learning_phrases(intents, prompts)
    samples = real_samples(rows) + synthetic_samples(positives, negatives, babble_sources(rows), quick)
    return samples, features.of(samples, "corpus"), babble_sources(rows)


def _learn(samples, x, train, pools=None):
    """A model learned on the train samples (only the columns of ``pools``, default all) as calibration learns it,
    and its classes."""
    from speech import pooling
    from speech.intent_calibration import fit

    pools = pools or pooling.POOLS
    present = sorted({samples[i].label for i in train})
    return fit([samples[i] for i in train], x[train][:, _columns(pools)], present, pools=pools), present


def _columns(pools) -> np.ndarray:
    from speech import pooling

    spans = (pooling.columns(pooling.POOLS, pool) for pool in pools)
    return np.concatenate([np.arange(span.start, span.stop) for span in spans])


def real_cross_validation(samples, x, splits: int, threshold: float, noisy: dict | None = None) -> dict:
    """Speaker folds reshuffled; accuracy and false accepts on held-out speakers' clean recordings (and noisy ones)."""
    from speech.intent_calibration import YES_NO_INTENTS, rates, verdicts

    real = [i for i, s in enumerate(samples) if s.source == "real"]
    speakers = sorted({samples[i].group for i in real})
    rng = np.random.default_rng(2026)
    figures, by_noise = [], {}
    done = 0
    while done < splits:
        order = list(rng.permutation(speakers))
        for k in range(5):
            if done >= splits:
                break
            held = set(order[k::5])
            train = [i for i, s in enumerate(samples) if s.group not in held]
            test = [i for i in real if samples[i].group in held and samples[i].noise is None]
            model, present = _learn(samples, x, train)
            decided = verdicts(present, model.probabilities(x[test]), YES_NO_INTENTS, threshold)
            figures.append(rates([samples[i] for i in test], decided, YES_NO_INTENTS)["real"])
            if noisy is not None and done < 5:          # one pass over the folds: each clip in noise once
                _noisy_rates(model, present, threshold, noisy, by_noise, lambda s, h=held: s.group in h)
            done += 1
    out = {"splits": splits, "held_out_speakers_per_split": len(speakers) // 5,
           "accuracy_mean": _r(np.mean([f["accuracy"] for f in figures])), "accuracy_sd": _r(np.std([f["accuracy"] for f in figures])),
           "false_accept_mean": _r(np.mean([f["false_accept"] for f in figures])),
           "false_accept_sd": _r(np.std([f["false_accept"] for f in figures]))}
    if by_noise:
        out["noise"] = _noise_summary(by_noise)
    return out


def _noisy_rates(model, present, threshold, noisy, by_noise, chosen):
    """Add the rates of the noisy samples ``chosen`` picks, in the yes / no question, to ``by_noise``."""
    from speech.intent_calibration import YES_NO_INTENTS, rates, verdicts

    for condition, (noisy_samples, noisy_x) in noisy.items():
        idx = [i for i, s in enumerate(noisy_samples) if chosen(s)]
        if not idx:
            continue
        p = model.probabilities(noisy_x[idx])
        decided = verdicts(present, p, YES_NO_INTENTS, threshold)
        figures = rates([noisy_samples[i] for i in idx], decided, YES_NO_INTENTS)
        by_noise.setdefault(condition, []).extend(figures.values())


def _noise_summary(by_noise: dict) -> dict:
    out = {}
    for condition, figures in sorted(by_noise.items()):
        n_a = sum(f["answers"] for f in figures)
        n_r = sum(f["rejects"] for f in figures)
        out[condition] = {"accuracy": _r(sum(f["accuracy"] * f["answers"] for f in figures) / max(n_a, 1)),
                          "false_accept": _r(sum(f["false_accept"] * f["rejects"] for f in figures) / max(n_r, 1))}
    out["mean"] = {"accuracy": _r(np.mean([v["accuracy"] for v in out.values()])),
                   "false_accept": _r(np.mean([v["false_accept"] for v in out.values()]))}
    return out


def noisy_sets(samples, babble, features: Features, kind_of_source: str, label: str, every: int = 1):
    """Every ``every``-th clean sample of one source at each noise and SNR (seeds of their own), with pooled embeddings."""
    from dataclasses import replace

    from speech import noise

    chosen = [s for s in samples if s.source == kind_of_source and s.noise is None][::every]
    answer_power = float(np.median([noise.power(s.pcm) for s in chosen if s.intent != "other"] or [1.0]))
    out = {}
    for kind in NOISES:
        for snr in SNRS_DB:
            rng = np.random.default_rng(int(1010 + snr) + (0 if kind == "white" else 100))
            noisy = []
            for s in chosen:
                sound = noise.white(len(s.pcm), rng) if kind == "white" else noise.babble(babble, len(s.pcm), rng)
                reference = answer_power if s.text == "silence" else None
                noisy.append(replace(s, pcm=noise.mix(s.pcm, sound, snr, reference), noise=f"{kind}{snr:g}"))
            out[f"{kind} {snr:g} dB"] = (noisy, features.of(noisy, f"{label}, {kind} {snr:g} dB"))
    return out


def voice_sweep(samples, x, shipped, features: Features, babble, quick: bool, noise_on: bool) -> dict:
    """Held-out espeak-ng voices: fresh takes of every phrase, judged by models that never heard the voice, each
    context at the shipped model's threshold for it."""
    from speech import synthetic
    from speech.intent_calibration import YES_NO_INTENTS, verdicts
    from speech.pooling import MEAN, POOLS
    from speech.intent_corpus import SYNTHETIC, Sample, learning_phrases, render_all
    from speech.intent_model import class_name
    from speech.softmax import OTHER

    intents, prompts, which = dialogues()
    positives, negatives = learning_phrases(intents, prompts)
    voices = sorted({s.group for s in samples if s.source == SYNTHETIC})
    folds = [voices[k::VOICE_FOLDS] for k in range(VOICE_FOLDS)]
    labelled = [(i, p) for i, ps in positives.items() for p in ps] + [(OTHER, p) for p in negatives]
    takes = [(class_name(i, p), t) for i, p in labelled
             for t in synthetic.takes_of(p, tuple(voices), 1 if quick else TEST_TAKES, purpose="test")]
    audio = render_all([t for _, t in takes])
    tests = [Sample(label, t.base_voice, SYNTHETIC, t.text, pcm, voice=t.voice) for (label, t), pcm in zip(takes, audio)]
    tx = features.of(tests, "held-out voice takes")
    contexts = {"yes_no": YES_NO_INTENTS, "which_part": tuple(which.intents)}
    results = {name: {"order-aware": [], "mean only": []} for name in contexts}
    misses = {name: Counter() for name in contexts}
    noisy = noisy_sets(tests, babble, features, SYNTHETIC, "held-out voices", NOISY_EVERY_TAKE) if noise_on else None
    by_noise: dict = {}
    for held in folds:
        train = [i for i, s in enumerate(samples) if not (s.source == SYNTHETIC and s.group in held)]
        test = [i for i, s in enumerate(tests) if s.group in held]
        for pools, chosen in (("order-aware", POOLS), ("mean only", (MEAN,))):
            model, present = _learn(samples, x, train, chosen)
            p = model.probabilities(tx[test][:, _columns(chosen)])
            for name, ctx in contexts.items():
                decided = verdicts(present, p, ctx, shipped.threshold_for(ctx))
                results[name][pools].append((test, decided))
                if pools == "order-aware":
                    misses[name].update(f"{tests[i].text!r}->{d}" for i, d in zip(test, decided)
                                        if d != (tests[i].intent if tests[i].intent in ctx else OTHER))
            if pools == "order-aware" and noisy is not None:
                _noisy_rates(model, present, shipped.threshold, noisy, by_noise, lambda s, h=held: s.group in h)
    out = {}
    for name, ctx in contexts.items():
        out[name] = {}
        for pools, parts in results[name].items():
            chosen = [tests[i] for test, _ in parts for i in test]
            decided = [d for _, ds in parts for d in ds]
            out[name][pools] = _phrase_figures(chosen, decided, ctx)
        out[name]["missed"] = dict(misses[name].most_common(25))
    if by_noise:
        out["noise"] = _noise_summary(by_noise)
    out["voices"] = voices
    return out


def _phrase_figures(chosen, decided, ctx) -> dict:
    from speech.softmax import OTHER

    inside = [(s, d) for s, d in zip(chosen, decided) if s.intent in ctx]
    outside = [(s, d) for s, d in zip(chosen, decided) if s.intent not in ctx]
    opposite = {("yes", "no"), ("no", "yes")}
    return {"in_context": len(inside), "understood": _r(sum(s.intent == d for s, d in inside) / max(len(inside), 1)),
            "out_of_context": len(outside), "rejected": _r(sum(d == OTHER for _, d in outside) / max(len(outside), 1)),
            "opposite": sum((s.intent, d) in opposite for s, d in inside)}


def recognisers():
    from speech.asr import YesNoRecognizer

    return {name: YesNoRecognizer("plain") if name == "plain" else YesNoRecognizer(recogniser=name)
            for name in RECOGNISERS}


def elsewhere_sweep(quick: bool) -> dict:
    """flite's voices (never learned from) through every recogniser as shipped, in the yes / no question."""
    from dialogue.answers import YES_NO
    from speech import synthetic
    from speech.phrase_eval import sweep_cases, tally

    intents, _, which = dialogues()
    voices = synthetic.flite_voices()[:2 if quick else None]
    if not voices:
        return {"skipped": "flite is not installed (./scripts/install.sh installs it)"}
    all_cases = sweep_cases(YES_NO.intents, intents, voices)
    all_audio = synthetic.spoken_all([c.take for c in all_cases])
    out = {}
    for name, recognizer in recognisers().items():
        few = name != "embedding"
        kept = [k for k, c in enumerate(all_cases) if not few or c.take.voice in voices[:SLOW_RECOGNISER_VOICES]]
        cases, audio = [all_cases[k] for k in kept], [all_audio[k] for k in kept]
        with recognizer:
            recognizer.decode(audio[0], YES_NO)            # the first decode starts the workers
            t0, wall = time.process_time(), time.perf_counter()
            heard = [recognizer.decode(pcm, YES_NO).intent for pcm in audio]
            cpu, wall = time.process_time() - t0, time.perf_counter() - wall
        seconds = sum(len(a) for a in audio) / 16000
        out[name] = {**tally(cases, heard, YES_NO.name), "ms_cpu_per_audio_s": _r(1000 * cpu / seconds, 2),
                     "ms_wall_per_audio_s": _r(1000 * wall / seconds, 2)}
    with recognisers()["embedding"] as recognizer:
        which_cases = sweep_cases(which.intents, intents, voices)
        which_audio = synthetic.spoken_all([c.take for c in which_cases])
        out["embedding, which_part"] = tally(which_cases, [recognizer.decode(a, which).intent for a in which_audio],
                                             which.name)
    return out


def held_out_half() -> dict:
    """The report half through fused, PocketSphinx and plain (learned on the calibration half), clip by clip."""
    from speech.asr_eval import REPORT, labelled_clips, stderr_progress, summarise
    from speech.audio_source import read_wav

    clips = labelled_clips(DEV, REPORT)
    names = ("fused", "pocketsphinx", "plain")
    live = {n: r for n, r in recognisers().items() if n in names}
    confusion = {n: {f: Counter() for f in clips} for n in names}
    seconds = dict.fromkeys(names, 0.0)
    total = sum(len(p) for p in clips.values())
    progress, done = stderr_progress("asr bench (report half)"), 0
    try:
        for r in live.values():
            r.warm_up()
        for folder, paths in clips.items():
            for path in paths:
                pcm = read_wav(path)
                for name, recognizer in live.items():
                    t0 = time.perf_counter()
                    confusion[name][folder][recognizer.decode(pcm).intent] += 1
                    seconds[name] += time.perf_counter() - t0
                done += 1
                progress(done, total)
    finally:
        for r in live.values():
            r.close()
    return {name: summarise(confusion[name], seconds[name], total) for name in names}


def fixtures_check() -> dict:
    from speech.asr import YesNoRecognizer
    from speech.listener import ReplayListener

    clips = yaml.safe_load((ROOT / "audio_fixtures" / "manifest.yaml").read_text())["clips"]
    expected = {"yes": {"yes"}, "no": {"no"}, "other": {"not_understood", "no_speech"}, "silence": {"no_speech"}}
    with YesNoRecognizer() as recognizer:
        listener = ReplayListener([ROOT / "audio_fixtures" / c["file"] for c in clips], recognizer=recognizer)
        wrong = [c["file"] for c in clips if listener.listen().intent not in expected[c["says"]]]
    return {"clips": len(clips), "wrong": wrong}


def _r(v, digits: int = 4) -> float:
    return round(float(v), digits)


def measure(splits: int = 30, quick: bool = False, cache: Path | None = None, report_half: bool = False) -> dict:
    from speech.asr_params import Calibration

    shipped = Calibration.load().intent_model()
    threshold = shipped.threshold
    features = Features(cache)
    samples, x, babble = corpus(quick, features)
    noisy_real = None if quick else noisy_sets(samples, babble, features, "real", "real clips", NOISY_EVERY_CLIP)
    figures = {"threshold": threshold, "thresholds": shipped.thresholds, "corpus": dict(Counter(s.source for s in samples)),
               "real_cross_validation": real_cross_validation(samples, x, 5 if quick else splits, threshold, noisy_real)}
    figures["held_out_voices"] = voice_sweep(samples, x, shipped, features, babble, quick, noise_on=not quick)
    figures["elsewhere"] = elsewhere_sweep(quick)
    if report_half:
        figures["report_half"] = held_out_half()
    figures["fixtures"] = fixtures_check()
    return figures


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def report(f: dict) -> str:
    cv = f["real_cross_validation"]
    lines = [f"real recordings: {DEV}; targets {TARGETS}; intent threshold {f['threshold']} (per context: {f['thresholds']}); corpus {f['corpus']}",
             f"real speakers, {cv['splits']} speaker-fold splits ({cv['held_out_speakers_per_split']} speakers held out "
             f"each), yes / no question: accuracy {cv['accuracy_mean']:.3f} +- {cv['accuracy_sd']:.3f}, "
             f"false accepts {cv['false_accept_mean']:.3f} +- {cv['false_accept_sd']:.3f}"]
    hv = f["held_out_voices"]
    lines.append(f"held-out espeak-ng voices ({VOICE_FOLDS} folds of {len(hv['voices']) // VOICE_FOLDS}):")
    lines.append(f"  {'question':<11} {'pools':<12} {'understood':>10} {'rejected':>9} {'opposite':>8}")
    for name in ("yes_no", "which_part"):
        for pools in ("order-aware", "mean only"):
            r = hv[name][pools]
            lines.append(f"  {name:<11} {pools:<12} {_pct(r['understood']):>10} {_pct(r['rejected']):>9} {r['opposite']:>8}"
                         f"   ({r['in_context']} in context, {r['out_of_context']} others)")
        lines.append(f"  {name} misses (order-aware): {hv[name]['missed']}")
    for title, noise in (("real clips", cv.get("noise")), ("held-out voices", hv.get("noise"))):
        if noise:
            lines.append(f"noise, {title}: " + ", ".join(f"{k} {v['accuracy']:.3f}/{v['false_accept']:.3f}"
                                                         for k, v in noise.items()))
    lines.append("flite voices (never learned from), yes / no question, every recogniser as shipped:")
    for name, r in f["elsewhere"].items():
        if isinstance(r, dict) and "in_context" in r:
            speed = (f", {r['ms_cpu_per_audio_s']} ms CPU ({r['ms_wall_per_audio_s']} ms wall) per second of audio"
                     if "ms_cpu_per_audio_s" in r else "")
            lines.append(f"  {name:<22} {r['understood']}/{r['in_context']} understood "
                         f"({_pct(r['understood'] / max(r['in_context'], 1))}), {r['rejected']}/{r['out_of_context']} "
                         f"rejected ({_pct(r['rejected'] / max(r['out_of_context'], 1))}), {r['opposite']} opposite{speed}")
    if "report_half" in f:
        lines.append("report half of the speakers (fused / PocketSphinx learned on the other half):")
    for name, r in f.get("report_half", {}).items():
        lines.append(f"  {name:<13} accuracy {r['accuracy']:.3f}, false accepts {r['false_accept']:.3f}, "
                     f"{r['ms_per_clip']:.1f} ms/clip")
    fx = f["fixtures"]
    lines.append(f"audio fixtures through the replay path: {fx['clips'] - len(fx['wrong'])}/{fx['clips']} as labelled")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="hrc bench asr", description=__doc__.split("\n\n")[0])
    parser.add_argument("--splits", type=int, default=30, help="speaker-fold splits for cross-validation (default 30)")
    parser.add_argument("--quick", action="store_true", help="a small corpus, 5 splits, no noise (a smoke run)")
    parser.add_argument("--cache", default=None, help="a folder to keep pooled embeddings in between runs")
    parser.add_argument("--report-half", action="store_true",
                        help="also decode the report half of the speakers with fused, PocketSphinx and plain "
                             "(about a second of CPU per clip)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON only")
    args = parser.parse_args(argv or [])
    if not (DEV / "yes").is_dir():
        print(f"asr: skipped: no real recordings at {DEV} (set HRC_SPEECH_DEV to a folder with yes/ no/ oov/ silence/)")
        return
    if args.splits < 1:
        raise SystemExit(f"hrc bench asr: --splits {args.splits}: give 1 or more")
    figures = measure(args.splits, args.quick, Path(args.cache) if args.cache else None, args.report_half)
    print(json.dumps(figures, indent=2) if args.json else report(figures))
    if not args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main(sys.argv[1:])
