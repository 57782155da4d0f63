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
WAVs included), and the draw depends only on (seed, index) (and on the
parts a campaign limits itself to, ``--parts``): ``hrc run FILE`` plays
the same run again, and run 7 of a campaign is the same whatever
``--runs`` or ``--jobs`` was.

Each drawn fault also says how to tell whether it happened
(:attr:`Draw.injections`): the human rule that makes it (its index in the
scenario's ``human`` list, which the run's summary names when the rule
fires), or nothing when the scene or the needs-human list makes it.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml

from kit.outputs import write_atomically
from speech.audio_source import read_wav, write_wav
from speech.noise import babble, mix, white
from speech.tts import render_wav

from .scenario import REPO

TREE = REPO / "data" / "trees" / "eket.yaml"
SCENE = REPO / "sim" / "scenes" / "eket.yaml"
DIALOGUES = REPO / "dialogue" / "configs"
#: the tree's leaves in the order the robot meets them; the OR's orange top only if the purple one is lost
PARTS = ("green_leg", "pink_bar", "yellow_bar", "blue_leg", "purple_top", "orange_top")
#: lies beyond reach in the scene itself: unreachable whenever it is tried
ALWAYS_UNREACHABLE = "purple_top"
#: the part whose steps time the human's moves on the others (unreachable, taken away)
FIRST = "green_leg"
FAULTS = ("missed", "dropped", "unreachable", "positioning")
TAKEN_AWAY = "taken_away"
#: a dialogue is asked at most this many times per part (the tree's retry bound)
MAX_ATTEMPTS = 4

#: voices and rates that no audio fixture uses (audio_fixtures/manifest.yaml)
VOICES = ("en-us+m1", "en-us+f2", "en-029", "en-gb-scotland", "en-us-nyc", "en+f4", "en-gb-x-rp+f1", "en+m7")
RATES = (110, 120, 200, 210, 225)
#: the robot's voices and rates (its prompts, and the voice under an answer said over it)
ROBOT_VOICES = ("en-us", "en-gb", "en-gb-x-rp", "en-gb-x-gbclan")   # voices the robot's TTS knows (hrc dialogue voices)
ROBOT_RATES = (150, 165, 180)


def answer_phrases() -> dict[str, tuple[str, ...]]:
    """What the human says for each answer: the shipped intents' phrases (dialogue/intents.yaml) that the
    recogniser understands today (its answer forms).  Phrases such as "sure", "go ahead" and "no thanks" are
    in the intents already; they join the draw once the recogniser's answer forms take them in."""
    from dialogue.answers import YES_NO
    from speech.asr_decoder import ANSWER_FORMS

    return {intent: tuple(p for p in YES_NO.intents[intent] if p in ANSWER_FORMS) for intent in ("yes", "no")}


PHRASES = answer_phrases()
YES_FORMS, NO_FORMS = PHRASES["yes"], PHRASES["no"]
NOT_ANSWERS = ("window", "seven", "coffee", "thursday", "perhaps")
#: what one utterance of the human is: an answer, another word, or nothing
SAYS = {"yes": 0.35, "no": 0.35, "other": 0.15, "silence": 0.15}
#: the room an utterance is said in: quiet, white noise, a crowd, or the robot still talking
ROOMS = {"quiet": 0.4, "white": 0.2, "babble": 0.2, "robot": 0.2}
#: signal-to-noise ratios (dB) of a noisy room; the robot's voice is a single talker, so nearer
SNR_DB = {"white": (12, 25), "babble": (12, 25), "robot": (10, 20)}
#: which way a part slides for ``missed``: across the fingers (y), away from its neighbours on the table
MISSED_SIDE = {"green_leg": -1, "pink_bar": 1, "yellow_bar": 1, "blue_leg": -1}
#: how far (m) across: beyond the open fingers (half the opening, a finger pad and half the part: 6.5 cm at most)
MISSED_ACROSS = (0.075, 0.085)
MISSED_ALONG = 0.02


