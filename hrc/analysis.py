"""What a run came to, worked out from its recorded messages alone.

Every part of a run reports on the bus (the tree its leaves' states and
the run's end, the robot its placed parts and snapshots, the dialogue its
turns, warnings and resolutions), so the summary, the transcript and the
timeline are the same whichever transport carried the run and wherever
its parts ran.
"""

from __future__ import annotations

import json
from pathlib import Path

from transport.bus import REFUSED_TOPIC, Message
from architecture.checker import check_run, events_from_messages
from architecture.loader import NodeSpec
from architecture.messages import DIALOGUE_TOPIC, HUMAN_ACTION_TOPIC
from dialogue.manager import FAILURE_TOPIC, TURN_TOPIC, WARNING_TOPIC

from .topics import END_TOPIC, ROBOT_FINAL_TOPIC, RUN_WARNING_TOPIC


def read_events(path: str | Path) -> list[Message]:
    """The messages of a finished run, from its events.jsonl."""
    return [Message.from_json(entry) for entry in map(json.loads, Path(path).read_text().splitlines())]


def last(messages, topic: str):
    return next((m for m in reversed(messages) if m.topic == topic), None)


def summarise(messages, scenario_name: str, root: NodeSpec, wall_s: float) -> dict:
    """The run's summary: faults and resolutions, placed parts, order, the checks."""
    end = last(messages, END_TOPIC)
    final = last(messages, ROBOT_FINAL_TOPIC)
    end_payload = end.payload if end else {"completed": False, "outcome": "stopped: the run did not end"}
    completed = bool(end_payload["completed"])
    placed = list(final.payload["placed"]) if final else []
    states = [m.payload for m in messages if m.topic.endswith("/state")]
    order = [p["node"] for p in states if p["event"] == "done"]
    violations = check_run(root, events_from_messages(messages), claimed_done=completed)
    if final:
        violations += world_violations(root, order, placed)
    turns = [m.payload for m in messages if m.topic == TURN_TOPIC]
    failures = [m.payload["failure"] for m in messages if m.topic == FAILURE_TOPIC]
    outcome = f"failed: {len(failures)} dialogue(s) broke; first {failures[0]}" if failures else end_payload["outcome"]
    return {
        "scenario": scenario_name,
        "outcome": outcome,
        "faults": faults_from(messages),
        "placed": placed,
        "part_positions": dict(final.payload.get("part_positions", {})) if final else {},
        "order": order,
        "given_up": [p["node"] for p in states if p["event"] == "given_up"],
        "completed": completed,
        "constraint_violations": len(violations),
        "violation_details": violations,
        "wall_s": round(wall_s, 2),
        "sim_s": round(end.sim_t if end else (messages[-1].sim_t if messages else 0.0), 2),
        "not_understood": sum(t.get("heard") == "not_understood" for t in turns),
        "snapshots": list(final.payload.get("snapshots", [])) if final else [],
        "warnings": [m.payload["warning"] for m in messages if m.topic in (WARNING_TOPIC, RUN_WARNING_TOPIC)],
        "failures": failures,
        "human_actions": [m.payload for m in messages if m.topic == HUMAN_ACTION_TOPIC],
        "refused": [m.payload for m in messages if m.topic == REFUSED_TOPIC],
        "human_turns": sum(t.get("heard") is not None and not t.get("to") for t in turns),
        **team_summary(messages, states, turns, final),
        "report": "",
    }


def team_summary(messages, states: list[dict], turns: list[dict], final) -> dict:
    """Which robot did what, the claims and the exchanges between robots (nothing for one robot)."""
    robots = sorted({p["robot"] for p in states if p.get("robot")})
    if not robots:
        return {}
    held: dict[str, str] = {}
    double = 0
    for m in messages:
        if m.topic == "claims/granted":
            double += m.payload["node"] in held
            held[m.payload["node"]] = m.payload["robot"]
        elif m.topic == "claims/released" and held.get(m.payload["node"]) == m.payload["robot"]:
            del held[m.payload["node"]]
    return {
        "robots": {robot: {"started": [p["node"] for p in states if p.get("robot") == robot and p["event"] == "started"],
                           "done": [p["node"] for p in states if p.get("robot") == robot and p["event"] == "done"]}
                   for robot in robots},
        "claims": {event: sum(m.topic == f"claims/{event}" for m in messages) for event in ("granted", "refused", "released")},
        "double_claims": double,
        "robot_turns": sum(bool(t.get("to")) for t in turns),
        "robots_closest_m": final.payload.get("robots_closest_m") if final else None,
        "robot_contacts": final.payload.get("robot_contacts") if final else None,
    }


