"""The paper's scenario with every answer on the live audio path.

The PulseAudio null sink is the room: the robot's prompts are played into
it (its microphone, the sink's monitor, is muted meanwhile), and each
scripted answer WAV is played into it with paplay while the run's
microphone listener listens through sounddevice.  Nothing of the answer
reaches the dialogue except through that microphone.
"""

import dataclasses
import json
import subprocess

import pytest

from hrc.commands.run import resolve_scenario
from hrc.run import RunOptions, run_scenario

pytestmark = [pytest.mark.live_audio, pytest.mark.slow]


class HumanSpeakingIntoTheRoom:
    """Plays the scenario's answer for the fault under discussion into the sink, then lets the microphone hear it."""

    def __init__(self, microphone, scenario):
        self.microphone = microphone
        self.answers = {(f.object, f.issue): [a.wav for a in f.answers] for f in reversed(scenario.answers)}
        self.issue = None
        self.played = []

    def for_issue(self, issue):
        self.issue = issue  # the dialogue manager says which fault it is asking about
        return self

    def listen(self, context=None):
        queue = self.answers.get((self.issue.object, self.issue.issue), [])
        player = None
        if queue:
            wav = queue.pop(0)
            self.played.append(wav.name)
            player = subprocess.Popen(["paplay", "--device=robot_ear", str(wav)])
        try:
            return self.microphone.listen(context)
        finally:
            if player:
                player.wait(timeout=10)


def test_paper_scenario_answered_through_the_microphone(null_sink, tmp_path):
    humans = []

    def human_at_mic(microphone, scenario):
        humans.append(HumanSpeakingIntoTheRoom(microphone, scenario))
        return humans[-1]

    options = RunOptions(mic=True, device=null_sink, out=str(tmp_path / "live"), quiet=True, human_at_mic=human_at_mic,
                         realtime=False)  # the audio path is under test here, not the pacing
    quick_speaker = dataclasses.replace(resolve_scenario("paper"), robot_rate=330)  # prompts play in real time
    result = run_scenario(quick_speaker, options)
    s = result.summary
    assert s["expected"]["met"], s["expected"]["differences"]
    assert s["completed"] and s["constraint_violations"] == 0
    assert len(humans[0].played) == 5
    sessions = json.loads((result.report / "transcript.json").read_text())
    heard = [t["heard"] for session in sessions for t in session["turns"] if t["heard"]]
    assert heard == ["no", "yes", "yes", "yes", "yes"]
