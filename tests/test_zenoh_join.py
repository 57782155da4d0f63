"""The join exchange over a real Zenoh session on loopback: the tree's answer is signed, strangers are ignored.

Seen: a neighbour who answered the 'hrc/join' query with "protocol version 99" first made a starting
robot exit.  Now an answer is believed only if it is signed with the run's key over the joiner's nonce.
"""

import json
import time

import pytest

from hrc.distributed import NodeOptions, free_port, join, serve_join
from kit.errors import InputError
from transport.clock import SimClock
from transport.zenoh_bus import JOIN_KEY, ZenohEndpoints, open_session, sign

KEY = b"the-runs-key"


@pytest.fixture
def hub():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_session(ZenohEndpoints(listen=[endpoint]))
    yield endpoint, session
    session.close()


def joiner(endpoint, wait_s=10.0):
    return NodeOptions(role="robot", run_id="r1", secret=KEY, endpoints=ZenohEndpoints(connect=[endpoint]), wait_s=wait_s)


class Slow:
    """A session whose queryables answer half a second late."""

    def __init__(self, session):
        self.session = session

    def declare_queryable(self, key, answer):
        def late(query):
            time.sleep(0.5)
            answer(query)
        return self.session.declare_queryable(key, late)


def stranger(session, answer):
    """A queryable on the join key that answers every query with ``answer(query)``."""
    return session.declare_queryable(JOIN_KEY, lambda query: query.reply(JOIN_KEY, answer(query)))


def test_an_unsigned_answer_claiming_another_version_is_ignored_and_the_tree_is_found(hub, caplog):
    """Red if join believes an unsigned answer (it would stop with 'the tree speaks protocol version 99')."""
    endpoint, session = hub
    hostile = stranger(session, lambda query: json.dumps({"run": "r1", "version": 99}))
    tree = serve_join(Slow(session), "r1", SimClock(12.5), KEY)  # so the stranger's answer is always read first
    peer = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        found = join(peer, joiner(endpoint))
    finally:
        peer.close()
        tree.undeclare()
        hostile.undeclare()
    assert found["run"] == "r1" and found["version"] == 1 and found["t"] == 12.5
    assert any("ignored an answer to the join" in r.getMessage() and "not signed" in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize("answer, why", [
    (lambda query: json.dumps({"run": "r1", "version": 99}), "not signed"),
    (lambda query: json.dumps(sign(b"another-key", {"run": "r1", "version": 1, "t": 0.0,
                                                    "nonce": query.payload.to_bytes().decode()})), "not signed"),
    (lambda query: json.dumps(sign(KEY, {"run": "r1", "version": 1, "t": 0.0, "nonce": "an old one"})), "a replay"),
    (lambda query: "[" * 100_000, "nested deeper"),
])
def test_only_strangers_answering_is_one_line_after_the_wait(hub, caplog, answer, why):
    endpoint, session = hub
    hostile = stranger(session, answer)
    peer = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        with pytest.raises(InputError) as err:
            join(peer, joiner(endpoint, wait_s=1.0))
    finally:
        peer.close()
        hostile.undeclare()
    message = str(err.value)
    assert "\n" not in message and "no tree answered within 1 s" in message
    assert "answers were ignored: not signed with this run's key" in message
    assert any(why in r.getMessage() for r in caplog.records)


def test_a_signed_answer_of_another_version_still_stops_the_node_with_one_line(hub):
    endpoint, session = hub
    tree = stranger(session, lambda query: json.dumps(sign(KEY, {"run": "r1", "version": 99, "t": 0.0,
                                                                 "nonce": query.payload.to_bytes().decode()})))
    peer = open_session(ZenohEndpoints(connect=[endpoint]))
    try:
        with pytest.raises(InputError, match="the tree speaks protocol version 99, this node 1"):
            join(peer, joiner(endpoint))
    finally:
        peer.close()
        tree.undeclare()
