"""The two ends of a leaf whose behaviour runs where the robot is.

The tree drives every leaf through the :class:`~architecture.behavior.Behavior`
interface.  :class:`RemoteBehavior` implements it with messages only:

- ``<node>/command``: start, step, resolve, reset, stop (from the tree);
- ``<node>/step``: the step report answering each step (status, step index,
  why it failed);
- every hosted leaf's potential, once per cycle: brought along with the
  robot's ready answer when the tree announced with the new time that it
  will need them (:meth:`RobotLink.announce`), else asked for with
  ``robot/sense`` -> ``robot/potentials`` when the tree first needs one.

:class:`BehaviorHost` is the robot's end: it runs the real behaviours on
those commands.  Faults never pass through here: the robot's fault
monitors publish ``<node>/issue`` themselves.  Whether the two ends share a
process or talk over a network is the bus's business, never theirs.
"""

from __future__ import annotations

from transport.bus import Message

from .behavior import Behavior, Status

SENSE_TOPIC = "robot/sense"  # the one robot's; a team robot's are sense_topic(role)
POTENTIALS_TOPIC = "robot/potentials"
COMMANDS = ("start", "step", "resolve", "reset", "stop")
#: how long the tree waits for the robot's answer before it calls the robot lost (wall seconds)
ANSWER_TIMEOUT_S = 20.0


ROBOT_ROLE = "robot"


def robot_prefix(robot: str) -> str:
    """Where a robot's leaf topics live: at the top for the one robot, under ``robot/<name>/`` in a team."""
    return "" if robot == ROBOT_ROLE else f"{robot}/"


def command_topic(node: str, robot: str = ROBOT_ROLE) -> str:
    return f"{robot_prefix(robot)}{node}/command"


def step_topic(node: str, robot: str = ROBOT_ROLE) -> str:
    return f"{robot_prefix(robot)}{node}/step"


def sense_topic(robot: str = ROBOT_ROLE) -> str:
    return f"{robot}/sense"


def potentials_topic(robot: str = ROBOT_ROLE) -> str:
    return f"{robot}/potentials"


class RobotLink:
    """The tree's end of the robot: sends commands, waits for the answers that must come back."""

    def __init__(self, bus, clock, nodes: list[str], timeout_s: float = ANSWER_TIMEOUT_S, robot: str = ROBOT_ROLE,
                 peer: str | None = None) -> None:
        self.bus = bus
        self.robot = robot
        #: the process that answers (a team robot's topics are under robot/<name>/, its process is robot_<name>)
        self.peer = peer or robot
        self.clock = clock
        self.nodes = list(nodes)
        self.timeout_s = timeout_s
        self.sent = 0
        self.last_command = 0  # the seq of the last command sent (a relay in between can say it passed it on)
        self.reports: dict[str, dict] = {}
        self.potentials: dict[str, float] = {}
        self.potentials_t: float | None = None
        self._asked = -1
        bus.subscribe(potentials_topic(robot), self._on_potentials)
        bus.subscribe(f"{robot}/ready", self._on_ready)
        for node in self.nodes:
            bus.subscribe(step_topic(node, robot), self._on_step)

    def command(self, node: str, command: str, **extra) -> int:
        self.sent += 1
        self.last_command = self.sent
        self.bus.publish(command_topic(node, self.robot), {"node": node, "command": command, "seq": self.sent, **extra})
        return self.sent

    def step(self, node: str) -> dict:
        seq = self.command(node, "step")
        self.bus.spin_until(lambda: self.reports.get(node, {}).get("seq") == seq, self.timeout_s,
                            waiting_for=f"the robot's report of {node}'s step", peer=self.peer)
        return self.reports[node]

    def potential(self, node: str) -> float:
        now = self.clock.now
        if self.potentials_t != now:
            self.sent += 1
            asked = self.sent
            self.bus.publish(sense_topic(self.robot), {"seq": asked, "nodes": self.nodes})
            self.bus.spin_until(lambda: self._asked == asked, self.timeout_s, waiting_for="the robot's potentials", peer=self.peer)
            self.potentials_t = now
        return self.potentials.get(node, 0.0)

    def announce(self, will_cycle: bool) -> dict:
        """What to add to the next ``clock`` message: ask for the potentials if the tree will cycle."""
        return {"sense": self.nodes} if will_cycle else {}

    def _on_ready(self, message: Message) -> None:
        payload = message.payload
        if "potentials" in payload:
            self.potentials = {node: float(value) for node, value in payload["potentials"].items()}
            self.potentials_t = payload["t"]

    def _on_step(self, message: Message) -> None:
        self.reports[message.payload["node"]] = message.payload

    def _on_potentials(self, message: Message) -> None:
        payload = message.payload
        self._asked = payload["seq"]
        self.potentials = {node: float(value) for node, value in payload["potentials"].items()}