def faults_from(messages, end_t: float | None = None) -> list[dict]:
    """Each fault as the bus saw it: the issue on ``dialogue`` and the
    resolution that answered it (matched by node and issue).  With
    ``end_t``, faults still unanswered then are listed as ``unanswered``."""
    faults, pending = [], {}
    for m in messages:
        node = m.payload.get("node")
        if m.topic == DIALOGUE_TOPIC:
            pending.setdefault((node, m.payload["issue"]), m)  # asked again (a new dialogue process): still one fault
        elif m.topic.endswith("/resolution"):
            key = _answered(pending, node, m.payload.get("issue"))
            if key is None:
                continue
            faults.append(_fault(pending.pop(key), m.payload["resolution"], m.sim_t, m.payload.get("turns")))
    if end_t is not None:
        faults += [_fault(issue, "unanswered", end_t, None) for issue in pending.values()]
    return faults


def _answered(pending: dict, node: str, issue: str | None):
    key = (node, issue)
    return key if key in pending else next((k for k in pending if k[0] == node), None)


def _fault(issue, resolution: str, resolved_t: float, turns) -> dict:
    robot = {"robot": issue.payload["robot"]} if issue.payload.get("robot") else {}
    return {"node": issue.payload["node"], "object": issue.payload["object"], "issue": issue.payload["issue"],
            "resolution": resolution, "step": issue.payload["step"], "sim_t": round(issue.sim_t, 2),
            "resolved_sim_t": round(resolved_t, 2), "turns": turns, **robot}


def sessions_from(messages) -> list[dict]:
    """The dialogues as the transcript shows them: each issue, its turns, its resolution."""
    sessions, pending = [], {}
    for m in messages:
        p = m.payload
        if m.topic == DIALOGUE_TOPIC:
            pending.setdefault((p["node"], p["issue"]), {"node": p["node"], "step": p["step"], "issue": p["issue"], "object": p["object"],
                                                "resolution": None, "final_state": "", "turns": [], "warnings": [],
                                                **({"robot": p["robot"]} if p.get("robot") else {})})
        elif m.topic == TURN_TOPIC and (p["node"], p["issue"]) in pending:
            pending[(p["node"], p["issue"])]["turns"].append(
                {k: v for k, v in p.items() if k not in ("node", "issue", "object", "step")})
        elif m.topic.endswith("/resolution"):
            key = _answered(pending, p.get("node"), p.get("issue"))
            if key is not None:
                session = pending.pop(key)
                session.update(resolution=p["resolution"], final_state=p.get("final_state", ""), failed=p.get("failed"))
                sessions.append(session)
    return sessions


def misheard(sessions: list[dict], fault_answers) -> list[str]:
    """Each scripted answer with a ``means`` that its dialogue heard as another intent.

    The dialogues take the scenario's answer lists in order, per object and
    issue (as ``ScriptedAnswers`` hands them out), and each turn that
    listened took the list's next answer.
    """
    unused = list(fault_answers)
    found = []
    for session in sessions:
        match = next((f for f in unused if (f.object, f.issue) == (session["object"], session["issue"])), None)
        if match is None:
            continue
        unused.remove(match)
        heard = [turn.get("heard") for turn in session["turns"] if turn.get("heard") is not None]
        for answer, intent in zip(match.answers, heard):
            if answer.means is not None and intent != answer.means:
                found.append(f"{session['object']} {session['issue']}: {answer.text!r} ({answer.voice}, {answer.rate} wpm) "
                             f"means {answer.means}, heard {intent}")
    return found


def compare_with_expectations(summary: dict, expect: dict) -> dict:
    """How the run differs from what its scenario says a correct run shows."""
    differences = []
    if "faults" in expect:
        seen = [[f["object"], f["issue"], f["resolution"]] for f in summary["faults"]]
        if seen != [list(f) for f in expect["faults"]]:
            differences.append(f"faults: expected {expect['faults']}, got {seen}")
    for key in ("placed", "given_up"):
        if key in expect and sorted(expect[key]) != sorted(summary[key]):
            differences.append(f"{key}: expected {sorted(expect[key])}, got {sorted(summary[key])}")
    if "not_understood" in expect and expect["not_understood"] != summary["not_understood"]:
        differences.append(f"not_understood: expected {expect['not_understood']}, got {summary['not_understood']}")
    if expect:
        differences += [f"answer {answer}" for answer in summary.get("misheard", [])]
    return {"checked": bool(expect), "met": not differences, "differences": differences}


def world_violations(root: NodeSpec, done_order: list[str], placed: list[str]) -> list[str]:
    """The final world must agree with the tree: every done leaf's part at
    its target, no part of an unfinished leaf there, one OR branch only."""
    found = []
    leaf_objects = {leaf.name: leaf.object for leaf in root.leaves()}
    for leaf, obj in leaf_objects.items():
        if leaf in done_order and obj not in placed:
            found.append(f"{leaf} is done but {obj} is not at its target")
        if leaf not in done_order and obj in placed:
            found.append(f"{obj} is at its target but {leaf} never finished")
    for node in root.walk():
        if node.type == "OR":
            branches = [c.name for c in node.children if any(l.object in placed for l in c.leaves())]
            if len(branches) > 1:
                found.append(f"OR {node.name}: parts of {len(branches)} branches are placed")
    return found
