"""``hrc dialogue ...``: list, check, draw and run the fault dialogues."""

from __future__ import annotations

import contextlib
import json
import sys
import tempfile
from pathlib import Path

from kit.errors import InputError
from hrc.commands import options
from hrc.scenario import RATE

from .asr import add_recogniser_option, build_recognizer


def register(subparsers) -> None:
    parser = subparsers.add_parser("dialogue", help="list, check, draw and run the spoken fault dialogues")
    commands = parser.add_subparsers(dest="dialogue_command", metavar="SUBCOMMAND", required=True)

    listing = commands.add_parser("list", help="show the dialogues found (shipped and in --dialogues folders)")
    _add_dialogues_option(listing)
    listing.set_defaults(func=list_command)

    check = commands.add_parser("check", help="validate one dialogue config (its intents' phrases too, with espeak-ng): "
                                              "exit 0, or one line FILE:LINE: ... and exit 2")
    check.add_argument("file", help="a dialogue .yaml file")
    check.set_defaults(func=check_command)

    intents = commands.add_parser("intents", help="show the intents every question may hear and their phrases, checked "
                                                  "(with espeak-ng): exit 0, or one line FILE:LINE: ... and exit 2")
    intents.add_argument("file", nargs="?", default=None,
                         help="an intents .yaml file (default: the shipped dialogue/intents.yaml)")
    intents.set_defaults(func=intents_command)

    draw = commands.add_parser("draw", help="draw a dialogue's state machine to a PNG or SVG")
    draw.add_argument("issue", metavar="ISSUE", help="an issue type (e.g. missed) or a dialogue .yaml file")
    draw.add_argument("--out", required=True, help="a new FILE.png or FILE.svg (never overwrites)")
    _add_dialogues_option(draw)
    draw.set_defaults(func=draw_command)

    run = commands.add_parser("run", help="run one dialogue with replayed WAV answers or the microphone")
    run.add_argument("issue", metavar="ISSUE", help="an issue type (e.g. missed) or a dialogue .yaml file")
    run.add_argument("--object", required=True, type=options.part, help="the part the fault is about, e.g. pink_bar")
    run.add_argument("--scene", metavar="FILE", help="the scene whose parts --object may name (default: the EKET scene)")
    run.add_argument("--answers", default="", metavar="A.wav,B.wav", help="comma-separated WAV files, the human's answers in order")
    run.add_argument("--mic", action="store_true", help="listen at the microphone and speak the prompts aloud")
    run.add_argument("--device", default=None, type=options.device,
                     help="input device for --mic: a name, or an index from 'hrc talk --list-devices'")
    run.add_argument("--speaker-device", default=None, metavar="DEV", type=options.device, help="output device the prompts are played on with --mic (default: the system's)")
    run.add_argument("--voice", default=None, help="TTS voice (id, name or language; see 'hrc dialogue voices')")
    run.add_argument("--rate", type=RATE.argtype, default=None, help=f"TTS rate in words per minute, {RATE.text}")
    run.add_argument("--text-only", action="store_true", help="print the prompts instead of synthesising them")
    run.add_argument("--record", default=None, metavar="DIR", help="keep the robot's rendered prompts (WAVs) in DIR")
    run.add_argument("--json", action="store_true", help="print the result as JSON")
    add_recogniser_option(run)
    _add_dialogues_option(run)
    run.set_defaults(func=run_command)

    voices = commands.add_parser("voices", help="list the TTS voices")
    voices.add_argument("--lang", default="", help="only voices whose language starts with this, e.g. en")
    voices.set_defaults(func=voices_command)


def _add_dialogues_option(parser) -> None:
    parser.add_argument("--dialogues", action="append", default=[], metavar="DIR",
                        help="an extra folder of dialogue configs (may be repeated)")


def _config(issue_or_file: str, dialogue_dirs: list[str]):
    from dialogue.config import DialogueLibrary, load_config

    if issue_or_file.endswith((".yaml", ".yml")):
        return load_config(issue_or_file)
    return DialogueLibrary(dialogue_dirs).require(issue_or_file)


def list_command(args) -> int:
    from dialogue.config import DialogueLibrary

    library = DialogueLibrary(args.dialogues)
    print(f"{'ISSUE':<14}{'STATES':>7}  {'FALLBACK':<14}FILE")
    for issue in library.issues():
        config = library.configs[issue]
        print(f"{issue:<14}{len(config.states):>7}  {config.fallback_resolution:<14}{config.path}")
    return 0


def check_command(args) -> int:
    from dialogue.config import load_config

    config = load_config(args.file, sayable=True)
    own = f", own intents {', '.join(config.own_intents)}" if config.own_intents else ""
    print(f"{args.file}: ok: dialogue '{config.issue}', {len(config.states)} states, "
          f"{len(config.transitions)} transitions{own}, fallback {config.retry.fallback} ({config.fallback_resolution})")
    return 0


