"""Held-out yes/no figures: the rejecting recogniser against the paper's plain grammar.

Both are measured in the same run on the report half of the speakers of
../shared/speech_commands_dev (real recordings, CC BY 4.0, never copied
into the repository); the calibration half was used to learn the
rejecting recogniser's numbers.  Also decodes the espeak-ng fixtures, which
are flow-test material, to show they still come out right.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
DEV = Path(os.environ.get("HRC_SPEECH_DEV", ROOT.parent / "shared" / "speech_commands_dev"))
TARGETS = {"accuracy": ">= 0.97", "false_accept": "<= 0.05", "ms_per_clip": "< 50"}


def held_out() -> dict[str, dict]:
    """Both recognisers on each clip in turn, so both see the same machine load."""
    import time
    from collections import Counter

    from speech.asr import YesNoRecognizer
    from speech.asr_eval import REPORT, labelled_clips, stderr_progress, summarise
    from speech.audio_source import read_wav

    clips = labelled_clips(DEV, REPORT)
    total = sum(len(p) for p in clips.values())
    progress = stderr_progress("benchmark asr")
    grammars = ("rejecting", "plain")
    confusion = {g: {f: Counter() for f in clips} for g in grammars}
    seconds = dict.fromkeys(grammars, 0.0)
    with YesNoRecognizer("rejecting") as rejecting, YesNoRecognizer("plain") as plain:
        recognizers = {"rejecting": rejecting, "plain": plain}
        done = 0
        for folder, paths in clips.items():
            for path in paths:
                pcm = read_wav(path)
                for grammar, recognizer in recognizers.items():
                    t0 = time.perf_counter()
                    confusion[grammar][folder][recognizer.decode(pcm).word] += 1
                    seconds[grammar] += time.perf_counter() - t0
                done += 1
                progress(done, total)
    return {g: summarise(confusion[g], seconds[g], total) for g in grammars}


def fixtures_check() -> dict:
    from speech.asr import YesNoRecognizer
    from speech.listener import ReplayListener

    clips = yaml.safe_load((ROOT / "audio_fixtures" / "manifest.yaml").read_text())["clips"]
    expected = {"yes": {"yes"}, "no": {"no"}, "other": {"not_understood", "no_speech"}, "silence": {"no_speech"}}
    with YesNoRecognizer() as recognizer:
        listener = ReplayListener([ROOT / "audio_fixtures" / c["file"] for c in clips], recognizer=recognizer)
        wrong = [c["file"] for c in clips if listener.listen().word not in expected[c["says"]]]
    return {"clips": len(clips), "wrong": wrong}


def _row(name: str, r: dict) -> str:
    fa = r["false_accept_by_folder"]
    return (f"{name:<10} {r['accuracy']:>8.3f} {r['folders']['yes']['rate']:>6.3f} {r['folders']['no']['rate']:>6.3f} "
            f"{r['false_accept']:>8.3f} {fa.get('oov', float('nan')):>8.3f} {fa.get('silence', float('nan')):>8.3f} "
            f"{r['ms_per_clip']:>8.1f}")


def main() -> None:
    if not (DEV / "yes").is_dir():
        print(f"asr: skipped: no real recordings at {DEV} (set HRC_SPEECH_DEV to a folder with yes/ no/ oov/ silence/)")
        return
    figures = held_out()
    rejecting, plain = figures["rejecting"], figures["plain"]
    print(f"held-out speakers of {DEV.name}: {rejecting['clips']} clips; targets {TARGETS}")
    print(f"{'grammar':<10} {'accuracy':>8} {'yes':>6} {'no':>6} {'false_acc':>8} {'oov':>8} {'silence':>8} {'ms/clip':>8}")
    print(_row("rejecting", rejecting))
    print(_row("plain", plain))
    ratio = rejecting["ms_per_clip"] / plain["ms_per_clip"]
    print(f"rejecting costs {ratio:.2f}x the plain grammar's decode time (clip by clip, same run)")
    fixtures = fixtures_check()
    print(f"espeak-ng fixtures through the replay path: {fixtures['clips'] - len(fixtures['wrong'])}/{fixtures['clips']} "
          f"as labelled{'; wrong: ' + ', '.join(fixtures['wrong']) if fixtures['wrong'] else ''}")
    print(json.dumps({"rejecting": rejecting, "plain": plain, "time_ratio": round(ratio, 2), "fixtures": fixtures}))


if __name__ == "__main__":
    main()
