"""The Zenoh bus on loopback: the Bus protocol between two sessions, and what it refuses."""

import json

import pytest

from transport.bus import NoAnswer
from transport.clock import SimClock
from kit.errors import InputError
from transport.zenoh_bus import PREFIX, ZenohBus, ZenohEndpoints, open_session
from hrc.distributed import free_port
from hrc.topics import MAY_PUBLISH

KEY = b"test-key"


@pytest.fixture
def pair():
    """A tree-side bus listening on a free port and a dialogue-side bus connected to it."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = open_session(ZenohEndpoints(listen=[endpoint]))
    peer = open_session(ZenohEndpoints(connect=[endpoint]))
    tree = ZenohBus(hub, "r1", "tree", KEY, SimClock(), may_publish=MAY_PUBLISH)
    dialogue = ZenohBus(peer, "r1", "dialogue", KEY, SimClock(3.5), may_publish=MAY_PUBLISH)
    tree.join()
    dialogue.join()
    tree.spin_until(lambda: "dialogue" in tree.peers, 10.0, waiting_for="the dialogue's token")
    yield endpoint, tree, dialogue
    dialogue.close()
    tree.close()


def test_messages_cross_in_order_recorded_with_the_senders_time(pair):
    _, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda m: got.append((m.topic, m.payload["n"])))
    for n in range(20):
        dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry", "n": n})
    tree.spin_until(lambda: len(got) == 20, 10.0)
    assert got == [("pink_bar/resolution", n) for n in range(20)]
    received = tree.on("pink_bar/resolution")
    assert len(received) == 20 and received[0].sim_t == 3.5
    own = []
    tree.subscribe("clock", lambda m: own.append(m.payload))
    tree.publish("clock", {"t": 0.05})
    tree.spin()
    assert own == [{"t": 0.05}] and tree.messages[-1].topic == "clock"  # delivered to itself, recorded once


def test_a_foreign_session_cannot_speak_for_the_dialogue(pair):
    endpoint, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda m: got.append(m.payload))
    intruder = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        forged = {"v": 1, "run": "r1", "role": "dialogue", "origin": "x", "seq": 99, "sim_t": 1.0,
                  "topic": "pink_bar/resolution", "payload": {"node": "pink_bar", "resolution": "human_finish"}, "mac": "00"}
        intruder.put(f"{PREFIX}/r1/pink_bar/resolution", json.dumps(forged))
        intruder.put(f"{PREFIX}/r1/pink_bar/resolution", b"\xff not json")
        wrong_key = ZenohBus(intruder, "r1", "dialogue", b"guessed", SimClock(), may_publish=MAY_PUBLISH)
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


# -- a hostile peer that has the key, or none: replays, other runs, floods, bombs (#16) ---------------------------

def signed_by(bus, topic, payload, **fields):
    """An envelope as ``bus`` would send it, with ``fields`` changed, signed with the run's key."""
    from transport.zenoh_bus import PROTOCOL_VERSION, sign

    envelope = {"v": PROTOCOL_VERSION, "run": bus.run_id, "role": bus.role, "origin": bus.origin, "seq": 1,
                "sim_t": 1.0, "topic": topic, "payload": payload, **fields}
    return sign(bus.secret, envelope)


def test_a_replayed_signed_envelope_is_refused_by_its_sequence_number(pair):
    """Red if the replay check (seq <= last) goes: the replayed robot_retry would be delivered a second time."""
    _, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda m: got.append(m.payload["n"]))
    key = f"{PREFIX}/r1/pink_bar/resolution"
    first = signed_by(dialogue, "pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry", "n": 1}, seq=7)
    dialogue.session.put(key, json.dumps(first))
    dialogue.session.put(key, json.dumps(first))  # the same bytes again, as a recorder would replay them
    older = signed_by(dialogue, "pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry", "n": 2}, seq=6)
    dialogue.session.put(key, json.dumps(older))
    tree.spin_until(lambda: len(tree.refused) >= 2, 60.0)
    tree.spin()
    assert got == [1]
    assert [r["why"] for r in tree.refused] == ["sequence number 7 already seen (a replay)",
                                                "sequence number 6 already seen (a replay)"]


def test_an_envelope_signed_for_another_run_is_refused(pair):
    """Red if the foreign-run check goes (``if False:``): a human_finish of run r2 would finish r1's part."""
    _, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda m: got.append(m.payload))
    foreign = signed_by(dialogue, "pink_bar/resolution", {"node": "pink_bar", "resolution": "human_finish"}, run="r2")
    dialogue.session.put(f"{PREFIX}/r1/pink_bar/resolution", json.dumps(foreign))
    dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry"})
    tree.spin_until(lambda: got and tree.refused, 60.0)
    assert got == [{"node": "pink_bar", "resolution": "robot_retry"}]
    assert tree.refused[0]["why"] == "signed for run 'r2'"


