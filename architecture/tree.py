"""A task tree in motion: the spreading cycle and the fault interface.

One cycle is one call of :meth:`TaskTree.tick`; nothing waits on wall time.
The fault interface (the paper's contribution) lives here:

- whatever watches a running leaf's behaviour (its fault monitor) publishes
  an issue on ``<node>/issue``; a behaviour whose step reports FAILURE
  raises the ``failure`` issue here;
- the tree puts the issue on ``dialogue``; if it pauses, the leaf holds:
  it stays active and keeps its arm, and the whole tree stops changing;
- the resolution comes back on ``<node>/resolution`` and is applied.
"""

from __future__ import annotations

from .behavior import Status
from transport.bus import Bus, Message
from transport.clock import SimClock
from .messages import (
    COLLAB_FINISH,
    DIALOGUE_TOPIC,
    FAILURE_ISSUE,
    HUMAN_FINISH,
    ROBOT_FINISH,
    ROBOT_RETRY,
    GIVE_UP,
    Issue,
    issue_topic,
    resolution_topic,
    state_topic,
)
from .nodes import ACTIVATION_THRESHOLD, Leaf, Node, NodeState
from .resources import ResourceLocks


class TaskTree:
    def __init__(self, root: Node, bus: Bus, clock: SimClock | None = None, cycle_s: float = 0.05,
                 max_attempts: int = 4) -> None:
        self.root = root
        self.max_attempts = max_attempts
        self.bus = bus
        self.clock = clock or getattr(bus, "clock", None) or SimClock()
        self.cycle_s = cycle_s
        self.locks = ResourceLocks()
        self.cycles = 0
        self.leaves = {leaf.name: leaf for leaf in root.leaves()}
        self.done_order: list[str] = []
        self.running: list[Leaf] = []
        for leaf in self.leaves.values():
            bus.subscribe(issue_topic(leaf.name), self._on_issue)
            bus.subscribe(resolution_topic(leaf.name), self._on_resolution)

    # -- the cycle -------------------------------------------------------

    @property
    def done(self) -> bool:
        return self.root.done

    @property
    def paused(self) -> bool:
        return any(leaf.paused for leaf in self.running)

    @property
    def stuck(self) -> bool:
        """Not done, nothing running, and nothing left that may run: every
        way on needs a leaf that ran out of attempts."""
        return not self.root.done and not self.running and self.root.nominee() is None

    def tick(self) -> None:
        """One spreading cycle; while a fault is discussed nothing changes."""
        self.bus.spin()
        if not self.paused and not self.root.done:
            self.root.cycle(1.0)
            self._activate_nominee()
            self._step_running_leaves()
            self.bus.spin()
        self.cycles += 1
        self.clock.advance(self.cycle_s)

    def run(self, max_cycles: int = 100_000) -> bool:
        """Tick until the task is done or ``max_cycles`` more cycles have passed."""
        limit = self.cycles + max_cycles
        while not self.root.done and not self.stuck and self.cycles < limit:
            self.tick()
        return self.root.done

    def _activate_nominee(self) -> None:
        leaf = self.root.nominee()
        if leaf is None or leaf.active or leaf.activation_level <= ACTIVATION_THRESHOLD:
            return
        self._activate(leaf)

    def _activate(self, leaf: Leaf) -> bool:
        """Start ``leaf`` if its resource is free; says whether it started."""
        if not self.locks.acquire(leaf.behavior.resource, leaf.name):
            return False
        leaf.state_at_activation = leaf.state()
        leaf.attempts += 1
        leaf.active = True
        self.running.append(leaf)
        self._publish_state(leaf, "started")
        leaf.behavior.start()
        return True

    def _step_running_leaves(self) -> None:
        for leaf in [leaf for leaf in self.running if not leaf.paused]:
            self._step(leaf)

    def _step(self, leaf: Leaf) -> None:
        status = leaf.behavior.step()
        if status is Status.SUCCESS:
            self._finish(leaf, "done")
        elif status is Status.FAILURE:
            self._raise(leaf, Issue(FAILURE_ISSUE, leaf.object_name, leaf.behavior.step_index,
                                    node=leaf.name, detail=str(leaf.behavior.failure)))

    # -- the fault interface ----------------------------------------------

    def _on_issue(self, message: Message) -> None:
        leaf = self.leaves[message.topic.rsplit("/", 1)[0]]
        if leaf.active:
            self._raise(leaf, Issue.from_payload(message.payload))

    def _raise(self, leaf: Leaf, issue: Issue) -> None:
        """An issue of the running leaf: hold if it pauses, and ask the dialogue."""
        leaf.open_issues[issue.issue] = issue
        if issue.pauses:
            leaf.paused = True
            self._publish_state(leaf, "paused", issue=issue.issue)
        self.bus.publish(DIALOGUE_TOPIC, {**issue.to_payload(), "node": leaf.name})

    def _on_resolution(self, message: Message) -> None:
        leaf, payload = self.leaves[message.topic.rsplit("/", 1)[0]], message.payload
        resolution = payload.get("resolution")
        issue = self._answered_issue(leaf, payload.get("issue"))
        if issue is None:
            return  # stale: answers an issue of an earlier attempt, or none at all
        if not issue.pauses and leaf.paused:
            return  # a minor issue's answer while another fault holds the leaf: that fault decides
        if issue.issue == FAILURE_ISSUE and resolution in (ROBOT_FINISH, COLLAB_FINISH):
            resolution = ROBOT_RETRY  # a failed motion cannot resume: the robot starts the leaf afresh
        leaf.paused = False
        if resolution == HUMAN_FINISH:
            leaf.behavior.stop()
            self._finish(leaf, "done", by="human")
        elif resolution in (ROBOT_FINISH, COLLAB_FINISH):
            leaf.behavior.resolve(resolution)
            self._publish_state(leaf, "resumed", resolution=resolution)
        elif resolution in (ROBOT_RETRY, GIVE_UP):
            leaf.behavior.reset()
            self._deactivate(leaf, give_up=resolution == GIVE_UP)
        else:
            raise ValueError(f"{topic}: unknown resolution {resolution!r}")

    @staticmethod
    def _answered_issue(leaf: Leaf, name: str | None) -> Issue | None:
        """The open issue a resolution answers (by name; without one, the pausing one)."""
        if not leaf.active or not leaf.open_issues:
            return None
        if name is None:
            pausing = [n for n, issue in leaf.open_issues.items() if issue.pauses]
            name = pausing[0] if pausing else next(iter(leaf.open_issues))
        return leaf.open_issues.pop(name, None)

    def _finish(self, leaf: Leaf, event: str, **extra) -> None:
        leaf.open_issues.clear()
        leaf.active = False
        leaf.done = True
        leaf.activation_level = 0.0
        leaf.refresh_done()
        self.running.remove(leaf)
        self.locks.release(leaf.behavior.resource, leaf.name)
        self.done_order.append(leaf.name)
        self._publish_state(leaf, event, **extra)

    def _deactivate(self, leaf: Leaf, give_up: bool = False) -> None:
        """robot_retry: back exactly to the state before activation; give_up: and never again."""
        saved: NodeState = leaf.state_at_activation
        leaf.open_issues.clear()
        leaf.activation_level = saved.activation_level
        leaf.activation_potential = saved.activation_potential
        leaf.active = saved.active
        leaf.done = saved.done
        self.running.remove(leaf)
        self.locks.release(leaf.behavior.resource, leaf.name)
        self._publish_state(leaf, "reset", attempts=leaf.attempts)
        if give_up or leaf.attempts >= self.max_attempts:
            leaf.given_up = True  # bounded retries: the rest of the tree may still find another way
            self._publish_state(leaf, "given_up", attempts=leaf.attempts)

    def _publish_state(self, leaf: Leaf, event: str, **extra) -> None:
        self.bus.publish(
            state_topic(leaf.name),
            {"node": leaf.name, "object": leaf.object_name, "event": event, "cycle": self.cycles, **extra},
        )
