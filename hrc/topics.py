"""Every topic of a run, declared once: its key, the role that publishes it, who listens, and its payload.

The lower layers name the topics they speak, because they may not import
this package: the fault interface in :mod:`architecture.messages` and
:mod:`architecture.remote`, the clock in :mod:`transport.lockstep`, the
dialogue's reports in :mod:`dialogue.manager`.  The application's own
topics are named here, and :data:`TOPICS` catalogues them all.  What
reads the catalogue: the Zenoh role policy (:data:`MAY_PUBLISH`, handed to
every bus), the topology picture (:mod:`hrc.topology`), the recorder and
the analysis, and the test that every topic published anywhere is
declared (tests/test_topics.py).

A payload type is a dataclass: its fields without defaults must be in the
payload, no field outside it (or its ``EXTRA`` names, for keys that are
Python words) may be (:func:`payload_problems`).  Where a lower layer
already has the dataclass (an :class:`~architecture.messages.Issue`, a
dialogue :class:`~dialogue.machine.Turn`) the payload type extends it, so
the two cannot drift apart.  Media
topics (``media/...``) carry bytes besides their small JSON header: they
are signed like every message but kept out of the bus's record.
"""

from __future__ import annotations

import fnmatch
from dataclasses import MISSING, dataclass, field, fields
from typing import ClassVar

from architecture.claims import claim_topic
from architecture.messages import DIALOGUE_TOPIC, HUMAN_ACTION_TOPIC, Issue, issue_topic, resolution_topic, state_topic
from architecture.remote import POTENTIALS_TOPIC, SENSE_TOPIC, command_topic, sense_topic, step_topic
from dialogue.machine import Turn
from dialogue.manager import FAILURE_TOPIC, TURN_TOPIC, WARNING_TOPIC
from dialogue.team import ASK_TOPIC as TEAM_ASK_TOPIC, REPLY_TOPIC as TEAM_REPLY_TOPIC, robot_peer, robot_role
from transport.bus import JOINED_TOPIC, LOST_TOPIC, REFUSED_TOPIC, RolePolicy
from transport.lockstep import CLOCK_TOPIC, ready_topic

TREE, ROBOT, DIALOGUE = "tree", "robot", "dialogue"
ROLES = (TREE, ROBOT, DIALOGUE)
#: a team's roles besides the tree and the dialogue: the one world, and each robot's controller (robot_<name>)
WORLD, TEAM_ROBOT = "world", "robot_*"
#: the bus itself (messages about peers and refusals, local to each node, never sent)
BUS = "bus"
#: a node that only listens and writes (the recorder, the report)
RECORDER = "recorder"

#: the tree's last word: whether the task completed, and the outcome in one line
END_TOPIC = "run/end"
#: what the tree noticed about the run itself (a part that went)
RUN_WARNING_TOPIC = "run/warning"
#: the recorder asks for what only one process sees, at these rates (sent once, before the first cycle)
RECORD_TOPIC = "run/record"
#: the tree asks the robot how its world is doing now; the robot answers on ROBOT_STATUS_TOPIC
ASK_ROBOT_TOPIC, ROBOT_STATUS_TOPIC = "robot/ask", "robot/status"
#: the robot's answer to the run's end: what the world looks like then
ROBOT_FINAL_TOPIC = "robot/final"
#: the world as the robot's process sees it, at the recording's rate; its fixed parts once, when asked
POSES_TOPIC, SCENE_TOPIC = "robot/poses", "robot/scene"
#: every node's activation level, potential and state, at the recording's rate
LEVELS_TOPIC = "tree/levels"
#: a fault that waits while another is still being said (one human, two robots)
QUEUED_TOPIC = "dialogue/queued"
#: the binary media channel: camera frames (JPEG), the annotated snapshots at each fault (PNG), the dialogue's audio (WAV)
MEDIA_PREFIX = "media/"
CAMERA_TOPIC = MEDIA_PREFIX + "camera/*"
SNAPSHOT_TOPIC = MEDIA_PREFIX + "snapshot"
AUDIO_TOPIC = MEDIA_PREFIX + "audio"

ANY = "*"  # stands for a leaf's name in the keys below


def camera_topic(camera: str) -> str:
    return f"{MEDIA_PREFIX}camera/{camera}"