@pytest.mark.parametrize("data, why", [
    (b"[" * 100_000 + b"]" * 100_000, "nested deeper than 16"),
    (b"[" * 200_000 + b"]" * 200_000, "400000 bytes, over the 262144 a message may have"),
    (b'{"a": "' + b"x" * 300_000 + b'"}', "300009 bytes, over"),
])
def test_a_deep_or_huge_message_is_refused_before_it_is_parsed_and_the_bus_goes_on(pair, data, why):
    """A 200,000-deep list raised RecursionError in Zenoh's callback: neither refused nor recorded."""
    _, tree, dialogue = pair
    got = []
    tree.subscribe("*/resolution", lambda m: got.append(m.payload))
    dialogue.session.put(f"{PREFIX}/r1/pink_bar/resolution", data)
    dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry"})
    tree.spin_until(lambda: got and tree.refused, 60.0)
    assert got == [{"node": "pink_bar", "resolution": "robot_retry"}]
    assert why in tree.refused[0]["why"] and tree.on("bus/refused")


def test_nesting_is_counted_outside_strings_only():
    from transport.zenoh_bus import MAX_NESTING, nesting_too_deep, read_envelope

    assert not nesting_too_deep(json.dumps({"s": "[" * 1000}).encode())
    assert not nesting_too_deep(json.dumps({"s": "\\\"[" * 100, "l": [[1]] * 50}).encode())
    deep = "[" * MAX_NESTING + "]" * MAX_NESTING
    assert not nesting_too_deep(deep.encode()) and nesting_too_deep(f"[{deep}]".encode())
    with pytest.raises(ValueError, match="not a JSON object"):
        read_envelope(b"[1, 2]")


def test_refusals_are_logged_at_most_once_a_second_per_sender_with_the_count_held_back(caplog):
    """10,000 refused messages added about 1 MB to each node's log; red if the limit or the count goes."""
    import logging
    from transport.zenoh_bus import RefusalLog

    now = [0.0]
    refusals = RefusalLog(logging.getLogger("test.refusals"), senders=("tree", "robot", "dialogue"), clock=lambda: now[0])
    with caplog.at_level(logging.WARNING, logger="test.refusals"):
        for i in range(1000):
            now[0] = i * 0.01  # 100 a second for 10 s
            refusals.refused("dialogue", "refused x")
            refusals.refused(f"made-up-role-{i}", "refused y")  # any role claimed is one unknown sender
        refusals.close()
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 * 10 + 2, lines[:5]
    assert lines[0] == "refused x" and lines[2] == "refused x (and 99 more refused from the dialogue since the last line)"
    assert lines[-2:] == ["refused 99 more messages from the dialogue (not logged one by one)",
                          "refused 99 more messages from the unknown sender (not logged one by one)"]


def test_a_flood_is_recorded_up_to_a_bound_and_counted(pair):
    from transport.zenoh_bus import MAX_RECORDED_REFUSALS

    endpoint, tree, dialogue = pair
    for _ in range(MAX_RECORDED_REFUSALS + 50):
        dialogue.session.put(f"{PREFIX}/r1/pink_bar/resolution", b"not json")
    tree.spin_until(lambda: tree.refusals >= MAX_RECORDED_REFUSALS + 50, 60.0)
    tree.spin()
    assert len(tree.refused) == MAX_RECORDED_REFUSALS == len(tree.on("bus/refused"))


# -- peers: a liveliness token is a hint, a signed hello the proof (#16) ------------------------------------------

def test_a_keyless_session_cannot_make_a_part_look_joined(pair):
    """Red if a liveliness token alone makes a peer joined (as it did): the robot would be in ``tree.peers``.

    The intruder declares the robot's token (as a bus does now, and as one did before, ``alive/robot``) and
    serves the robot's hello, answering unsigned and with a correctly signed hello recorded for another nonce
    (a replay); both answers are refused, and the token too.
    """
    from transport.zenoh_bus import sign

    endpoint, tree, dialogue = pair
    recorded = sign(KEY, {"v": 1, "run": "r1", "role": "robot", "nonce": "an-old-question"})
    intruder = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        def answer(query):
            query.reply(f"{PREFIX}/r1/hello/robot", json.dumps({"v": 1, "run": "r1", "role": "robot", "nonce": "?"}))
            query.reply(f"{PREFIX}/r1/hello/robot", json.dumps(recorded))

        hello = intruder.declare_queryable(f"{PREFIX}/r1/hello/robot", answer)
        tokens = [intruder.liveliness().declare_token(f"{PREFIX}/r1/alive/robot{bus}") for bus in ("/x", "")]
        tree.spin_until(lambda: "robot" in tree.peers or any("liveliness token" in r["why"] for r in tree.refused), 60.0)
        whys = [r["why"] for r in tree.refused]
        assert "robot" not in tree.peers and all(m.payload["role"] != "robot" for m in tree.on("peer/joined"))
        assert "a hello that is not signed with this run's key" in whys
        assert "a hello that is signed, but for another question (a replay)" in whys
        for token in tokens:
            token.undeclare()
        hello.undeclare()
    finally:
        intruder.close()