@dataclass
class Draw:
    """What one draw chose, in words the campaign's table counts by."""

    index: int
    faults: dict[str, list[str]] = field(default_factory=dict)   # part -> fault types drawn for it
    repeated: list[str] = field(default_factory=list)             # parts whose fault comes back on the retry
    taken_away: list[str] = field(default_factory=list)
    utterances: list[str] = field(default_factory=list)           # e.g. "no en-029 120 babble"
    #: each drawn fault and the human rule that makes it ({part, kind, rule: index or None}); see the module doc
    injections: list[dict] = field(default_factory=list)
    taken_away_rules: dict[str, int] = field(default_factory=dict)  # part -> the rule that takes it away
    robot_voice: str = "en-us"

    @property
    def fault_types(self) -> list[str]:
        kinds = {kind for kinds in self.faults.values() for kind in kinds}
        if self.taken_away:
            kinds.add(TAKEN_AWAY)
        return sorted(kinds)

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> "Draw":
        return cls(**data)


class ScenarioDraw:
    """Draws run ``index`` of the campaign seeded ``seed`` and writes it under ``folder``."""

    #: the scene every run plays in, and its part beyond the robot's reach (a team's scene has none)
    scene = SCENE
    always_unreachable: str | None = ALWAYS_UNREACHABLE

    def __init__(self, seed: int, index: int, folder: Path, parts: tuple[str, ...] = PARTS) -> None:
        self.rng = np.random.default_rng([seed, index])
        self.seed = seed
        self.index = index
        self.folder = Path(folder)
        self.parts = tuple(p for p in PARTS if p in parts)
        self.name = f"run_{index:03d}"
        self.audio = self.folder / "audio" / self.name
        self.draw = Draw(index)
        self.rules: list[dict] = []
        self.answers: list[dict] = []
        self.needs_human: list[str] = []
        self.clips = 0

    def write(self) -> tuple[Path, Draw]:
        self.audio.mkdir(parents=True, exist_ok=True)
        self.draw.robot_voice = str(self.rng.choice(ROBOT_VOICES))
        self.robot_rate = int(self.rng.choice(ROBOT_RATES))
        voices = self._robot_voices()
        for part in self.parts:
            self._part(part)
        path = self.folder / f"{self.name}.yaml"
        scenario = {
            "name": self.name,
            "description": f"fault campaign seed {self.seed}, run {self.index}: {self._summary()}",
            "tree": self._tree(),               # the project's files by absolute path, the run's own beside it
            "scene": str(self.scene),
            "robot_voice": self.draw.robot_voice,
            **voices,
            "robot_rate": self.robot_rate,
            "needs_human": self.needs_human,
            "human": self.rules,
            "answers": self.answers,
        }
        path.write_text(f"# hrc campaign --seed {self.seed}: run {self.index}; replay it with: hrc run {path.resolve()}\n"
                        + yaml.safe_dump(scenario, sort_keys=False, width=140, default_flow_style=None))
        return path, self.draw

    def _robot_voices(self) -> dict:
        """More than one robot's voices, for a team's scenario (none for one robot)."""
        return {}

    def _tree(self) -> str:
        """The eket tree, or (with fewer parts) the same tree without the others, written beside the scenarios."""
        if self.parts == PARTS:
            return str(TREE)
        spec = yaml.safe_load(TREE.read_text())
        spec["name"] = f"eket_{len(self.parts)}_parts"
        spec["root"] = _only(spec["root"], self.parts)
        path = self.folder / f"tree_{'+'.join(self.parts)}.yaml"
        text = yaml.safe_dump(spec, sort_keys=False)
        if not path.is_file() or path.read_text() != text:
            write_atomically(path, lambda temporary: temporary.write_text(text))
        return path.name

    # -- the parts --------------------------------------------------------

    def _part(self, part: str) -> None:
        kinds = []
        if part == self.always_unreachable:
            kinds.append("unreachable")
        elif self.rng.random() < 0.45:
            kinds.append(str(self.rng.choice(self._allowed(part))))
            if kinds[0] != "positioning" and self.rng.random() < 0.3:
                kinds.append("positioning")     # as in the paper: the retried part then needs aligning
        times = 2 if kinds and kinds[0] != "positioning" and part != self.always_unreachable and self.rng.random() < 0.25 else 1
        if times == 2:
            self.draw.repeated.append(part)
        for kind in kinds:
            rule = len(self.rules) if kind != "positioning" and part != self.always_unreachable else None
            getattr(self, f"_{kind}")(part, times)
            self.draw.injections.append({"part": part, "kind": kind, "rule": rule})
        if kinds:
            self.draw.faults[part] = kinds
            self._human_follows_the_robot(part)
        chance = 0.12 if part == self.always_unreachable else 0.03
        if FIRST in self.parts and part not in (FIRST, "orange_top") and self.rng.random() < chance:
            self._take_away(part)

    def _allowed(self, part: str) -> list[str]:
        """Faults this part can be given: the first leg has nothing before it to move it away, a second part
        moved beyond reach would land on the first, and the orange top has no room to slide toward the robot."""
        allowed = list(FAULTS)
        if (part not in ("pink_bar", "yellow_bar", "blue_leg") or FIRST not in self.parts
                or "unreachable" in self._drawn_kinds()):
            allowed.remove("unreachable")
        if part == "orange_top":
            allowed.remove("missed")
        return allowed

    def _drawn_kinds(self) -> set[str]:
        return {kind for kinds in self.draw.faults.values() for kind in kinds}

    def _missed(self, part: str, times: int) -> None:
        """Slid sideways, clear of the open fingers, just before the gripper closes on it.

        Across the fingers, not along the part: a part slid along its length
        still lies between the fingers, is grasped off-centre and put down
        off its target (a ``failure`` at step 8, not a ``missed``)."""
        xy = missed_spot(part, self.rng, self.scene)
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
        if part != self.always_unreachable:
            xy = [round(float(self.rng.uniform(0.80, 0.85)), 3), round(float(self.rng.uniform(0.05, 0.12)), 3)]
            step = int(self.rng.integers(2, 7))
            self.rules.append({"when": {"object": FIRST, "event": "step", "step": step}, "do": "move_part",
                               "part": part, "xyz": xy})
        self._answers(part, "unreachable", MAX_ATTEMPTS if part == self.always_unreachable else times + 1)

    def _positioning(self, part: str, times: int) -> None:
        self.needs_human.append(part)
        self.rules.append({"when": {"object": part, "event": "issue", "issue": "positioning"}, "do": "hold", "times": MAX_ATTEMPTS})

    def _take_away(self, part: str) -> None:
        """The part is taken off the table for good while the first leg is being placed."""
        step = int(self.rng.integers(2, 7))
        self.draw.taken_away_rules[part] = len(self.rules)
        self.rules.append({"when": {"object": FIRST, "event": "step", "step": step}, "do": "take_away", "part": part})
        self.draw.taken_away.append(part)

    def _human_follows_the_robot(self, part: str) -> None:
        """Whatever the dialogue decided, the human does their share of it."""
        for resolution, action in (("robot_retry", "put_back"), ("human_finish", "place"), ("robot_finish", "hand_over")):
            if part == self.always_unreachable and action == "put_back":
                continue                         # its place on the table is beyond reach: back is no help
            self.rules.append({"when": {"object": part, "event": "resolution", "resolution": resolution}, "do": action,
                               "times": MAX_ATTEMPTS})

    # -- what the human says ----------------------------------------------

    def _answers(self, part: str, issue: str, occurrences: int) -> None:
        for _ in range(occurrences):
            count = int(self.rng.integers(1, 4))
            self.answers.append({"object": part, "issue": issue, "wav": [self._clip(part, issue) for _ in range(count)]})

    def _clip(self, part: str, issue: str) -> str:
        says = str(self.rng.choice(list(SAYS), p=list(SAYS.values())))
        voice, rate = str(self.rng.choice(VOICES)), int(self.rng.choice(RATES))
        room = str(self.rng.choice(list(ROOMS), p=list(ROOMS.values())))
        self.clips += 1
        path = self.audio / f"{self.clips:02d}_{says}.wav"
        if says == "silence":
            pcm = np.zeros(int(16000 * self.rng.uniform(1.5, 3.0)), dtype=np.int16)
            text = ""
        else:
            text = str(self.rng.choice(PHRASES.get(says, NOT_ANSWERS)))
            render_wav(text, path, voice, rate)
            pcm = read_wav(path)
        pcm = self._in_room(pcm, room, part, issue)
        write_wav(path, pcm)
        self.draw.utterances.append(f"{text or 'silence'} {voice} {rate} {room}")
        return _relative(path, self.folder)

    def _in_room(self, pcm: np.ndarray, room: str, part: str, issue: str) -> np.ndarray:
        """The utterance as the microphone hears it in ``room``; a silence is never perfectly quiet."""
        if room == "quiet":
            return _quiet_room(pcm, self.rng) if not np.any(pcm) else pcm
        snr = float(self.rng.uniform(*SNR_DB[room]))
        reference = None if np.any(pcm) else _speech_power()
        if room == "white":
            noise = white(len(pcm), self.rng)
        elif room == "babble":
            noise = babble(list(_crowd()), len(pcm), self.rng)
        else:
            noise = _robot_saying(self.draw.robot_voice, self.robot_rate, _question(issue, part), len(pcm), self.rng)
        return mix(pcm, noise, snr, reference_power=reference)

    def _summary(self) -> str:
        faults = "; ".join(f"{p}: {'+'.join(k)}" for p, k in self.draw.faults.items()) or "none"
        extra = f"; repeated: {', '.join(self.draw.repeated)}" if self.draw.repeated else ""
        extra += f"; taken away: {', '.join(self.draw.taken_away)}" if self.draw.taken_away else ""
        return faults + extra


