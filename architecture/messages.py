"""The fault interface's message vocabulary: topic names and payloads.

Every component that takes part in fault recovery speaks only these:
a leaf's fault monitor publishes an :class:`Issue` on ``<node>/issue``
(:class:`IssuePublisher`), the tree takes it up for the leaf and puts it
on ``dialogue``, and the dialogue answers with a resolution on
``<node>/resolution``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

DIALOGUE_TOPIC = "dialogue"
#: what the human did about a part, one message per action (a simulated human's fired rule)
HUMAN_ACTION_TOPIC = "human/action"

#: the issue a leaf raises when its behaviour reports FAILURE (a motion it could not finish)
FAILURE_ISSUE = "failure"

HUMAN_FINISH = "human_finish"
ROBOT_FINISH = "robot_finish"
COLLAB_FINISH = "collab_finish"
ROBOT_RETRY = "robot_retry"
#: the leaf is given up for good: not done, never chosen again, so an OR above it takes another branch
GIVE_UP = "give_up"
RESOLUTIONS = (HUMAN_FINISH, ROBOT_FINISH, COLLAB_FINISH, ROBOT_RETRY, GIVE_UP)
#: what each resolution does, for the reference page and `hrc dialogue` help
RESOLUTION_MEANINGS = {
    HUMAN_FINISH: "the human does the step; the leaf is done",
    ROBOT_FINISH: "the human helps briefly (hands the part over), the robot finishes; done when it has",
    COLLAB_FINISH: "both act at once (the human aligns while the robot places); done when placed",
    ROBOT_RETRY: "the leaf is reset to its state before it started; it may be chosen again later",
    GIVE_UP: "the leaf is given up: reset and never chosen again, so an OR takes another branch",
}
#: a team's robot-to-robot dialogues end in one of these: a teammate takes the leaf
#: (a resolution the team tree applies), or nobody can help and the human is asked
TEAMMATE_FINISH = "teammate_finish"
ASK_HUMAN = "ask_human"
TEAM_OUTCOMES = (TEAMMATE_FINISH, ASK_HUMAN)


def issue_topic(node: str) -> str:
    return f"{node}/issue"


def resolution_topic(node: str) -> str:
    return f"{node}/resolution"


def state_topic(node: str) -> str:
    return f"{node}/state"


@dataclass(frozen=True)
class Issue:
    """A fault seen while a leaf runs.

    ``pauses`` is False for minor issues (positioning): the dialogue still
    happens but the tree keeps running.
    """

    issue: str
    object: str
    step: int
    pauses: bool = True
    node: str = ""
    detail: str = ""
    dialogue: str = ""   # the dialogue that handles it, when not the one named like the issue

    @property
    def dialogue_name(self) -> str:
        return self.dialogue or self.issue

    def to_payload(self) -> dict:
        return asdict(self)

    @classmethod
    def from_payload(cls, payload: dict) -> "Issue":
        return cls(
            issue=str(payload["issue"]),
            object=str(payload["object"]),
            step=int(payload["step"]),
            pauses=bool(payload.get("pauses", True)),
            node=str(payload.get("node", "")),
            detail=str(payload.get("detail", "")),
            dialogue=str(payload.get("dialogue", "")),
        )


class IssuePublisher:
    """What a fault monitor calls to say a fault was seen: ``<node>/issue`` on the bus."""

    def __init__(self, bus, node: str) -> None:
        self.bus = bus
        self.node = node

    def __call__(self, issue: Issue) -> None:
        self.bus.publish(issue_topic(self.node), {**issue.to_payload(), "node": self.node})


def resolution_payload(node: str, resolution: str, **extra) -> dict:
    if resolution not in RESOLUTIONS + (TEAMMATE_FINISH,):
        raise ValueError(f"unknown resolution {resolution!r}; expected one of {', '.join(RESOLUTIONS + (TEAMMATE_FINISH,))}")
    return {"node": node, "resolution": resolution, **extra}
