"""One random scenario of the fault campaign, written as an ordinary scenario file.

A draw decides which parts fault and how (the human's hand makes each
fault happen for real: a part slid away just before the grasp is
``missed``, one taken out of the gripper while carried is ``dropped``, one
moved beyond reach before its turn is ``unreachable``, one on the
needs-human list is ``positioning``), whether a fault comes back on the
retry, whether a part is taken away for good, and what the human says:
yes / no in their several forms, a word that is no answer, or silence,
spoken by espeak-ng in voices and at rates the audio fixtures do not use,
with or without background noise.  The human then acts on whatever the
robot decided (puts the part back on a retry, places it on
``human_finish``, hands it over on ``robot_finish``, holds it while it is
positioned), so a correct robot always either finishes or gives up for a
reason it declares.

Everything a run needs is written beside its scenario file (the answers'
WAVs included), and the draw depends only on (seed, index): ``hrc run
FILE`` plays the same run again, and run 7 of a campaign is the same
whatever ``--runs`` or ``--jobs`` was.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from speech.audio_source import read_wav, write_wav
from speech.tts import render_wav

from .scenario import REPO

TREE = REPO / "data" / "trees" / "eket.yaml"
SCENE = REPO / "sim" / "scenes" / "eket.yaml"
#: the tree's leaves in the order the robot meets them; the OR's orange top only if the purple one is lost
PARTS = ("green_leg", "pink_bar", "yellow_bar", "blue_leg", "purple_top", "orange_top")
#: lies beyond reach in the scene itself: unreachable whenever it is tried
ALWAYS_UNREACHABLE = "purple_top"
FAULTS = ("missed", "dropped", "unreachable", "positioning")
TAKEN_AWAY = "taken_away"
#: a dialogue is asked at most this many times per part (the tree's retry bound)
MAX_ATTEMPTS = 4

#: voices and rates that no audio fixture uses (audio_fixtures/manifest.yaml)
VOICES = ("en-us+m1", "en-us+f2", "en-029", "en-gb-scotland", "en-us-nyc", "en+f4", "en-gb-x-rp+f1", "en+m7")
RATES = (110, 120, 200, 210, 225)
YES_FORMS = ("yes", "yeah")
NO_FORMS = ("no", "nope")
NOT_ANSWERS = ("window", "seven", "coffee", "thursday", "perhaps")
#: what one utterance of the human is: an answer, another word, or nothing
SAYS = {"yes": 0.35, "no": 0.35, "other": 0.15, "silence": 0.15}


@dataclass
class Draw:
    """What one draw chose, in words the campaign's table counts by."""

    index: int
    faults: dict[str, list[str]] = field(default_factory=dict)   # part -> fault types drawn for it
    repeated: list[str] = field(default_factory=list)             # parts whose fault comes back on the retry
    taken_away: list[str] = field(default_factory=list)
    utterances: list[str] = field(default_factory=list)           # e.g. "no en-029 120 noisy"

    @property
    def fault_types(self) -> list[str]:
        kinds = {kind for kinds in self.faults.values() for kind in kinds}
        if self.taken_away:
            kinds.add(TAKEN_AWAY)
        return sorted(kinds)


