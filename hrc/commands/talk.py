"""``hrc talk``: one live question and answer at the microphone.

The microphone opens first, before the recogniser loads and before the
question is asked, and what it hears from then on counts: an answer given
a second after the command starts is heard, not lost to start-up.  A cue
says when the robot listens and what it understands.
"""

from __future__ import annotations

import json
import sys

from kit.errors import InputError
from dialogue.answers import NO_SPEECH
from hrc.commands import options

from .asr import add_recogniser_option, build_recognizer

DEFAULT_QUESTION = "Should I do it? Please answer yes or no."


def register(subparsers) -> None:
    talk = subparsers.add_parser("talk", help="ask one yes/no question aloud and print what was heard")
    talk.add_argument("--device", default=None, type=options.device,
                      help="input (and output) device: a name such as pulse, or an index from --list-devices")
    talk.add_argument("--list-devices", action="store_true", help="list the audio devices that can record, then exit")
    talk.add_argument("--question", default=DEFAULT_QUESTION, help="what the robot asks")
    talk.add_argument("--text-only", action="store_true", help="print the question instead of speaking it")
    talk.add_argument("--wait", type=float, default=6.0, help="seconds to wait for speech to start (default 6)")
    talk.add_argument("--json", action="store_true", help="print the answer as JSON")
    add_recogniser_option(talk)
    talk.set_defaults(func=run_talk)


def run_talk(args) -> int:
    from speech.microphone import input_devices

    devices = input_devices()
    if args.list_devices:
        return _list(devices)
    if not devices and args.device is None:
        raise InputError("no default audio input device (PortAudio finds no sound card); choose one with --device "
                         "(see 'hrc talk --list-devices'), or start the null sink: scripts/null_sink.sh start")
    if not 0.5 <= args.wait <= 60:
        raise InputError(f"--wait {args.wait}: give seconds between 0.5 and 60")
    return _ask(args)


def _list(devices: list[dict]) -> int:
    if not devices:
        print("no input devices (PortAudio sees no sound card); scripts/null_sink.sh start makes one")
        return 0
    for d in devices:
        print(f"{d['index']:3d}  {d['name']}  ({d['max_input_channels']} in, {int(d['default_samplerate'])} Hz)")
    return 0


def _ask(args) -> int:
    from speech.microphone import MicrophoneSource

    device = args.device
    cues = sys.stderr if args.json else sys.stdout
    source = MicrophoneSource(device)
    try:
        source.open()                              # first: from here on, what is said is heard
        source.keep_backlog()
        print(f"[microphone {device or 'default'} on: answer whenever you like]", file=cues, flush=True)
        from speech.endpoint import Endpointing    # numpy, PocketSphinx, the models: loaded while it listens
        from speech.listener import MicrophoneListener
        from speech.tts import TtsSpeaker

        with build_recognizer(args.recogniser) as recognizer, \
                MicrophoneListener(source=source, endpointing=Endpointing(max_wait_s=args.wait), recognizer=recognizer,
                                   cue=cues) as listener:
            listener.open()
            speaker = TtsSpeaker(live=not args.text_only, text_only=args.text_only, device=device, mute=listener.muted)
            speaker.say(args.question)
            answer = listener.listen()
    finally:
        source.close()
    print(answer_line(args.question, answer, args.json))
    return 0


def answer_line(question: str, answer, as_json: bool) -> str:
    """What was heard, naming the delay it reports; no empty fields for what was not there."""
    heard_speech = "speech_end_s" in answer.timings and answer.intent != NO_SPEECH
    if as_json:
        data = {"question": question, "heard": answer.intent, "confidence": round(answer.confidence, 3)}
        if answer.heard:
            data["decoded"] = answer.heard
        if heard_speech:
            data["end_of_speech_to_decision_ms"] = round(answer.latency_ms, 1)
        return json.dumps(data)
    details = [f"confidence {answer.confidence:.2f}"]
    if answer.heard:
        details.append(f"decoder said {answer.heard!r}")
    if heard_speech:
        details.append(f"decided {answer.latency_ms:.0f} ms after the end of speech")
    else:
        details.append(_no_speech(answer))
    return f"heard: {answer.intent} ({', '.join(details)})"


def _no_speech(answer) -> str:
    if "waited_s" in answer.timings:
        return f"no speech within {answer.timings['waited_s']:g} s"
    return f"too quiet to be speech ({answer.timings.get('rejected_by', 'rejected')})"