def test_a_strangers_tokens_neither_make_a_live_part_look_lost_nor_hide_its_going(pair):
    """Red if a token that goes is believed without asking the hello (the dialogue would be in ``tree.lost``
    while it is there), or if tokens shared one key per role (the stranger's would hide the dialogue's going)."""
    endpoint, tree, dialogue = pair
    checked = tree.peer_checks
    intruder = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        kept = intruder.liveliness().declare_token(f"{PREFIX}/r1/alive/dialogue/x")
        dropped = intruder.liveliness().declare_token(f"{PREFIX}/r1/alive/dialogue/y")
        tree.spin_until(lambda: tree.peer_checks >= checked + 2, 60.0, waiting_for="the checks of the new tokens")
        dropped.undeclare()
        tree.spin_until(lambda: tree.peer_checks >= checked + 3, 60.0, waiting_for="the check of the dropped token")
        tree.spin()
        assert "dialogue" not in tree.lost and "dialogue" in tree.peers and not tree.on("peer/lost")
        assert len(tree.on("peer/joined")) == 1  # the dialogue's own answers to the stranger's tokens are no news
        dialogue.close()  # the dialogue does go, the stranger's token ``kept`` still there
        tree.spin_until(lambda: "dialogue" in tree.lost, 60.0, waiting_for="the dialogue to go")
        kept.undeclare()
    finally:
        intruder.close()


# -- what a message costs: checked over its bytes, never read back by its sender, read only where handled (#18) ----

def test_a_sealed_message_is_checked_over_its_bytes_and_a_signed_dict_still_is():
    """Red if seal_checked believes a changed body or a changed mac, or stops accepting sign()'s envelopes."""
    from transport.zenoh_bus import read_envelope, seal_checked, sealed, sign

    envelope = {"v": 1, "run": "r1", "role": "robot", "seq": 3, "payload": {"x": [1.5, "é"]}}
    data = sealed(KEY, envelope)
    assert read_envelope(data) == sign(KEY, envelope)  # the same envelope as sign() makes, mac first
    assert seal_checked(KEY, data, read_envelope(data))
    changed = data.replace(b'"seq":3', b'"seq":4')
    assert not seal_checked(KEY, changed, read_envelope(changed))
    forged = data[:10] + (b"0" if data[10:11] != b"0" else b"1") + data[11:]
    assert not seal_checked(KEY, forged, read_envelope(forged))
    assert not seal_checked(b"guessed", data, read_envelope(data))
    spaced = json.dumps(sign(KEY, envelope)).encode()  # a peer that writes the JSON its own way: the canonical check
    assert seal_checked(KEY, spaced, read_envelope(spaced))


def test_a_node_never_reads_its_own_publications_back(pair, monkeypatch):
    """Red if the subscriber takes local samples again (allowed_origin): each own message would be parsed once more."""
    import transport.zenoh_bus as zenoh_bus

    _, tree, dialogue = pair
    read = []
    original = zenoh_bus.read_envelope
    monkeypatch.setattr(zenoh_bus, "read_envelope", lambda data: read.append(data) or original(data))
    got, clocks = [], []
    tree.subscribe("*/resolution", lambda m: got.append(m.payload))
    dialogue.subscribe("clock", lambda m: clocks.append(m.payload))
    for n in range(5):
        tree.publish("clock", {"t": n * 0.05})
    dialogue.publish("pink_bar/resolution", {"node": "pink_bar", "resolution": "robot_retry"})
    tree.spin_until(lambda: got, 30.0)
    dialogue.spin_until(lambda: len(clocks) == 5, 30.0)
    tree.spin()
    assert len([d for d in read if b'"role":"tree"' in d]) == 5  # the dialogue read the tree's five, the tree none
    assert len([d for d in read if b'"role":"dialogue"' in d]) == 1  # and the tree the dialogue's one


def test_a_follower_reads_only_what_it_handles_and_the_tree_everything(pair):
    """Red if takes_all=False stops delivering what a handler listens to, or drops nothing (the dialogue would
    parse and record every pose and level of the run)."""
    endpoint, tree, _ = pair
    follower = ZenohBus(open_session(ZenohEndpoints(connect=[endpoint])), "r1", "robot", KEY, SimClock(),
                        may_publish=MAY_PUBLISH, takes_all=False)
    try:
        commands = []
        follower.subscribe("*/command", lambda m: commands.append(m.payload["command"]))
        follower.join()
        tree.spin_until(lambda: "robot" in tree.peers, 30.0, waiting_for="the follower")
        tree.publish("tree/levels", {"levels": {}})
        tree.publish("pink_bar/command", {"node": "pink_bar", "command": "stop"})
        follower.spin_until(lambda: commands, 30.0)
        follower.spin()
        assert commands == ["stop"] and [m.topic for m in follower.messages if "/" in m.topic and not m.topic.startswith("peer/")] == ["pink_bar/command"]
    finally:
        follower.close()
    assert {"tree/levels", "pink_bar/command"} <= {m.topic for m in tree.messages}
