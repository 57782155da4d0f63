"""``hrc talk``: one live question and answer at the microphone."""

from __future__ import annotations

import json

from kit.errors import InputError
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
    from speech.audio_source import input_devices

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
    from speech.endpoint import Endpointing
    from speech.listener import MicrophoneListener
    from speech.tts import TtsSpeaker

    device = args.device
    with build_recognizer(args.recogniser) as recognizer, \
            MicrophoneListener(device=device, endpointing=Endpointing(max_wait_s=args.wait), recognizer=recognizer) as listener:
        listener.open()
        speaker = TtsSpeaker(live=not args.text_only, text_only=args.text_only, device=device, mute=listener.muted)
        speaker.say(args.question)
        answer = listener.listen()
    if args.json:
        print(json.dumps({"question": args.question, "heard": answer.intent, "decoded": answer.heard,
                          "confidence": round(answer.confidence, 3), "latency_ms": round(answer.latency_ms, 1)}))
    else:
        print(f"heard: {answer.intent} (confidence {answer.confidence:.2f}, decoder said {answer.heard!r}, "
              f"{answer.latency_ms:.0f} ms after the end of speech)")
    return 0