def is_media(topic: str) -> bool:
    return topic.startswith(MEDIA_PREFIX)


# -- payloads ------------------------------------------------------------------

@dataclass(frozen=True)
class IssuePayload(Issue):
    asked_again: bool = False  # the tree asks a dialogue that came back about what its predecessor left open
    robot: str = ""            # in a team: the robot whose leaf it is


@dataclass(frozen=True)
class ResolutionPayload:
    node: str
    resolution: str
    issue: str | None = None
    object: str = ""
    turns: int = 0
    final_state: str = ""
    failed: str | None = None
    by: str = ""
    robot: str = ""        # in a team: whose leaf, and the teammate that takes it over (teammate_finish)
    teammate: str = ""


@dataclass(frozen=True)
class StatePayload:
    node: str
    object: str
    event: str
    cycle: int
    issue: str = ""
    resolution: str = ""
    by: str = ""
    attempts: int = 0


@dataclass(frozen=True)
class CommandPayload:
    node: str
    command: str
    seq: int
    resolution: str = ""


@dataclass(frozen=True)
class StepPayload:
    node: str
    seq: int
    status: str
    step_index: int
    failure: str = ""


@dataclass(frozen=True)
class ClockPayload:
    t: float
    cycle: int
    sense: list = field(default_factory=list)


@dataclass(frozen=True)
class ReadyPayload:
    t: float
    potentials: dict = field(default_factory=dict)
    held: int = 0
    percepts: dict = field(default_factory=dict)  # a team's world: robot -> leaf -> [potential, within reach]


@dataclass(frozen=True)
class RelayedPayload:
    seq: int


@dataclass(frozen=True)
class SensePayload:
    seq: int
    nodes: list


@dataclass(frozen=True)
class PotentialsPayload:
    seq: int
    potentials: dict


@dataclass
class TurnPayload(Turn):
    EXTRA: ClassVar[tuple[str, ...]] = ("from", "to")  # a turn between two robots of a team
    node: str = ""
    issue: str = ""
    object: str = ""
    step: int = 0


@dataclass(frozen=True)
class HumanActionPayload:
    EXTRA: ClassVar[tuple[str, ...]] = ("step", "issue", "resolution")  # the rule's event, named by its kind
    rule: int
    action: str
    object: str
    event: str
    sim_t: float
    part: str | None = None


@dataclass(frozen=True)
class ClaimPayload:
    node: str
    robot: str
    holder: str = ""
    why: str = ""
    bid: float = 0.0


@dataclass(frozen=True)
class TeamAskPayload:
    EXTRA: ClassVar[tuple[str, ...]] = ("from", "to", "node", "issue", "object", "text")
    seq: int


@dataclass(frozen=True)
class TeamReplyPayload:
    EXTRA: ClassVar[tuple[str, ...]] = ("from", "to")
    seq: int
    can: bool
    why: str = ""


@dataclass(frozen=True)
class QueuedPayload:
    node: str | None
    issue: str | None
    robot: str | None
    waiting: int


@dataclass(frozen=True)
class WarningPayload:
    warning: str


@dataclass(frozen=True)
class FailurePayload:
    failure: str


@dataclass(frozen=True)
class EndPayload:
    completed: bool
    outcome: str


@dataclass(frozen=True)
class RecordPayload:
    camera_hz: float
    state_hz: float


@dataclass(frozen=True)
class AskPayload:
    seq: int


@dataclass(frozen=True)
class StatusPayload:
    seq: int
    human_busy: bool


@dataclass(frozen=True)
class FinalPayload:
    placed: list
    snapshots: list
    part_positions: dict


@dataclass(frozen=True)
class PosesPayload:
    parts: dict            # part -> [x, y, z, qx, qy, qz, qw]
    robots: dict           # "robot" (a team's others "robot_<name>") -> {gripper: [x, y, z, qx, qy, qz, qw], held,
                           #   links: each link's [x, y, z, qx, qy, qz, qw], parents: each link's parent (-1: the base)}


@dataclass(frozen=True)
class ScenePayload:
    parts: dict            # part -> {size, rgb, target: [x, y, z, qx, qy, qz, qw]}
    table: dict            # {centre, size}


@dataclass(frozen=True)
class LevelsPayload:
    nodes: list            # [name, kind, depth, level, potential, state] depth first


