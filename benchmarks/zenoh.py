"""The Zenoh transport against the in-process bus, measured in the same run.

1. Message latency: a 200-byte payload sent and answered (ping-pong) through
   the Bus protocol, in-process (one bus, a handler answers) and over Zenoh on
   loopback (the answering node is another process, connected to this one's
   hub): p50 / p99 of the round trip and of its half (one way), and how many
   one-way messages per second get through.  Both include everything a run's
   message costs: JSON, the HMAC signature, the queue to the owning thread.
2. The paper's scenario as three processes over Zenoh against in one
   process, alternated, wall-time ratio (goal <= 1.3).
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import statistics
import subprocess
import sys
import tempfile
import time

from transport.bus import InProcessBus
from transport.zenoh_bus import ZenohBus, ZenohEndpoints, open_session
from hrc.distributed import free_port

PAYLOAD = {"pad": "x" * 181}  # 200 bytes as JSON with its topic's fields
KEY = secrets.token_hex(16).encode()
#: the benchmark's own topics: the tree pings and floods, the robot answers
POLICY = {"tree": ("run/ping", "run/flood"), "robot": ("robot/pong", "robot/counted")}


def percentile(values, q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def ping_pong(bus, round_trips: int) -> list[float]:
    answered = []
    bus.subscribe("robot/pong", lambda message: answered.append(message.payload["n"]))
    times = []
    for n in range(round_trips):
        start = time.perf_counter()
        bus.publish("run/ping", {"n": n, **PAYLOAD})
        bus.spin_until(lambda: answered and answered[-1] == n, 10.0, waiting_for="the pong", peer="robot")
        times.append(time.perf_counter() - start)
    return times


def flood(bus, count: int) -> float:
    """One-way messages per second: ``count`` pings, then wait for the echo's count of them."""
    done = []
    bus.subscribe("robot/counted", lambda message: done.append(message.payload["received"]))
    start = time.perf_counter()
    for n in range(count):
        bus.publish("run/flood", {"n": n, **PAYLOAD})
    bus.publish("run/ping", {"n": -1, "count": count, **PAYLOAD})
    bus.spin_until(lambda: bool(done), 60.0, waiting_for="the flood to be counted", peer="robot")
    return count / (time.perf_counter() - start)


def in_process(round_trips: int, count: int) -> dict:
    bus = InProcessBus(max_messages=2 * count + 10)  # the whole flood is delivered in one spin
    received = []
    bus.subscribe("run/flood", lambda message: received.append(message.payload["n"]))
    bus.subscribe("run/ping", lambda message: bus.publish("robot/counted" if message.payload["n"] < 0 else "robot/pong",
                                                          {"n": message.payload["n"], "received": len(received), **PAYLOAD}))
    times = ping_pong(bus, round_trips)
    return {"round_trips": times, "msgs_per_s": flood(bus, count)}


def echo(endpoint: str, run_id: str) -> None:
    """The answering node (its own process): answers each ping, counts the flood."""
    bus = ZenohBus(open_session(ZenohEndpoints(connect=[endpoint])), run_id, "robot", bytes.fromhex(os.environ["BENCH_KEY"]),
                   may_publish=POLICY)
    received = []
    bus.subscribe("run/flood", lambda message: received.append(message.payload["n"]))
    bus.subscribe("run/ping", lambda message: bus.publish("robot/counted" if message.payload["n"] < 0 else "robot/pong",
                                                          {"n": message.payload["n"], "received": len(received), **PAYLOAD}))
    bus.join()  # (the topics are the tree's and the robot's: each role may only publish its own)
    bus.spin_until(lambda: "tree" in bus.lost, 600.0, waiting_for="the benchmark to end")
    bus.close()


def over_zenoh(round_trips: int, count: int) -> dict:
    endpoint, run_id = f"tcp/127.0.0.1:{free_port()}", "bench"
    bus = ZenohBus(open_session(ZenohEndpoints(listen=[endpoint])), run_id, "tree", KEY, may_publish=POLICY)
    env = {**os.environ, "BENCH_KEY": KEY.hex()}
    child = subprocess.Popen([sys.executable, "-m", "benchmarks.zenoh", "--echo", endpoint, run_id], env=env)
    try:
        bus.join()
        bus.spin_until(lambda: "robot" in bus.peers, 30.0, waiting_for="the echo node", peer="robot")
        times = ping_pong(bus, round_trips)
        rate = flood(bus, count)
    finally:
        bus.close()
        child.wait(timeout=30)
    return {"round_trips": times, "msgs_per_s": rate}