class RemoteBehavior(Behavior):
    """Stands in the tree for a behaviour that runs where the robot is."""

    def __init__(self, link: RobotLink, node: str, object_name: str, resource: str = "right_arm") -> None:
        super().__init__(object_name)
        self.link = link
        self.node = node
        self.resource = resource

    def potential(self) -> float:
        return self.link.potential(self.node)

    def start(self) -> None:
        self.step_index = 0
        self.failure = ""
        self.link.command(self.node, "start")

    def step(self) -> Status:
        report = self.link.step(self.node)
        self.step_index = int(report["step_index"])
        self.failure = str(report.get("failure", ""))
        return Status(report["status"])

    def resolve(self, resolution: str) -> None:
        self.link.command(self.node, "resolve", resolution=resolution)

    def reset(self) -> None:
        self.link.command(self.node, "reset")

    def stop(self) -> None:
        self.link.command(self.node, "stop")


class BehaviorHost:
    """The robot's end: the real behaviour of each hosted leaf, run on the tree's commands."""

    def __init__(self, bus, behaviors: dict[str, Behavior], robot: str = ROBOT_ROLE, bid=None) -> None:
        self.bus = bus
        self.robot = robot
        self.behaviors = behaviors
        #: what the robot says a leaf is worth to it (a team robot's bid); its behaviour's potential by default
        self.bid = bid or (lambda node, behavior: behavior.potential())
        #: leaves started and not yet finished, reset or stopped, in the order they started
        self.running: dict[str, Behavior] = {}
        bus.subscribe(sense_topic(robot), self._on_sense)
        for node in behaviors:
            bus.subscribe(command_topic(node, robot), self._on_command)

    def _on_command(self, message: Message) -> None:
        topic, payload = message.topic, message.payload
        node, command = payload["node"], payload["command"]
        behavior = self.behaviors[node]
        if command == "start":
            behavior.start()
            self.running[node] = behavior
        elif command == "step":
            status = behavior.step()
            if status is Status.SUCCESS:
                self.running.pop(node, None)
            self.bus.publish(step_topic(node, self.robot), {"node": node, "seq": payload["seq"], "status": status.value,
                                                "step_index": behavior.step_index, "failure": behavior.failure})
        elif command == "resolve":
            behavior.resolve(payload["resolution"])
        elif command in ("reset", "stop"):
            getattr(behavior, command)()
            self.running.pop(node, None)
        else:
            raise ValueError(f"{topic}: unknown command {command!r}; expected one of {', '.join(COMMANDS)}")

    def potentials(self, nodes) -> dict[str, float]:
        return {node: self.bid(node, self.behaviors[node]) for node in nodes if node in self.behaviors}

    def on_clock(self, clock_message: dict) -> dict | None:
        """With the robot's ready answer: the potentials, if the tree announced it wants them."""
        return {"potentials": self.potentials(clock_message["sense"])} if "sense" in clock_message else None

    def _on_sense(self, message: Message) -> None:
        payload = message.payload
        self.bus.publish(potentials_topic(self.robot), {"seq": payload["seq"], "potentials": self.potentials(payload["nodes"])})
