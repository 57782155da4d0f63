"""``hrc asr eval|calibrate|decode``: the speech recogniser on clips and phrases.

Intents come from the dialogue library (the shipped dialogues and any
``--dialogues`` folders) and reach speech/ as plain mappings: speech
knows nothing of dialogue configs.
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

from kit.errors import InputError
from kit.outputs import new_file, write_new_file


def register(subparsers) -> None:
    asr = subparsers.add_parser("asr", help="the speech recogniser (speech to intent): evaluate, calibrate, decode")
    commands = asr.add_subparsers(dest="asr_command", metavar="ASR_COMMAND", required=True)

    evaluate = commands.add_parser("eval", help="score the recogniser on a folder of labelled clips",
                                   epilog="exit 0: every clip scored; 1: some clips unreadable (one line each on "
                                   "stderr, left out of the figures); 2: bad input, or no clip readable")
    evaluate.add_argument("dir", nargs="?", default=None,
                          help="folder with yes/ and no/ subfolders; any other subfolder holds clips to reject "
                               "(or give --phrases / --sweep instead)")
    evaluate.add_argument("--phrases", default=None, metavar="FILE",
                          help="a phrase set (YAML: context, voices, phrases: {text: intent or reject}), spoken by "
                               "text-to-speech and decoded in its context")
    evaluate.add_argument("--sweep", action="store_true",
                          help="a generated phrase set: every phrase of the context's intents, every other intent's "
                               "phrases and the near-misses (to reject), in every espeak-ng and flite voice")
    evaluate.add_argument("--voices", default=None, metavar="V,W",
                          help="the voices of --sweep, comma-separated (e.g. flite:slt,en-US+f3; default every "
                               "espeak-ng and flite voice)")
    _context_options(evaluate)
    _recogniser_options(evaluate)
    evaluate.add_argument("--part", choices=("all", "calibration", "report"), default="all",
                          help="only the clips of one half of the speakers (default all)")
    evaluate.add_argument("--calibration", default=None, help="a calibration file from 'hrc asr calibrate --out'")
    evaluate.add_argument("--json", action="store_true", help="print the figures as JSON")
    evaluate.set_defaults(func=run_eval)

    calibrate = commands.add_parser(
        "calibrate", help="learn every recogniser's numbers: the intent model from real clips and synthesised speech",
        description="Learns the intent model over every intent the shipped dialogues and --dialogues folders use, "
                    "from the real clips of DIR (all speakers) and speech synthesised for every phrase (espeak-ng "
                    "voices, variants, rates, pitches, rooms, noise), and PocketSphinx's and the fused model's "
                    "numbers from the calibration half of DIR's speakers.")
    calibrate.add_argument("dir", nargs="?", default=None,
                           help="folder with yes/ and no/ subfolders and folders of clips to reject "
                                f"(default: $HRC_SPEECH_DEV or {DEFAULT_CLIPS})")
    calibrate.add_argument("--dialogues", action="append", default=[], metavar="DIR",
                           help="a folder of dialogue configs whose own intents are learned too (repeatable)")
    calibrate.add_argument("--intents-only", action="store_true",
                           help="relearn only the intent model, keeping PocketSphinx's and the fused model's numbers "
                                "(minutes less: what a new dialogue needs)")
    calibrate.add_argument("--quick", action="store_true",
                           help="learn the intent model from one voice, one take of each phrase and a few clips "
                                "(a smoke test, not a model to ship)")
    calibrate.add_argument("--cache", default=None, metavar="DIR",
                           help="a folder to keep the intent model's pooled embeddings in between calibrations "
                                "(the second calibration of the same corpus skips the embedding model)")
    calibrate.add_argument("--out", default=None, help="a new .yaml file for the calibration, checked before any work and never overwritten "
                                "(default: replace the shipped file)")
    calibrate.add_argument("--max-false-accept", type=float, default=0.01,
                           help="cap on out-of-fold false accepts of the embedding and fused recognisers, on real "
                                "speakers and on synthesised near-misses alike; under it the threshold with the most "
                                "accuracy less false accepts wins, for each question's context (default 0.01, the goal)")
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
    _context_options(decode)
    _recogniser_options(decode)
    decode.add_argument("--calibration", default=None, help="a calibration file from 'hrc asr calibrate --out'")
    decode.set_defaults(func=run_decode)


def add_recogniser_option(parser) -> None:
    parser.add_argument("--recogniser", choices=("embedding", "fused", "pocketsphinx"), default=None,
                        help="who decides: embedding (default: the speech-embedding model), fused (the embedding "
                             "model with PocketSphinx's scores) or pocketsphinx (PocketSphinx alone)")


DEFAULT_CLIPS = Path(__file__).resolve().parents[2].parent / "shared" / "speech_commands_dev"


def clips_folder(given: str | None) -> Path:
    """The labelled clips to learn from: the one given, $HRC_SPEECH_DEV, or the shared development set."""
    folder = Path(given or os.environ.get("HRC_SPEECH_DEV") or DEFAULT_CLIPS)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such folder of labelled clips; give DIR (yes/ and no/ subfolders of WAV clips "
                         "and folders of clips to reject) or set HRC_SPEECH_DEV")
    return folder


def _context_options(parser) -> None:
    parser.add_argument("--context", default=None, metavar="INTENTS",
                        help="the intents expected, comma-separated (e.g. pink,yellow); repeat and wait are always "
                             "added (default: yes,no)")
    parser.add_argument("--dialogue", default=None, metavar="ISSUE",
                        help="expect what this dialogue's question --state understands")
    parser.add_argument("--state", default=None, help="the question state of --dialogue")
    parser.add_argument("--dialogues", action="append", default=[], metavar="DIR",
                        help="a folder of dialogue configs to find --dialogue and intents in (repeatable)")


def dialogue_material(dirs: list[str]) -> tuple[dict, list[str], object]:
    """(intent -> phrases, the robot's prompts, the library) of the shipped dialogues and ``dirs``."""
    from dialogue.config import DialogueLibrary

    library = DialogueLibrary(dirs)
    prompts: list[str] = []
    for issue in library.issues():
        config = library.require(issue)
        prompts += [s.say for s in config.states.values()] + [s.question for s in config.states.values() if s.question]
        prompts += list(config.retry.prompts.values()) + [config.repeat.say, config.wait.say, config.wait.again]
    prompts = [re.sub(r"\{[a-z_]+\}", " ", p) for p in prompts if p]
    return library.intents(), prompts, library


def chosen_context(args):
    """The Context that --context or --dialogue/--state ask for (default yes / no); bad names are one line."""
    from dialogue.answers import YES_NO, context

    if args.context and args.dialogue:
        raise InputError("--context and --dialogue: give one of them")
    if args.dialogue:
        _, _, library = dialogue_material(args.dialogues)
        config = library.require(args.dialogue)
        questions = [s for s in config.states if config.listens(s)]
        if args.state not in questions:
            raise InputError(f"--state {args.state!r}: dialogue {args.dialogue} asks in {', '.join(questions)}; "
                             "give one of them")
        return config.context(args.state)
    if args.state:
        raise InputError("--state goes with --dialogue ISSUE")
    if not args.context:
        return YES_NO
    intents, _, _ = dialogue_material(args.dialogues)
    wanted = [name.strip() for name in args.context.split(",") if name.strip()]
    unknown = [name for name in wanted if name not in intents]
    if unknown or not wanted:
        raise InputError(f"--context {args.context!r}: no intent {unknown[0] if unknown else ''!r} in the dialogues; "
                         f"known: {', '.join(sorted(intents))} (a dialogue's own intents need --dialogues DIR)")
    return context(",".join(wanted), {name: intents[name] for name in wanted})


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

    if args.phrases or args.sweep:
        return run_phrase_eval(args)
    if args.dir is None:
        raise InputError("hrc asr eval: give DIR (a folder of labelled clips), --phrases FILE or --sweep")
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


def run_phrase_eval(args) -> int:
    from speech.asr_eval import stderr_progress
    from speech.phrase_eval import format_phrase_report, judge, read_phrase_set, sweep_cases

    if args.phrases and args.sweep:
        raise InputError("--phrases and --sweep: give one of them")
    intents, _, _ = dialogue_material(args.dialogues)
    if args.phrases:
        asked, cases = read_phrase_set(args.phrases, intents)
    else:
        asked = chosen_context(args)
        voices = tuple(v.strip() for v in args.voices.split(",") if v.strip()) if args.voices else None
        cases = sweep_cases(asked.intents, intents, voices)
    with _recognizer(args) as recognizer:
        report = judge(recognizer, asked, cases, stderr_progress("asr eval (phrases)"))
    print(json.dumps(report, indent=2) if args.json else format_phrase_report(report))
    return 0


def run_calibrate(args) -> int:
    from dataclasses import replace

    from speech.asr import CALIBRATION_FILE, Calibration
    from speech.asr_calibration import calibrate, calibrate_answer_models, clip_features, confusable_words
    from speech.asr_eval import stderr_progress
    from speech.intent_calibration import calibrate_intents

    if not 0 < args.max_false_accept < 1:
        raise InputError(f"--max-false-accept {args.max_false_accept}: give a rate between 0 and 1, e.g. 0.01")
    if not 0 < args.pocketsphinx_max_false_accept < 1:
        raise InputError(f"--pocketsphinx-max-false-accept {args.pocketsphinx_max_false_accept}: "
                         "give a rate between 0 and 1, e.g. 0.03")
    if not 0 < args.garbage_prob < 0.005:
        raise InputError(f"--garbage-prob {args.garbage_prob}: give a prior between 0 and 0.005, e.g. 0.001")
    if not 0 <= args.trim_margin <= 1:
        raise InputError(f"--trim-margin {args.trim_margin}: give seconds between 0 and 1, e.g. 0.2")
    if args.cache and Path(args.cache).exists() and not Path(args.cache).is_dir():
        raise InputError(f"--cache {args.cache}: not a folder; give a folder to keep embeddings in (made if missing)")
    out = new_file(args.out, (".yaml", ".yml")) if args.out else None  # before the minutes of work, never overwritten
    folder = clips_folder(args.dir)
    intents, prompts, library = dialogue_material(args.dialogues)    # a bad dialogue is refused before any work
    summary: dict = {}
    calibration = Calibration.load()
    if not args.intents_only:
        base = replace(calibration, garbage_words=confusable_words(), garbage_word_prob=args.garbage_prob,
                       trim_margin_s=args.trim_margin, mllr_matrix=None)
        rows, base, adaptation = clip_features(folder, base, stderr_progress("asr calibrate"), adapt=not args.no_adapt)
        calibration, ps_summary = calibrate(rows, base, args.pocketsphinx_max_false_accept,
                                            source=f"hrc asr calibrate on {folder.name}")
        calibration, answer_summary = calibrate_answer_models(rows, calibration, args.max_false_accept,
                                                              stderr_progress("asr calibrate (fused)"))
        summary = {"pocketsphinx": {**ps_summary, **adaptation}, **answer_summary}
    contexts = [c.intents for c in library.contexts()]
    calibration, intent_summary = calibrate_intents(folder, intents, prompts, calibration, contexts, args.quick,
                                                    args.max_false_accept, stderr_progress,
                                                    Path(args.cache) if args.cache else None)
    summary = {"intents": intent_summary, **summary}
    if out:
        write_new_file(out, calibration.save)
    else:
        out = CALIBRATION_FILE  # the shipped file, which calibrating is meant to replace
        calibration.save(out)
    print(json.dumps({"written": str(out), **summary}, indent=2))
    return 0


def run_decode(args) -> int:
    from speech.audio_source import read_wav

    asked = chosen_context(args)
    pcms = [(path, read_wav(path)) for path in args.wavs]
    with _recognizer(args) as recognizer:
        recognizer.require(asked)
        for path, pcm in pcms:
            answer = recognizer.decode(pcm, asked)
            heard = f", heard {answer.heard!r}" if answer.heard else ""
            print(f"{path}: {answer.intent} (confidence {answer.confidence:.2f}{heard}, "
                  f"{answer.timings.get('recognise_ms', 0):.0f} ms; context {asked.name}: {', '.join(asked.intents)})")
    return 0


def _calibration(path: str | None):
    """The shipped calibration, or one the user wrote; a bad file is one line."""
    from speech.asr import Calibration

    return Calibration.load() if path is None else Calibration.load(path)
