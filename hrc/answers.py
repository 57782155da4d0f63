"""The human's spoken answers in a scripted run, as real audio.

Each fault in a scenario has its own list of answers.  A recorded WAV is
replayed as it is; a text answer is first spoken by espeak-ng with the
named voice into a WAV.  Either way the audio goes through the real
endpointer and recogniser (``ReplayListener``), never a text shortcut.
"""

from __future__ import annotations

from pathlib import Path

from kit.errors import InputError
from architecture.messages import Issue
from dialogue.answers import NO_SPEECH, Answer, Context
from speech.listener import ReplayListener
from speech.tts import PromptFailed, render_wav

from .scenario import FaultAnswers, SpokenAnswer


def synthesise(answer: SpokenAnswer, out: Path) -> Path:
    """Speak a text answer into a WAV with espeak-ng (the human's voice), within the renderer's time bound."""
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        render_wav(answer.text, out, answer.voice, answer.rate)
    except PromptFailed as err:
        raise InputError(f"could not speak {answer.text!r} with voice {answer.voice!r} ({err}); "
                         f"list voices with 'espeak-ng --voices'") from None
    return out


class ScriptedAnswers:
    """The human's answers to each fault, from that fault's list in the scenario.

    The dialogue manager asks :meth:`for_issue` for the listener of the
    fault it is about to discuss; each list is used once, in order.
    """

    def __init__(self, faults: list[FaultAnswers], recognizer, audio_dir: Path) -> None:
        self.recognizer = recognizer
        self.unused = list(faults)
        self.audio_dir = audio_dir
        self.spoken = 0

    def for_issue(self, issue: Issue):
        match = next((f for f in self.unused if f.object == issue.object and f.issue == issue.issue), None)
        if match is None:
            return NoAnswerScripted()
        self.unused.remove(match)
        return ReplayListener([self._wav(answer) for answer in match.answers], recognizer=self.recognizer)

    def _wav(self, answer: SpokenAnswer) -> Path:
        if answer.wav is not None:
            return answer.wav
        self.spoken += 1
        safe = "".join(c if c.isalnum() else "_" for c in answer.text)[:24]
        return synthesise(answer, self.audio_dir / f"human_{self.spoken:03d}_{safe}.wav")


class NoAnswerScripted:
    """The human of a scenario that gives no answers for this fault: silence."""

    def listen(self, context: Context | None = None) -> Answer:
        return Answer(intent=NO_SPEECH, confidence=1.0, timings={"rejected_by": "no_answer_scripted"})
