"""A dry run of a tree with fake behaviours and a fake dialogue.

``FakeBehavior`` and ``FakeDialogue`` stand in for the PR2 world and the
spoken dialogue at a boundary the dry run is not about: they let the
tree's spreading and fault interface be exercised in milliseconds.  A
fake behaviour is its own fault monitor: :func:`watch_fakes` gives each one
the ``<node>/issue`` publisher a real monitor would have.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .behavior import Behavior, ReportIssue, Status
from transport.bus import InProcessBus, Message
from .checker import check_run, events_from_messages
from kit.errors import InputError
from kit.schema import Bounds
from .loader import TreeSpec, build_tree
from .messages import COLLAB_FINISH, DIALOGUE_TOPIC, RESOLUTIONS, ROBOT_RETRY, Issue, IssuePublisher, resolution_topic
from .tree import TaskTree

#: the PickAndPlace step at which each fault type shows itself (0 = before step 1)
FAULT_STEPS = {"unreachable": 0, "missed": 3, "dropped": 4, "positioning": 5}
MINOR_ISSUES = {"positioning"}
PICK_AND_PLACE_STEPS = 8
#: a leaf's potential in a dry run: a finite utility, as the tree reads it
POTENTIAL = Bounds(0.0, 1e6)


@dataclass(frozen=True)
class FaultPlan:
    leaf: str
    issue: str
    resolution: str


class FakeBehavior(Behavior):
    """Completes in ``steps`` cycles; may raise its fault on its first ``fault_times`` activations.

    ``drift`` adds that much to the potential at every call, as a world in
    which parts move would: a tree that keeps spreading while it should be
    frozen then shows it in the potentials.
    """

    def __init__(self, object_name: str, potential: float = 1.0, fault: str | None = None,
                 steps: int = PICK_AND_PLACE_STEPS, fault_step: int | None = None, fault_times: int = 1,
                 drift: float = 0.0) -> None:
        super().__init__(object_name)
        self._potential = potential
        self.drift = drift
        self.fault = fault
        self.fault_step = fault_step if fault_step is not None else FAULT_STEPS.get(fault, 1)
        self.fault_times = fault_times
        self.steps = steps
        self.step_index = 0
        self.waiting = False
        self.faults_fired = 0
        self.fault_fired = False   # in this activation
        self._report: ReportIssue = lambda issue: None

    def watched_by(self, report: ReportIssue) -> None:
        self._report = report

    def potential(self) -> float:
        self._potential += self.drift
        return self._potential

    def start(self) -> None:
        self.step_index = 0
        self.waiting = False
        if self.faults_fired < self.fault_times:
            self.fault_fired = False

    def step(self) -> Status:
        if self.waiting:
            return Status.RUNNING
        if self.fault and not self.fault_fired and self.step_index >= self.fault_step:
            self.fault_fired = True
            self.faults_fired += 1
            pauses = self.fault not in MINOR_ISSUES
            self.waiting = pauses
            self._report(Issue(self.fault, self.object_name, self.step_index, pauses))
            if pauses:
                return Status.RUNNING
        self.step_index += 1
        return Status.SUCCESS if self.step_index >= self.steps else Status.RUNNING

    def resolve(self, resolution: str) -> None:
        self.waiting = False

    def reset(self) -> None:
        self.step_index = 0
        self.waiting = False

    def stop(self) -> None:
        self.waiting = False


def watch_fakes(root, bus) -> None:
    """Let every fake behaviour below ``root`` publish its faults on its leaf's issue topic."""
    for leaf in root.leaves():
        if isinstance(leaf.behavior, FakeBehavior):
            leaf.behavior.watched_by(IssuePublisher(bus, leaf.name))


