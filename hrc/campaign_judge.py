"""What one campaign run came to: its outcome, judged from its summary and final world, never from its intent.

A run that finished is completed, gave up (with the reason the robot
declared), not done by the simulated-time bound, or had a dialogue that
broke; besides, it may have broken constraints, lost parts (fallen off the
table without the human taking them) or placed one twice.  A run whose
faults were not the ones drawn is *not as drawn*: a drawn fault whose
human rule fired but that the robot never reported (or reported as
another type), or a fault the robot reported that nobody drew.  Those
runs test nothing they were meant to, so they are findings too.

The faults are counted the way the robot reported them (``reported``),
beside the way they were drawn (``drawn``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, fields

from .campaign_draw import ALWAYS_UNREACHABLE, Draw

#: a part whose centre ends below this height (m) has fallen off the table
FLOOR_Z = 0.3
#: the outcomes of a run; the first two are the goal, every other one is a finding
COMPLETED, GAVE_UP = "completed", "gave_up"
NOT_AS_DRAWN, NOT_DONE, DIALOGUE_FAILED = "not_as_drawn", "not_done", "dialogue_failed"
HANG, CRASH, WORKER_LOST = "hang", "crash", "worker_lost"
OUTCOMES = (COMPLETED, GAVE_UP, NOT_AS_DRAWN, NOT_DONE, DIALOGUE_FAILED, HANG, CRASH, WORKER_LOST)
#: faults whose human rule fires once per time the robot must report them
ONE_REPORT_PER_RULE = ("missed", "dropped")


@dataclass
class RunRecord:
    index: int
    scenario: str
    faults: list[str]
    drawn: dict
    outcome: str = CRASH
    reason: str = ""
    constraint_violations: int = 0
    violation_details: list[str] = field(default_factory=list)
    lost_parts: list[str] = field(default_factory=list)
    placed_twice: list[str] = field(default_factory=list)
    #: a team: grants of a leaf another robot held (0 in a correct run)
    double_claims: int = 0
    #: fault type -> how many times it was drawn / the robot reported it in this run
    drawn_counts: dict[str, int] = field(default_factory=dict)
    reported: dict[str, int] = field(default_factory=dict)
    #: one line per drawn fault that did not happen as drawn, and per reported fault nobody drew
    not_as_drawn: list[str] = field(default_factory=list)
    #: fault type -> the reports the drawn faults called for, given how far the robot got (a repeated fault
    #: twice if its rule fired twice; nothing for a part the robot never reached)
    owed: dict[str, int] = field(default_factory=dict)
    #: drawn fault type -> how many of the owed reports did not come
    not_fired: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0
    sim_s: float = 0.0
    report: str = ""
    attempts: int = 1

    @property
    def failing(self) -> bool:
        return (self.outcome not in (COMPLETED, GAVE_UP) or self.constraint_violations > 0
                or bool(self.lost_parts) or bool(self.placed_twice) or self.double_claims > 0)

    def to_json(self) -> dict:
        return {**self.__dict__, "failing": self.failing}

    @classmethod
    def from_json(cls, data: dict) -> "RunRecord":
        """A record from campaign.json; fields it does not know (a newer campaign's) are left out."""
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


def new_record(index: int, scenario: str, draw: Draw) -> RunRecord:
    return RunRecord(index, scenario, draw.fault_types or ["none"], draw.faults,
                     drawn_counts=dict(Counter(i["kind"] for i in draw.injections)))


def judge(record: RunRecord, summary: dict, draw: Draw) -> None:
    """What a finished run came to, from its summary and final world."""
    record.sim_s = summary.get("sim_s", 0.0)
    record.constraint_violations = summary["constraint_violations"]
    record.violation_details = summary["violation_details"]
    positions = summary.get("part_positions", {})
    record.lost_parts = sorted(p for p, xyz in positions.items() if xyz[2] < FLOOR_Z and p not in draw.taken_away)
    order = summary["order"]
    record.placed_twice = sorted({leaf for leaf in order if order.count(leaf) > 1})
    record.double_claims = int(summary.get("double_claims") or 0)
    record.reported = dict(Counter(f["issue"] for f in summary["faults"]))
    truth = FaultTruth(draw, summary)
    record.not_as_drawn, record.owed, record.not_fired = truth.problems, dict(truth.owed), dict(truth.not_fired)
    outcome = summary["outcome"]
    if record.not_as_drawn:
        record.outcome, record.reason = NOT_AS_DRAWN, "; ".join(record.not_as_drawn)
    elif summary.get("failures"):
        record.outcome, record.reason = DIALOGUE_FAILED, "; ".join(summary["failures"])
    elif summary["completed"]:
        record.outcome = COMPLETED
    elif outcome.startswith("stopped: gave up"):
        record.outcome, record.reason = GAVE_UP, outcome.removeprefix("stopped: ")
    else:
        record.outcome, record.reason = NOT_DONE, outcome.removeprefix("stopped: ")


class FaultTruth:
    """The drawn faults against the reported ones, part by part.

    - missed / dropped: the robot reports one for each time its human rule
      fired (a rule that never fired, because the robot never got that far,
      expects nothing);
    - unreachable: reported at least once if its rule fired (or, for the
      part the scene puts beyond reach, if the part was there) and the robot
      then tried the part;
    - positioning: reported at least once if the robot itself put the part
      at its place (it passed step 5 holding it);
    - a reported fault of a type not drawn for that part is wrong, except any
      fault about a part the human took away: the robot does not know it is
      gone, so it may close on the air where it last saw it (``missed``) or
      not find it (``failure``).
    """

    def __init__(self, draw: Draw, summary: dict) -> None:
        self.draw = draw
        self.faults = summary["faults"]
        fired = Counter(a["rule"] for a in summary.get("human_actions", []))
        self.fired = fired
        self.taken = {p for p, rule in draw.taken_away_rules.items() if fired[rule]}
        self.done = set(summary["order"])
        self.given_up = set(summary.get("given_up", []))
        self.problems: list[str] = []
        self.not_fired: Counter = Counter()
        self.owed: Counter = Counter()
        self._explained: set[str] = set()     # parts whose other reports a problem already names
        for injection in draw.injections:
            self._drawn(injection)
        self._undrawn()

    def _reports(self, part: str, kind: str | None = None) -> list[dict]:
        return [f for f in self.faults if f["object"] == part and (kind is None or f["issue"] == kind)]

    def _tried(self, part: str) -> bool:
        return part in self.done or part in self.given_up or bool(self._reports(part))

    def _instead(self, part: str, kind: str) -> str:
        other = [f"{f['issue']} at step {f['step']}" for f in self._reports(part) if f["issue"] != kind]
        return f"; reported instead: {', '.join(other)}" if other else ""

    def _drawn(self, injection: dict) -> None:
        part, kind, rule = injection["part"], injection["kind"], injection["rule"]
        if part in self.taken:
            return
        reported = len(self._reports(part, kind))
        if kind in ONE_REPORT_PER_RULE:
            expected, exact = self.fired[rule], True
        elif kind == "unreachable":
            there = self.fired[rule] if rule is not None else part == ALWAYS_UNREACHABLE
            expected, exact = int(bool(there) and self._tried(part)), False
        else:
            last = self._reports(part)[-1:] if part in self.done else []
            robot_placed = part in self.done and not (last and last[0]["resolution"] == "human_finish")
            expected, exact = int(robot_placed), False
        self.owed[kind] += expected
        if reported < expected:
            self.not_fired[kind] += expected - reported
            how = "never reported" if not reported else f"reported {reported} of {expected} times"
            self.problems.append(f"{part}: {kind} drawn{self._rule(rule)}, {how}{self._instead(part, kind)}")
            self._explained.add(part)
        elif exact and reported > expected:
            self.problems.append(f"{part}: {kind} reported {reported} times, drawn {expected}")

    def _rule(self, rule: int | None) -> str:
        return f" (human rule {rule + 1} fired {self.fired[rule]}x)" if rule is not None else ""

    def _undrawn(self) -> None:
        for fault in self.faults:
            part, kind = fault["object"], fault["issue"]
            if kind in self.draw.faults.get(part, []) or part in self.taken or part in self._explained:
                continue
            self.problems.append(f"{part}: {kind} at step {fault['step']} reported, not drawn")