@dataclass(frozen=True)
class CameraPayload:       # + the JPEG
    camera: str
    frame_t: float
    width: int
    height: int
    focal_px: float
    pose: list             # the camera's 4 x 4 pose in the world, row by row
    blobs: dict            # part -> [x, y, w, h]
    rendered_for_recording: bool = False


@dataclass(frozen=True)
class SnapshotPayload:     # + the PNG
    name: str


@dataclass(frozen=True)
class AudioPayload:        # + the WAV
    path: str              # where it goes inside the report


@dataclass(frozen=True)
class PeerPayload:
    role: str


@dataclass(frozen=True)
class RefusedPayload:
    key: str
    role: str
    why: str


# -- the catalogue -------------------------------------------------------------

@dataclass(frozen=True)
class Topic:
    key: str
    role: str
    payload: type
    listeners: tuple[str, ...]
    about: str

    @property
    def media(self) -> bool:
        return is_media(self.key)

    def matches(self, topic: str) -> bool:
        return fnmatch.fnmatchcase(topic, self.key)


TOPICS: tuple[Topic, ...] = (
    # the tree
    Topic(CLOCK_TOPIC, TREE, ClockPayload, (ROBOT, DIALOGUE), "the run's time, each cycle; 'sense' asks for potentials"),
    Topic(command_topic(ANY), TREE, CommandPayload, (ROBOT,), "start / step / resolve / reset / stop a leaf's behaviour"),
    Topic(SENSE_TOPIC, TREE, SensePayload, (ROBOT,), "the leaves' potentials, asked for between cycles"),
    Topic(ASK_ROBOT_TOPIC, TREE, AskPayload, (ROBOT,), "is the human still moving?"),
    Topic(state_topic(ANY), TREE, StatePayload, (RECORDER,), "a leaf started, paused, resumed, was reset, done, given up"),
    Topic(DIALOGUE_TOPIC, TREE, IssuePayload, (DIALOGUE, ROBOT, RECORDER), "a fault to talk through (the issue)"),
    Topic(END_TOPIC, TREE, EndPayload, (ROBOT, DIALOGUE, RECORDER), "the run ended: completed?, outcome"),
    Topic(RUN_WARNING_TOPIC, TREE, WarningPayload, (RECORDER,), "a part of the run went"),
    Topic(RECORD_TOPIC, TREE, RecordPayload, (ROBOT,), "the recorder's rates: publish poses and frames"),
    Topic(LEVELS_TOPIC, TREE, LevelsPayload, (RECORDER,), "each node's level, potential and state"),
    Topic(claim_topic(ANY), TREE, ClaimPayload, (ROBOT, RECORDER), "a team: which robot works on which leaf"),
    # the robot
    Topic(ready_topic(ROBOT), ROBOT, ReadyPayload, (TREE,), "caught up with the clock (with the potentials)"),
    Topic(issue_topic(ANY), ROBOT, IssuePayload, (TREE,), "a fault monitor saw a fault"),
    Topic(step_topic(ANY), ROBOT, StepPayload, (TREE,), "a leaf's step report"),
    Topic(POTENTIALS_TOPIC, ROBOT, PotentialsPayload, (TREE,), "the leaves' potentials"),
    Topic(ROBOT_STATUS_TOPIC, ROBOT, StatusPayload, (TREE,), "whether the human is still moving"),
    Topic(ROBOT_FINAL_TOPIC, ROBOT, FinalPayload, (TREE, RECORDER), "placed parts, snapshots, final positions"),
    Topic(SCENE_TOPIC, ROBOT, ScenePayload, (RECORDER,), "the parts' sizes, colours and targets, the table"),
    Topic(POSES_TOPIC, ROBOT, PosesPayload, (RECORDER,), "parts, gripper and PR2 links"),
    Topic(CAMERA_TOPIC, ROBOT, CameraPayload, (RECORDER,), "a camera frame (JPEG) with its blobs"),
    Topic(SNAPSHOT_TOPIC, ROBOT, SnapshotPayload, (RECORDER,), "the cameras at a fault, blobs drawn (PNG)"),
    Topic(HUMAN_ACTION_TOPIC, ROBOT, HumanActionPayload, (RECORDER,), "what the simulated human did, and why"),
    Topic(TEAM_REPLY_TOPIC, ROBOT, TeamReplyPayload, (DIALOGUE,), "a team: a teammate's answer (can it help?)"),
    # the dialogue
    Topic(ready_topic(DIALOGUE), DIALOGUE, ReadyPayload, (TREE,), "caught up with the clock (words still held)"),
    Topic(resolution_topic(ANY), DIALOGUE, ResolutionPayload, (TREE, ROBOT, RECORDER), "how a fault ends"),
    Topic(TURN_TOPIC, DIALOGUE, TurnPayload, (RECORDER,), "what the robot said and what it heard"),
    Topic(WARNING_TOPIC, DIALOGUE, WarningPayload, (RECORDER,), "an issue with no dialogue"),
    Topic(FAILURE_TOPIC, DIALOGUE, FailurePayload, (RECORDER,), "a dialogue that broke"),
    Topic(AUDIO_TOPIC, DIALOGUE, AudioPayload, (RECORDER,), "a prompt's or an answer's audio (WAV)"),
    Topic(TEAM_ASK_TOPIC, DIALOGUE, TeamAskPayload, (ROBOT,), "a team: a robot asks its teammate for help"),
    Topic(QUEUED_TOPIC, DIALOGUE, QueuedPayload, (RECORDER,), "a fault waits while another is being talked through"),
    # a team: the world's process, and each robot's controller (its commands and reports pass it, world/<name>/...)
    Topic(ready_topic(WORLD), WORLD, ReadyPayload, (TREE, TEAM_ROBOT), "a team's world caught up (what each robot perceives)"),
    Topic("robot/*/relayed", TEAM_ROBOT, RelayedPayload, (TREE,), "a robot's controller passed a command on to its body"),
    # the bus itself, local to each node
    Topic(LOST_TOPIC, BUS, PeerPayload, (TREE,), "a peer's process went"),
    Topic(JOINED_TOPIC, BUS, PeerPayload, (TREE,), "a peer's process came"),
    Topic(REFUSED_TOPIC, BUS, RefusedPayload, (RECORDER,), "a message refused (wrong key, role or run)"),
)