class FakeDialogue:
    """Answers every issue on ``dialogue`` with the resolution planned for it."""

    def __init__(self, bus, plans: dict[str, str]) -> None:
        self.bus = bus
        self.plans = plans
        self.answered: list[tuple[str, str, str]] = []
        bus.subscribe(DIALOGUE_TOPIC, self._on_issue)

    def _on_issue(self, message: Message) -> None:
        issue = Issue.from_payload(message.payload)
        default = COLLAB_FINISH if issue.issue in MINOR_ISSUES else ROBOT_RETRY
        resolution = self.plans.get(issue.node, default)
        self.answered.append((issue.node, issue.issue, resolution))
        self.bus.publish(resolution_topic(issue.node), {"node": issue.node, "resolution": resolution, "issue": issue.issue})


@dataclass
class DryRunResult:
    order: list[str]
    done: bool
    violations: list[str]
    cycles: int
    faults: list[tuple[str, str, str]] = field(default_factory=list)

    def to_json(self) -> dict:
        return {
            "order": self.order,
            "done": self.done,
            "violations": len(self.violations),
            "violation_details": self.violations,
            "cycles": self.cycles,
            "faults": [{"leaf": l, "issue": i, "resolution": r} for l, i, r in self.faults],
        }


def parse_potentials(text: str | None, leaves: set[str]) -> dict[str, float]:
    potentials: dict[str, float] = {}
    for item in filter(None, (text or "").split(",")):
        name, sep, value = item.partition("=")
        if not sep or name not in leaves:
            raise InputError(f"--potentials: {item!r} is not LEAF=VALUE with a leaf of the tree ({', '.join(sorted(leaves))})")
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"--potentials: {value!r} for {name} is not a number") from None
        problem = POTENTIAL.problem(number)
        if problem:  # nan, inf or below 0 would be taken as 0 by the tree, silently
            raise InputError(f"--potentials: {name}: {problem}")
        potentials[name] = number
    return potentials


def parse_faults(text: str | None, leaves: set[str]) -> list[FaultPlan]:
    plans: list[FaultPlan] = []
    for item in filter(None, (text or "").split(",")):
        parts = item.split(":")
        if len(parts) != 3 or parts[0] not in leaves:
            raise InputError(f"--faults: {item!r} is not LEAF:ISSUE:RESOLUTION with a leaf of the tree ({', '.join(sorted(leaves))})")
        leaf, issue, resolution = parts
        if any(plan.leaf == leaf for plan in plans):
            raise InputError(f"--faults: {leaf} is given twice; each leaf's fault fires once")
        if issue not in FAULT_STEPS:
            raise InputError(f"--faults: unknown issue {issue!r} in {item!r}; use one of {', '.join(FAULT_STEPS)}")
        if resolution not in RESOLUTIONS:
            raise InputError(f"--faults: unknown resolution {resolution!r} in {item!r}; use one of {', '.join(RESOLUTIONS)}")
        plans.append(FaultPlan(leaf, issue, resolution))
    return plans


def dry_run(spec: TreeSpec, potentials: dict[str, float] | None = None, faults: list[FaultPlan] | None = None, max_cycles: int = 100_000) -> DryRunResult:
    potentials = potentials or {}
    by_leaf = {plan.leaf: plan for plan in faults or []}
    # build_tree asks for behaviours leaf by leaf in this same order; going
    # by leaf, not object, keeps two leaves on one object apart
    leaves_in_order = iter(spec.root.leaves())

    def fake(object_name: str) -> FakeBehavior:
        name = next(leaves_in_order).name
        plan = by_leaf.get(name)
        return FakeBehavior(object_name, potentials.get(name, 1.0), plan.issue if plan else None)

    factories = {leaf.behavior: fake for leaf in spec.root.leaves()}
    bus = InProcessBus()
    tree = TaskTree(build_tree(spec, factories), bus)
    watch_fakes(tree.root, bus)
    dialogue = FakeDialogue(bus, {plan.leaf: plan.resolution for plan in faults or []})
    done = tree.run(max_cycles)
    violations = check_run(spec.root, events_from_messages(bus.messages), claimed_done=done)
    return DryRunResult(tree.done_order, done, violations, tree.cycles, dialogue.answered)
