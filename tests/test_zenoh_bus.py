"""The Zenoh bus on loopback: the Bus protocol between two sessions, and what it refuses."""

import json

import pytest

from transport.bus import NoAnswer
from transport.clock import SimClock
from kit.errors import InputError
from transport.zenoh_bus import PREFIX, ZenohBus, ZenohEndpoints, open_session
from hrc.distributed import free_port

KEY = b"test-key"


@pytest.fixture
def pair():
    """A tree-side bus listening on a free port and a dialogue-side bus connected to it."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = open_session(ZenohEndpoints(listen=[endpoint]))
    peer = open_session(ZenohEndpoints(connect=[endpoint]))
    tree = ZenohBus(hub, "r1", "tree", KEY, SimClock())
    dialogue = ZenohBus(peer, "r1", "dialogue", KEY, SimClock(3.5))
    tree.join()
    dialogue.join()
    tree.spin_until(lambda: "dialogue" in tree.peers, 10.0, waiting_for="the dialogue's token")
    yield endpoint, tree, dialogue
    dialogue.close()
    tree.close()


def test_messages_cross_in_order_recorded_with_the_senders_time(pair):
    _, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda topic, payload: got.append((topic, payload["n"])))
    for n in range(20):
        dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry", "n": n})
    tree.spin_until(lambda: len(got) == 20, 10.0)
    assert got == [("pink_bar/resolution", n) for n in range(20)]
    received = tree.on("pink_bar/resolution")
    assert len(received) == 20 and received[0].sim_t == 3.5
    own = []
    tree.subscribe("clock", lambda topic, payload: own.append(payload))
    tree.publish("clock", {"t": 0.05})
    tree.spin()
    assert own == [{"t": 0.05}] and tree.messages[-1].topic == "clock"  # delivered to itself, recorded once


def test_a_foreign_session_cannot_speak_for_the_dialogue(pair):
    endpoint, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda topic, payload: got.append(payload))
    intruder = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        forged = {"v": 1, "run": "r1", "role": "dialogue", "origin": "x", "seq": 99, "sim_t": 1.0,
                  "topic": "pink_bar/resolution", "payload": {"node": "pink_bar", "resolution": "human_finish"}, "mac": "00"}
        intruder.put(f"{PREFIX}/r1/pink_bar/resolution", json.dumps(forged))
        intruder.put(f"{PREFIX}/r1/pink_bar/resolution", b"\xff not json")
        wrong_key = ZenohBus(intruder, "r1", "dialogue", b"guessed", SimClock())
        wrong_key.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "human_finish"})
        dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry"})
        tree.spin_until(lambda: got and len(tree.refused) >= 3, 10.0)
    finally:
        intruder.close()
    assert got == [{"node": "pink_bar", "resolution": "robot_retry"}]
    whys = [r["why"] for r in tree.refused]
    assert any("not signed" in w for w in whys) and any("not a JSON" in w for w in whys)
    assert len(tree.on("bus/refused")) == len(tree.refused)  # logged in the record as well


def test_a_part_may_only_publish_its_own_topics(pair):
    _, tree, dialogue = pair
    dialogue.publish("pink_bar/command", {"node": "pink_bar", "command": "stop"})  # the dialogue never commands the robot
    tree.spin_until(lambda: tree.refused, 10.0)
    assert "may not publish" in tree.refused[0]["why"] and not tree.on("pink_bar/command")


def test_a_lost_peer_ends_a_wait_at_once(pair):
    _, tree, dialogue = pair
    dialogue.close()
    with pytest.raises(NoAnswer, match="dialogue is gone") as lost:
        tree.spin_until(lambda: False, 20.0, waiting_for="the dialogue", peer="dialogue")
    assert lost.value.peer == "dialogue"


def test_a_signed_but_malformed_message_stops_the_node_with_one_line(pair):
    _, tree, dialogue = pair
    envelope = {"v": 1, "run": "r1", "role": "dialogue", "origin": "o", "seq": 1, "sim_t": "later",
                "topic": "dialogue/turn", "payload": ["not", "a", "mapping"]}
    envelope["mac"] = dialogue._mac(envelope)
    dialogue.session.put(f"{PREFIX}/r1/dialogue/turn", json.dumps(envelope))
    with pytest.raises(InputError, match="malformed message") as err:
        tree.spin_until(lambda: False, 10.0)
    assert "\n" not in str(err.value)


def test_bad_endpoints_are_one_line_errors():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with pytest.raises(InputError, match="nothing answers there"):
        open_session(ZenohEndpoints(connect=[endpoint]))
    holder = open_session(ZenohEndpoints(listen=[endpoint]))
    try:
        with pytest.raises(InputError, match="port is in use"):
            open_session(ZenohEndpoints(listen=[endpoint]))
    finally:
        holder.close()