#: the tree may also resolve: a fault whose dialogue is gone takes its fallback after a while
ALSO_PUBLISHES = {TREE: (resolution_topic(ANY),)}


def role_policy() -> dict[str, tuple[str, ...]]:
    """Which role may publish on which topics: handed to every bus of a run."""
    policy: dict[str, tuple[str, ...]] = {role: () for role in ROLES}
    for topic in TOPICS:
        if topic.role in policy:
            policy[topic.role] += (topic.key,)
    for role, keys in ALSO_PUBLISHES.items():
        policy[role] += keys
    return policy


MAY_PUBLISH = role_policy()


def team_policy(robots) -> RolePolicy:
    """A team run's roles: the world publishes what the one robot would and its bodies' reports; each
    robot's controller its own topics (robot/<name>/...) and its body's commands (world/<name>/...)."""
    policy = dict(MAY_PUBLISH)
    policy[TREE] += tuple(sense_topic(robot_role(name)) for name in robots)
    policy[WORLD] = MAY_PUBLISH[ROBOT] + (ready_topic(WORLD), f"{WORLD}/*/step", f"{WORLD}/*/potentials")
    for name in robots:
        policy[robot_peer(name)] = (f"{robot_role(name)}/*", f"{WORLD}/{name}/*")
    return policy


def declared(topic: str) -> Topic | None:
    """The catalogue's entry for a concrete topic, or None."""
    return next((t for t in TOPICS if t.matches(topic)), None)


def payload_problems(topic: str, payload: dict) -> list[str]:
    """What is wrong with ``payload`` on ``topic``: an undeclared topic, a missing field, a field outside its type."""
    entry = declared(topic)
    if entry is None:
        return [f"{topic}: not declared in hrc/topics.py"]
    names = {f.name for f in fields(entry.payload)} | set(getattr(entry.payload, "EXTRA", ()))
    required = {f.name for f in fields(entry.payload) if f.default is MISSING and f.default_factory is MISSING}
    problems = [f"{topic}: no {name!r} ({entry.payload.__name__})" for name in sorted(required - set(payload))]
    problems += [f"{topic}: {name!r} is not a field of {entry.payload.__name__}" for name in sorted(set(payload) - names)]
    return problems
