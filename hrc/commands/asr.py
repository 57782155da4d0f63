"""``hrc asr eval|calibrate|decode``: the yes/no recogniser on clips."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from kit.errors import InputError
from kit.outputs import new_file, write_new_file


def register(subparsers) -> None:
    asr = subparsers.add_parser("asr", help="the yes/no speech recogniser: evaluate, calibrate, decode")
    commands = asr.add_subparsers(dest="asr_command", metavar="ASR_COMMAND", required=True)

    evaluate = commands.add_parser("eval", help="score the recogniser on a folder of labelled clips",
                                   epilog="exit 0: every clip scored; 1: some clips unreadable (one line each on "
                                   "stderr, left out of the figures); 2: bad input, or no clip readable")
    evaluate.add_argument("dir", help="folder with yes/ and no/ subfolders; any other subfolder holds clips to reject")
    _recogniser_options(evaluate)
    evaluate.add_argument("--part", choices=("all", "calibration", "report"), default="all",
                          help="only the clips of one half of the speakers (default all)")
    evaluate.add_argument("--calibration", default=None, help="a calibration file from 'hrc asr calibrate --out'")
    evaluate.add_argument("--json", action="store_true", help="print the figures as JSON")
    evaluate.set_defaults(func=run_eval)

    calibrate = commands.add_parser("calibrate", help="learn the decision numbers from the calibration speakers")
    calibrate.add_argument("dir", help="folder with yes/ and no/ subfolders and folders of clips to reject")
    calibrate.add_argument("--out", default=None, help="a new .yaml file for the calibration, checked before any work and never overwritten "
                                "(default: replace the shipped file)")
    calibrate.add_argument("--max-false-accept", type=float, default=0.0075,
                           help="cap on out-of-fold false accepts of the embedding and fused recognisers; under it "
                                "the threshold with the most accuracy less false accepts wins (default 0.0075, "
                                "a quarter under the 0.01 goal)")
    calibrate.add_argument("--pocketsphinx-max-false-accept", type=float, default=0.03,
                           help="the same cap for the PocketSphinx recogniser (default 0.03, under its 0.05 goal "
                                "because unseen speakers ran 2-3 points higher)")
    calibrate.add_argument("--garbage-prob", type=float, default=1e-3,
                           help="grammar prior of each confusable garbage word (default 0.001)")
    calibrate.add_argument("--trim-margin", type=float, default=0.2,
                           help="seconds kept either side of the loud part of a clip (default 0.2)")
    calibrate.add_argument("--no-adapt", action="store_true",
                           help="keep the acoustic model as shipped (default: fit an MLLR transform to the clips, "
                                "which needs SphinxTrain: ./scripts/install.sh installs it)")
    calibrate.set_defaults(func=run_calibrate)

    decode = commands.add_parser("decode", help="what the recogniser hears in WAV files")
    decode.add_argument("wavs", nargs="+", help="WAV files (any rate, mono)")
    _recogniser_options(decode)
    decode.add_argument("--calibration", default=None, help="a calibration file from 'hrc asr calibrate --out'")
    decode.set_defaults(func=run_decode)


def add_recogniser_option(parser) -> None:
    parser.add_argument("--recogniser", choices=("embedding", "fused", "pocketsphinx"), default=None,
                        help="who decides: embedding (default: the speech-embedding model), fused (the embedding "
                             "model with PocketSphinx's scores) or pocketsphinx (PocketSphinx alone)")


def _recogniser_options(parser) -> None:
    add_recogniser_option(parser)
    parser.add_argument("--grammar", choices=("rejecting", "plain"), default="rejecting",
                        help="rejecting (default) or plain, the paper's 'yes | no' with no rejection "
                             "(PocketSphinx's own: goes with --recogniser pocketsphinx or none)")


def build_recognizer(recogniser: str | None, grammar: str = "rejecting", calibration_path: str | None = None):
    """The recogniser the options ask for; a combination that cannot be is one line."""
    from speech.asr import YesNoRecognizer

    calibration = _calibration(calibration_path)
    try:
        return YesNoRecognizer(grammar=grammar, calibration=calibration, recogniser=recogniser)
    except ValueError as err:
        raise InputError(f"--recogniser / --grammar: {err}") from None


def _recognizer(args):
    return build_recognizer(args.recogniser, args.grammar, args.calibration)


def run_eval(args) -> int:
    from speech.asr_eval import evaluate, format_table, labelled_clips, stderr_progress

    clips = labelled_clips(args.dir, args.part)
    with _recognizer(args) as recognizer:
        report = evaluate(clips, recognizer, stderr_progress(f"asr eval ({recognizer.recogniser}, {args.grammar})"))
    report = {"grammar": args.grammar, "recogniser": recognizer.recogniser, "part": args.part, **report}
    if report["unreadable"] and not report["clips"]:
        raise InputError(f"{args.dir}: none of its {len(report['unreadable'])} clips is readable "
                         f"(the first: {report['unreadable'][0]}); give a folder of WAV files")
    for reason in report["unreadable"]:
        print(f"hrc: skipped {reason}", file=sys.stderr)
    failed = 1 if report["unreadable"] else 0  # figures over fewer clips than asked for are not a clean result
    if args.json:
        print(json.dumps(report, indent=2))
        return failed
    skipped = f" ({len(report['unreadable'])} unreadable, left out)" if report["unreadable"] else ""
    print(f"recogniser {recognizer.recogniser}, grammar {args.grammar}, part {args.part}: {report['clips']} clips{skipped}")
    print(f"accuracy {report['accuracy']}  false_accept {report['false_accept']}  ms_per_clip {report['ms_per_clip']}")
    for folder, rate in report["false_accept_by_folder"].items():
        print(f"  false accepts in {folder}/: {rate}")
    print(format_table(report))
    return failed


def run_calibrate(args) -> int:
    from dataclasses import replace

    from speech.asr import CALIBRATION_FILE, Calibration
    from speech.asr_calibration import calibrate, calibrate_answer_models, clip_features, confusable_words
    from speech.asr_eval import stderr_progress

    if not 0 < args.max_false_accept < 1:
        raise InputError(f"--max-false-accept {args.max_false_accept}: give a rate between 0 and 1, e.g. 0.01")
    if not 0 < args.pocketsphinx_max_false_accept < 1:
        raise InputError(f"--pocketsphinx-max-false-accept {args.pocketsphinx_max_false_accept}: "
                         "give a rate between 0 and 1, e.g. 0.03")
    if not 0 < args.garbage_prob < 0.005:
        raise InputError(f"--garbage-prob {args.garbage_prob}: give a prior between 0 and 0.005, e.g. 0.001")
    if not 0 <= args.trim_margin <= 1:
        raise InputError(f"--trim-margin {args.trim_margin}: give seconds between 0 and 1, e.g. 0.2")
    out = new_file(args.out, (".yaml", ".yml")) if args.out else None  # before the minutes of work, never overwritten
    base = replace(Calibration.load(), garbage_words=confusable_words(), garbage_word_prob=args.garbage_prob,
                   trim_margin_s=args.trim_margin, mllr_matrix=None)
    rows, base, adaptation = clip_features(args.dir, base, stderr_progress("asr calibrate"), adapt=not args.no_adapt)
    calibration, summary = calibrate(rows, base, args.pocketsphinx_max_false_accept,
                                     source=f"hrc asr calibrate on the calibration speakers of {Path(args.dir).name}")
    calibration, answer_summary = calibrate_answer_models(rows, calibration, args.max_false_accept,
                                                          stderr_progress("asr calibrate (embedding)"))
    if out:
        write_new_file(out, calibration.save)
    else:
        out = CALIBRATION_FILE  # the shipped file, which calibrating is meant to replace
        calibration.save(out)
    print(json.dumps({"written": str(out), **summary, **adaptation, **answer_summary}, indent=2))
    return 0


def run_decode(args) -> int:
    from speech.audio_source import read_wav

    pcms = [(path, read_wav(path)) for path in args.wavs]
    with _recognizer(args) as recognizer:
        for path, pcm in pcms:
            answer = recognizer.decode(pcm)
            print(f"{path}: {answer.word} (confidence {answer.confidence:.2f}, heard {answer.heard!r}, "
                  f"{answer.timings.get('recognise_ms', 0):.0f} ms)")
    return 0


def _calibration(path: str | None):
    """The shipped calibration, or one the user wrote; a bad file is one line."""
    from speech.asr import Calibration

    return Calibration.load() if path is None else Calibration.load(path)