def missed_spot(part: str, rng, scene: Path = SCENE) -> list[float]:
    """Where ``part`` is slid for ``missed``: across the fingers, clear of them, away from its neighbours."""
    start = _start_xy(part, scene)
    across = MISSED_SIDE[part] * float(rng.uniform(*MISSED_ACROSS))
    return [round(start[0] + float(rng.uniform(-MISSED_ALONG, MISSED_ALONG)), 3), round(start[1] + across, 3)]


def _quiet_room(pcm: np.ndarray, rng) -> np.ndarray:
    """A quiet room (-55 dBFS of white noise) under a silence."""
    level = 32768 * 10 ** (-55 / 20)
    return np.clip(pcm.astype(np.float64) + rng.normal(0.0, level, len(pcm)), -32768, 32767).astype(np.int16)


def _robot_saying(voice: str, rate: int, text: str, n: int, rng) -> np.ndarray:
    """The robot's question in its own voice, overlapping the answer from a drawn offset, looped to ``n`` samples."""
    speech = _rendered(text, voice, rate).astype(np.float64)
    start = int(rng.integers(0, max(1, len(speech) // 2)))
    return np.resize(np.roll(speech, -start), n)


def _question(issue: str, part: str) -> str:
    """The first thing the robot says about ``issue`` (its dialogue's initial state), about ``part``."""
    config = yaml.safe_load((DIALOGUES / f"{issue}.yaml").read_text())
    text = config["states"][config["initial"]]["say"]
    return text.replace("{part}", part.replace("_", " ")).split("{")[0]


@lru_cache(maxsize=64)
def _rendered(text: str, voice: str, rate: int) -> np.ndarray:
    """espeak-ng's rendering, kept per process: it is the same every time."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "speech.wav"
        render_wav(text, path, voice, rate)
        return read_wav(path)


@lru_cache(maxsize=1)
def _crowd() -> tuple[np.ndarray, ...]:
    """A crowd's voices for babble: sentences that are no answer, in the robot's and the humans' voices."""
    lines = ("the meeting moved to thursday", "put the coffee by the window", "seven of them came late",
             "perhaps we should order lunch")
    return tuple(_rendered(line, voice, 160) for line in lines for voice in (*ROBOT_VOICES[:2], *VOICES[:2]))


@lru_cache(maxsize=1)
def _speech_power() -> float:
    """The power of a spoken answer, the reference for noise under a silence."""
    speech = _rendered("yes", "en-us", 160).astype(np.float64)
    return float(np.mean(speech[np.abs(speech) > 100] ** 2))


def _only(node: dict, parts: tuple[str, ...]) -> dict | None:
    """``node`` without the leaves whose object is not in ``parts``; a goal left with one child becomes it."""
    if node.get("type") == "leaf":
        return node if node["object"] in parts else None
    children = [c for c in (_only(child, parts) for child in node["children"]) if c is not None]
    if not children:
        return None
    return children[0] if len(children) == 1 else {**node, "children": children}


@lru_cache(maxsize=None)
def _start_xy(part: str, scene: Path = SCENE) -> tuple[float, float]:
    start = yaml.safe_load(Path(scene).read_text())["parts"][part]["start"]
    return float(start["x"]), float(start["y"])


def _relative(path: Path, folder: Path) -> str:
    return os.path.relpath(Path(path).resolve(), Path(folder).resolve())


def draw_scenario(seed: int, index: int, folder: Path, parts: tuple[str, ...] = PARTS) -> tuple[Path, Draw]:
    """Write run ``index`` of campaign ``seed`` into ``folder``; its scenario file and what was drawn."""
    return ScenarioDraw(seed, index, folder, parts).write()
