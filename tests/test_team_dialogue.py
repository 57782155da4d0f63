"""Robots ask robots before the human, and one human hears one robot at a time (no speech: text fakes)."""

from architecture.messages import DIALOGUE_TOPIC, TEAMMATE_FINISH, Issue
from dialogue.answers import NO, YES, Answer, Utterance
from dialogue.config import DialogueLibrary
from dialogue.manager import TURN_TOPIC
from dialogue.team import ASK_TOPIC, REPLY_TOPIC, TeamDialogueManager
from hrc.prompt_queue import PromptQueue
from transport.bus import InProcessBus
from transport.clock import SimClock


class Voice:
    def __init__(self, name):
        self.name, self.said = name, []

    def say(self, text):
        self.said.append(text)
        return Utterance(text, None, 2.0)


class Human:
    def __init__(self, word=YES):
        self.word, self.heard = word, 0

    def listen(self, context=None):
        self.heard += 1
        return Answer(self.word, 0.9, audio_s=0.5)


def teammate(bus, name, can, why="ok"):
    asked = []

    def reply(message):
        payload = message.payload
        if payload["to"] == name:
            asked.append(payload)
            bus.publish(REPLY_TOPIC, {"seq": payload["seq"], "from": name, "to": payload["from"], "can": can, "why": why})
    bus.subscribe(ASK_TOPIC, reply)
    return asked


def manager(bus, human):
    voices = {"A": Voice("A"), "B": Voice("B")}
    return TeamDialogueManager(bus, DialogueLibrary(), voices, human, SimClock()), voices


def issue(node, kind, robot, pauses=True):
    return {**Issue(kind, node, 0, pauses=pauses, node=node).to_payload(), "robot": robot}


def test_a_teammate_that_can_reach_the_part_takes_the_leaf_and_the_human_is_never_asked():
    """Breaks if TeamDialogueManager asks the human before the teammate, or drops the teammate's name."""
    bus, human = InProcessBus(), Human()
    asked = teammate(bus, "B", can=True, why="the purple_top is within my reach")
    m, voices = manager(bus, human)
    bus.publish(DIALOGUE_TOPIC, issue("purple_top", "unreachable", "A"))
    bus.spin()
    resolution = bus.on("purple_top/resolution")[-1].payload
    assert resolution["resolution"] == TEAMMATE_FINISH and resolution["teammate"] == "B" and resolution["robot"] == "A"
    assert [a["from"] for a in asked] == ["A"] and human.heard == 0 and voices["A"].said == []
    turns = [t.payload for t in bus.on(TURN_TOPIC)]
    assert turns[0]["from"] == "A" and turns[0]["to"] == "B" and turns[0]["robot"].startswith("Robot B, I cannot reach")
    assert turns[0]["heard"] == YES


def test_when_no_teammate_can_help_the_asking_robot_names_itself_to_the_human_in_its_own_voice():
    bus, human = InProcessBus(), Human(NO)
    teammate(bus, "A", can=False, why="the pink_bar is beyond my reach")
    m, voices = manager(bus, human)
    bus.publish(DIALOGUE_TOPIC, issue("pink_bar", "dropped", "B"))
    bus.spin()
    assert voices["A"].said == [] and voices["B"].said[0].startswith("This is robot B. I dropped the pink bar")
    assert human.heard >= 1
    robot_turns = [t.payload for t in bus.on(TURN_TOPIC) if "to" in t.payload]
    assert robot_turns and robot_turns[0]["heard"] == NO and robot_turns[0]["decoded"] == "the pink_bar is beyond my reach"
    assert bus.on("pink_bar/resolution")[-1].payload["resolution"] != TEAMMATE_FINISH


def test_a_teammate_that_never_replies_counts_as_unable_and_the_human_is_asked():
    bus, human = InProcessBus(), Human(YES)
    m, voices = manager(bus, human)
    bus.publish(DIALOGUE_TOPIC, issue("pink_bar", "dropped", "A"))
    bus.spin()
    assert human.heard == 1 and voices["A"].said


def test_a_teammate_whose_process_went_is_not_asked():
    bus, human = InProcessBus(), Human(YES)
    asked = teammate(bus, "B", can=True)
    m, voices = manager(bus, human)
    bus.publish("peer/lost", {"role": "robot_B"})
    bus.publish(DIALOGUE_TOPIC, issue("purple_top", "unreachable", "A"))
    bus.spin()
    assert asked == [] and human.heard == 1 and voices["A"].said


def test_prompts_never_overlap_and_a_later_major_fault_goes_before_an_earlier_minor_one():
    """Breaks if PromptQueue handles an issue while the talk is ahead of the run's clock, or takes the minor one first."""
    from transport.lockstep import ClockOwner

    clock = ClockOwner()
    bus = InProcessBus(clock)
    clock.attach(bus)
    queue = PromptQueue(bus, clock)
    started = []
    queue.subscribe(DIALOGUE_TOPIC, lambda m: (started.append((m.payload["node"], clock.now)),
                                                            queue.talk_clock.advance(3.0)))
    bus.publish(DIALOGUE_TOPIC, issue("pink_bar", "dropped", "A"))
    bus.spin()
    clock.advance(0.5)
    bus.publish(DIALOGUE_TOPIC, issue("yellow_bar", "positioning", "B", pauses=False))
    bus.publish(DIALOGUE_TOPIC, issue("blue_leg", "missed", "A"))
    bus.spin()
    assert [node for node, _ in started] == ["pink_bar"] and len(bus.on("dialogue/queued")) == 2
    while len(started) < 3:
        clock.advance(0.5)
        queue.release()
    assert [node for node, _ in started] == ["pink_bar", "blue_leg", "yellow_bar"]
    assert started[1][1] >= 3.0 and started[2][1] >= 6.0  # each waited for the one before to be said