def intents_command(args) -> int:
    from dialogue.answers import SHIPPED_INTENTS_FILE, read_intents

    path = args.file or str(SHIPPED_INTENTS_FILE)
    intents = read_intents(path, sayable=True)
    print(f"{path}: ok: {len(intents)} intents, {sum(map(len, intents.values()))} phrases")
    for name, phrases in intents.items():
        print(f"  {name}: {', '.join(phrases)}")
    return 0


def draw_command(args) -> int:
    from dialogue.draw import draw_dialogue

    from kit.outputs import new_file

    out = draw_dialogue(_config(args.issue, args.dialogues), new_file(args.out, (".png", ".svg")))
    print(f"wrote {out}")
    return 0


def voices_command(args) -> int:
    from speech.tts import list_voices

    for voice in list_voices():
        if voice.language.startswith(args.lang):
            print(f"{voice.language:<18}{voice.id:<28}{voice.name}")
    return 0


def _answer_paths(answers: str) -> list[str]:
    paths = [p.strip() for p in answers.split(",") if p.strip()]
    for path in paths:
        if not Path(path).is_file():
            raise InputError(f"--answers: {path}: no such WAV file; give existing WAV files separated by commas")
    return paths


def _listener(args, recognizer, cues):
    from speech.listener import MicrophoneListener, ReplayListener


    if args.mic:
        if args.answers:
            raise InputError("--answers and --mic both given; answer from WAV files or at the microphone, not both")
        return MicrophoneListener(device=args.device, recognizer=recognizer, cue=cues).open(hear_from_now=True)
    return ReplayListener(_answer_paths(args.answers), recognizer=recognizer)


def run_command(args) -> int:
    from transport.clock import SimClock
    from dialogue.answers import SpeechFailed
    from dialogue.machine import run_dialogue
    from speech.tts import TtsSpeaker

    from sim.scene import load_scene

    parts = list(load_scene(args.scene).parts)
    if args.object not in parts:
        raise InputError(f"--object {args.object}: not a part of the scene; use one of {', '.join(parts)}")
    config = _config(args.issue, args.dialogues)
    if not args.answers and not args.mic and any(config.listens(state) for state in config.states):
        raise InputError(f"dialogue run {args.issue}: it asks questions, so give the human's answers "
                         "(--answers A.wav,B.wav) or answer at the microphone (--mic)")
    if args.record:
        from kit.outputs import usable_folder

        usable_folder(args.record, "--record")
    prompts_out = sys.stderr if args.json else sys.stdout
    with contextlib.ExitStack() as stack:
        listener = stack.enter_context(_listener(args, stack.enter_context(build_recognizer(args.recogniser)), prompts_out))
        record = args.record or stack.enter_context(tempfile.TemporaryDirectory(prefix="hrc-prompts-"))
        speaker = TtsSpeaker(voice=args.voice, rate=args.rate, out_dir=record, live=args.mic, device=args.speaker_device,
                             text_only=args.text_only, mute=listener.muted if args.mic else None, stream=prompts_out)
        on_turn = None if args.json else _turn_printer(prompts_already_printed=args.text_only or args.mic)
        try:
            result = run_dialogue(config, args.object, speaker, listener, clock=SimClock(), on_turn=on_turn)
        except SpeechFailed as err:               # not the user's input: one line, and the dialogue failed
            print(f"hrc: the dialogue failed: {err}", file=sys.stderr)
            return 1
    if args.json:
        print(json.dumps(_without_deleted_prompts(result.to_json(), keep=bool(args.record)), indent=2))
    else:
        for warning in result.warnings:
            print(f"warning: {warning}")
        print(f"resolution: {result.resolution}")
    return 0


def _without_deleted_prompts(data: dict, keep: bool) -> dict:
    """Without --record the prompt WAVs were in a temporary folder, gone by now."""
    if not keep:
        for turn in data["turns"]:
            turn.pop("robot_wavs", None)
    return data


def _turn_printer(prompts_already_printed: bool):
    def show(turn) -> None:
        if not prompts_already_printed:
            print(f"robot: {turn.robot}")
        if turn.waited_s:
            print(f"(waited {turn.waited_s:g} s before asking again)")
        if turn.heard is not None:
            details = [f"confidence {turn.confidence:.2f}"]
            if turn.end_of_speech_to_decision_ms is not None:
                details.append(f"decided {turn.end_of_speech_to_decision_ms:.0f} ms after the end of speech")
            if turn.decoded:
                rejected = turn.heard in ("not_understood", "no_speech")
                details.append(f"best guess {turn.decoded!r} rejected" if rejected else f"decoded {turn.decoded!r}")
            print(f"human: {turn.heard} ({', '.join(details)})")
    return show
