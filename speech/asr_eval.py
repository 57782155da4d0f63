"""Score a recogniser on a folder of labelled clips.

A clip folder has ``yes/`` and ``no/`` subfolders, whose clips must be
heard as their own word, and any other subfolders (``oov/``, ``silence/``
...), whose clips must be rejected.  Clips are split by speaker (the hex
id in a Speech Commands file name; the file name when there is none) into
a calibration part and a report part, so that thresholds are learned on
some people and judged on others.
"""

from __future__ import annotations

import hashlib
import re
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Callable

from kit.errors import InputError

from dialogue.answers import ANSWER_WORDS, NO, YES
from .audio_source import AudioFileError, read_wav

ANSWER_FOLDERS = (YES, NO)
CALIBRATION, REPORT, ALL = "calibration", "report", "all"
PARTS = (ALL, CALIBRATION, REPORT)
_SPEAKER = re.compile(r"([0-9a-f]{8})_nohash")


def speaker_of(path: Path) -> str:
    match = _SPEAKER.search(path.name)
    return match.group(1) if match else path.name


def part_of(path: Path) -> str:
    """A stable half of the speakers: the same person is never in both parts."""
    digest = hashlib.sha256(speaker_of(path).encode()).digest()
    return CALIBRATION if digest[0] % 2 == 0 else REPORT


def labelled_clips(root: str | Path, part: str = ALL) -> dict[str, list[Path]]:
    """Folder name -> its WAV clips (sorted), restricted to one part if asked."""
    root = Path(root)
    if not root.is_dir():
        raise InputError(f"{root}: not a folder; give a folder with yes/ and no/ subfolders of WAV clips")
    folders = {d.name: sorted(d.glob("*.wav")) for d in sorted(root.iterdir()) if d.is_dir()}
    missing = [name for name in ANSWER_FOLDERS if not folders.get(name)]
    if missing:
        raise InputError(f"{root}: no WAV clips in {'/ and '.join(missing)}/; "
                         "a clip folder needs yes/ and no/ subfolders (other subfolders hold clips to reject)")
    if part != ALL:
        folders = {name: [p for p in paths if part_of(p) == part] for name, paths in folders.items()}
        left_out = [name for name in ANSWER_FOLDERS if not folders.get(name)]
        if left_out:  # an accuracy without one of the two answers would be half a figure
            raise InputError(f"{root}: the {part} part has no clips in {'/ and '.join(left_out)}/ "
                             f"(its speakers all fall in the other part); use --part all or add speakers")
    return {name: paths for name, paths in folders.items() if paths}


def expected_word(folder: str) -> str | None:
    return folder if folder in ANSWER_FOLDERS else None


def evaluate(clips: dict[str, list[Path]], recognizer, progress: Callable[[int, int], None] | None = None) -> dict:
    """Decode every clip whole and count; the figures ``hrc asr eval`` prints.

    A clip that cannot be read is left out of the figures and listed under
    ``unreadable`` with its reason, so one bad file does not void the rest."""
    confusion = {folder: Counter() for folder in clips}
    unreadable: list[str] = []
    decode_s = 0.0
    total = sum(len(paths) for paths in clips.values())
    done = 0
    for folder, paths in clips.items():
        for path in paths:
            done += 1
            try:
                pcm = read_wav(path)
            except AudioFileError as err:
                unreadable.append(str(err))
                continue
            t0 = time.perf_counter()
            answer = recognizer.decode(pcm)
            decode_s += time.perf_counter() - t0
            confusion[folder][answer.word] += 1
            if progress:
                progress(done, total)
    return {**summarise(confusion, decode_s, total - len(unreadable)), "unreadable": unreadable}


def summarise(confusion: dict[str, Counter], decode_s: float, total: int) -> dict:
    answers = [f for f in confusion if expected_word(f)]
    rejects = [f for f in confusion if not expected_word(f)]
    right = sum(confusion[f][f] for f in answers)
    n_answers = sum(sum(confusion[f].values()) for f in answers)
    accepted = {f: confusion[f][YES] + confusion[f][NO] for f in rejects}
    n_rejects = sum(sum(confusion[f].values()) for f in rejects)
    folders = {}
    for f, counts in confusion.items():
        n = sum(counts.values())
        good = counts[f] if expected_word(f) else n - accepted[f]
        folders[f] = {"clips": n, "right": good, "rate": round(good / n, 4) if n else None}
    return {
        "accuracy": round(right / n_answers, 4) if n_answers else None,
        "false_accept": round(sum(accepted.values()) / n_rejects, 4) if n_rejects else None,
        "false_accept_by_folder": {f: round(accepted[f] / sum(confusion[f].values()), 4) for f in rejects},
        "ms_per_clip": round(1000 * decode_s / total, 2) if total else None,
        "clips": total,
        "folders": folders,
        "confusion": {f: {w: confusion[f][w] for w in ANSWER_WORDS} for f in confusion},
    }


def format_table(report: dict) -> str:
    """The confusion table as text: one row per folder, one column per answer."""
    width = max(len(f) for f in report["confusion"]) + 2
    lines = ["".ljust(width) + "".join(w.rjust(16) for w in ANSWER_WORDS)]
    for folder, row in report["confusion"].items():
        lines.append(folder.ljust(width) + "".join(str(row[w]).rjust(16) for w in ANSWER_WORDS))
    return "\n".join(lines)


def stderr_progress(label: str) -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        if done % 50 == 0 or done == total:
            print(f"{label}: {done}/{total} clips", file=sys.stderr, flush=True)
    return show