def latency_figures(round_trips: int, count: int) -> dict:
    figures = {}
    for name, measure in (("inprocess", in_process), ("zenoh", over_zenoh)):
        result = measure(round_trips, count)
        rtt = result["round_trips"][round_trips // 10:]  # the first tenth warms up
        figures[name] = {"rtt_p50_us": round(statistics.median(rtt) * 1e6, 1), "rtt_p99_us": round(percentile(rtt, 0.99) * 1e6, 1),
                         "one_way_p50_us": round(statistics.median(rtt) * 5e5, 1),
                         "one_way_p99_us": round(percentile(rtt, 0.99) * 5e5, 1),
                         "msgs_per_s": round(result["msgs_per_s"])}
    return figures


def paper_figures(repeats: int) -> dict:
    from hrc.commands.run import resolve_scenario
    from hrc.run import RunOptions, run_scenario

    walls = {"inprocess": [], "zenoh": []}
    summaries = {}
    for i in range(repeats):
        for transport in ("inprocess", "zenoh"):
            with tempfile.TemporaryDirectory() as out:
                start = time.perf_counter()
                summary = run_scenario(resolve_scenario("paper"), RunOptions(out=f"{out}/r", quiet=True, transport=transport)).summary
                walls[transport].append(time.perf_counter() - start)
                summaries[transport] = {k: v for k, v in summary.items() if k not in ("wall_s", "report", "refused", "recording")}
            print(f"  paper, {transport:<9} run {i + 1}: {walls[transport][-1]:6.1f} s wall, "
                  f"expected met: {summary['expected']['met']}", file=sys.stderr, flush=True)
    ratios = [z / p for z, p in zip(walls["zenoh"], walls["inprocess"])]
    return {"inprocess_wall_s": [round(w, 1) for w in walls["inprocess"]], "zenoh_wall_s": [round(w, 1) for w in walls["zenoh"]],
            "wall_ratio_median": round(statistics.median(ratios), 2), "goal_ratio": 1.3,
            "same_summary": summaries["inprocess"] == summaries["zenoh"],
            "differing": sorted(k for k in summaries["inprocess"] if summaries["inprocess"][k] != summaries["zenoh"].get(k))}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="hrc bench zenoh", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--round-trips", type=int, default=2000)
    parser.add_argument("--flood", type=int, default=20000, help="messages sent one way for the rate")
    parser.add_argument("--repeats", type=int, default=1, help="paper runs per transport")
    parser.add_argument("--no-paper", action="store_true", help="only the message latency")
    parser.add_argument("--quick", action="store_true", help="200 round trips, 2000 messages, no paper run")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--echo", nargs=2, metavar=("ENDPOINT", "RUN"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv if argv is not None else [])
    if args.echo:
        echo(*args.echo)
        return
    if args.quick:
        args.round_trips, args.flood, args.no_paper = 200, 2000, True
    figures = {"payload_bytes": len(json.dumps({"n": 0, **PAYLOAD})), "latency": latency_figures(args.round_trips, args.flood)}
    if not args.no_paper:
        figures["paper"] = paper_figures(args.repeats)
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(f"message latency, {figures['payload_bytes']}-byte payload, {args.round_trips} round trips, one at a time:")
    for name, f in figures["latency"].items():
        print(f"  {name:<9} one way p50 {f['one_way_p50_us']:8.1f} us  p99 {f['one_way_p99_us']:8.1f} us   "
              f"(round trip p50 {f['rtt_p50_us']:.1f} us)   {f['msgs_per_s']:>8} msgs/s one way")
    if "paper" in figures:
        p = figures["paper"]
        print(f"paper scenario: in-process {p['inprocess_wall_s']} s, 3 processes over Zenoh {p['zenoh_wall_s']} s wall; "
              f"ratio {p['wall_ratio_median']} (goal <= {p['goal_ratio']}); same summary: {p['same_summary']}"
              + (f" (differs in {', '.join(p['differing'])})" if p["differing"] else ""))


if __name__ == "__main__":
    main(sys.argv[1:])