class ScenarioDraw:
    """Draws run ``index`` of the campaign seeded ``seed`` and writes it under ``folder``."""

    def __init__(self, seed: int, index: int, folder: Path) -> None:
        self.rng = np.random.default_rng([seed, index])
        self.seed = seed
        self.index = index
        self.folder = Path(folder)
        self.name = f"run_{index:03d}"
        self.audio = self.folder / "audio" / self.name
        self.draw = Draw(index)
        self.rules: list[dict] = []
        self.answers: list[dict] = []
        self.needs_human: list[str] = []
        self.clips = 0

    def write(self) -> tuple[Path, Draw]:
        self.audio.mkdir(parents=True, exist_ok=True)
        for part in PARTS:
            self._part(part)
        path = self.folder / f"{self.name}.yaml"
        scenario = {
            "name": self.name,
            "description": f"fault campaign seed {self.seed}, run {self.index}: {self._summary()}",
            "tree": str(TREE),                  # the project's files by absolute path, the run's own beside it
            "scene": str(SCENE),
            "robot_voice": "en-us",
            "needs_human": self.needs_human,
            "human": self.rules,
            "answers": self.answers,
        }
        path.write_text(f"# hrc campaign --seed {self.seed}: run {self.index}; replay it with: hrc run {path.name}\n"
                        + yaml.safe_dump(scenario, sort_keys=False, width=140, default_flow_style=None))
        return path, self.draw

    # -- the parts --------------------------------------------------------

    def _part(self, part: str) -> None:
        kinds = []
        if part == ALWAYS_UNREACHABLE:
            kinds.append("unreachable")
        elif self.rng.random() < 0.45:
            kinds.append(str(self.rng.choice(self._allowed(part))))
            if kinds[0] != "positioning" and self.rng.random() < 0.3:
                kinds.append("positioning")     # as in the paper: the retried part then needs aligning
        times = 2 if kinds and kinds[0] != "positioning" and part != ALWAYS_UNREACHABLE and self.rng.random() < 0.25 else 1
        if times == 2:
            self.draw.repeated.append(part)
        for kind in kinds:
            getattr(self, f"_{kind}")(part, times)
        if kinds:
            self.draw.faults[part] = kinds
            self._human_follows_the_robot(part)
        if part != "green_leg" and part != "orange_top" and self.rng.random() < (0.12 if part == ALWAYS_UNREACHABLE else 0.03):
            self._take_away(part)

    def _allowed(self, part: str) -> list[str]:
        """Faults this part can be given: the first leg has nothing before it to move it away, a second part
        moved beyond reach would land on the first, and the orange top has no room to slide toward the robot."""
        allowed = list(FAULTS)
        if part not in ("pink_bar", "yellow_bar", "blue_leg") or "unreachable" in self._drawn_kinds():
            allowed.remove("unreachable")
        if part == "orange_top":
            allowed.remove("missed")
        return allowed

    def _drawn_kinds(self) -> set[str]:
        return {kind for kinds in self.draw.faults.values() for kind in kinds}

    def _missed(self, part: str, times: int) -> None:
        """Slid toward the robot just before the gripper closes on it."""
        start = _start_xy(part)
        xy = [round(start[0] - float(self.rng.uniform(0.05, 0.07)), 3), round(start[1] + float(self.rng.uniform(-0.02, 0.02)), 3)]
        step = int(self.rng.integers(1, 3))
        self.rules.append({"when": {"object": part, "event": "step", "step": step}, "do": "move_part", "xyz": xy, "times": times})
        self._answers(part, "missed", times)

    def _dropped(self, part: str, times: int) -> None:
        """Taken out of the gripper after the grasp or on the way to the place."""
        step = int(self.rng.integers(4, 6))
        self.rules.append({"when": {"object": part, "event": "step", "step": step}, "do": "take_from_gripper", "times": times})
        self._answers(part, "dropped", times)

    def _unreachable(self, part: str, times: int) -> None:
        """Moved beyond the arm's reach (still in the head camera's view) while the first leg is being placed."""
        if part != ALWAYS_UNREACHABLE:
            xy = [round(float(self.rng.uniform(0.80, 0.85)), 3), round(float(self.rng.uniform(0.05, 0.12)), 3)]
            step = int(self.rng.integers(2, 7))
            self.rules.append({"when": {"object": "green_leg", "event": "step", "step": step}, "do": "move_part",
                               "part": part, "xyz": xy})
        self._answers(part, "unreachable", MAX_ATTEMPTS if part == ALWAYS_UNREACHABLE else times + 1)

    def _positioning(self, part: str, times: int) -> None:
        self.needs_human.append(part)
        self.rules.append({"when": {"object": part, "event": "issue", "issue": "positioning"}, "do": "hold", "times": MAX_ATTEMPTS})

    def _take_away(self, part: str) -> None:
        """The part is taken off the table for good while the first leg is being placed."""
        step = int(self.rng.integers(2, 7))
        self.rules.append({"when": {"object": "green_leg", "event": "step", "step": step}, "do": "take_away", "part": part})
        self.draw.taken_away.append(part)

    def _human_follows_the_robot(self, part: str) -> None:
        """Whatever the dialogue decided, the human does their share of it."""
        for resolution, action in (("robot_retry", "put_back"), ("human_finish", "place"), ("robot_finish", "hand_over")):
            if part == ALWAYS_UNREACHABLE and action == "put_back":
                continue                         # its place on the table is beyond reach: back is no help
            self.rules.append({"when": {"object": part, "event": "resolution", "resolution": resolution}, "do": action,
                               "times": MAX_ATTEMPTS})

    # -- what the human says ----------------------------------------------

    def _answers(self, part: str, issue: str, occurrences: int) -> None:
        for _ in range(occurrences):
            count = int(self.rng.integers(1, 4))
            self.answers.append({"object": part, "issue": issue, "wav": [self._clip() for _ in range(count)]})

    def _clip(self) -> str:
        says = str(self.rng.choice(list(SAYS), p=list(SAYS.values())))
        voice, rate = str(self.rng.choice(VOICES)), int(self.rng.choice(RATES))
        noisy = bool(self.rng.random() < 0.5)
        self.clips += 1
        path = self.audio / f"{self.clips:02d}_{says}.wav"
        if says == "silence":
            pcm = np.zeros(int(16000 * self.rng.uniform(1.5, 3.0)), dtype=np.int16)
            text = ""
        else:
            text = str(self.rng.choice({"yes": YES_FORMS, "no": NO_FORMS, "other": NOT_ANSWERS}[says]))
            render_wav(text, path, voice, rate)
            pcm = read_wav(path)
        if noisy or says == "silence":
            pcm = _with_noise(pcm, self.rng, snr_db=float(self.rng.uniform(12, 25)) if text else None)
        write_wav(path, pcm)
        self.draw.utterances.append(f"{text or 'silence'} {voice} {rate}{' noisy' if noisy else ''}")
        return _relative(path, self.folder)

    def _summary(self) -> str:
        faults = "; ".join(f"{p}: {'+'.join(k)}" for p, k in self.draw.faults.items()) or "none"
        extra = f"; repeated: {', '.join(self.draw.repeated)}" if self.draw.repeated else ""
        extra += f"; taken away: {', '.join(self.draw.taken_away)}" if self.draw.taken_away else ""
        return faults + extra


def _with_noise(pcm: np.ndarray, rng, snr_db: float | None) -> np.ndarray:
    """White noise under the speech at ``snr_db``, or a quiet room (-55 dBFS) under silence."""
    x = pcm.astype(np.float64)
    if snr_db is None or not np.any(x):
        level = 32768 * 10 ** (-55 / 20)
    else:
        level = np.sqrt(np.mean(x[np.abs(x) > 100] ** 2)) / 10 ** (snr_db / 20)
    noisy = x + rng.normal(0.0, level, len(x))
    return np.clip(noisy, -32768, 32767).astype(np.int16)


def _start_xy(part: str) -> tuple[float, float]:
    start = yaml.safe_load(SCENE.read_text())["parts"][part]["start"]
    return float(start["x"]), float(start["y"])


def _relative(path: Path, folder: Path) -> str:
    return os.path.relpath(Path(path).resolve(), Path(folder).resolve())


def draw_scenario(seed: int, index: int, folder: Path) -> tuple[Path, Draw]:
    """Write run ``index`` of campaign ``seed`` into ``folder``; its scenario file and what was drawn."""
    return ScenarioDraw(seed, index, folder).write()
