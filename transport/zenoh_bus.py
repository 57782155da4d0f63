"""The bus over Zenoh: the same :class:`~transport.bus.Bus` between processes.

Topics map to key expressions under the run's prefix (``pink_bar/issue``
is ``hrc/<run_id>/pink_bar/issue``), payloads are JSON envelopes that carry
the sender's role, a sequence number, its simulated time, and an HMAC of
all of it keyed by the run's secret (sent as the canonical text with the
``mac`` first, :func:`sealed`, so a receiver checks it over the bytes it
got instead of writing the JSON out again).  A message is delivered only when it
is signed with this run's key and its role may publish on that topic
(the ``may_publish`` policy the application hands the bus, e.g.
:data:`hrc.topics.MAY_PUBLISH`); anything else is refused, logged, and recorded as a
``bus/refused`` entry, never delivered.  A payload longer than
:data:`MAX_MESSAGE_BYTES` or nested deeper than :data:`MAX_NESTING` is
refused before it is parsed (a 200,000-deep list would otherwise blow
Python's recursion limit inside Zenoh's callback).  Refusals are logged at
most once a second per claimed sender (:class:`RefusalLog`), with the
count of those held back, so a flood cannot fill the log; the record
keeps the first :data:`MAX_RECORDED_REFUSALS` in full and counts the rest.

A node takes everything under its run's prefix through one Zenoh
subscriber (one subscriber keeps the samples in the order they arrived;
its handlers pick their topics), but not its own publications, which
Zenoh would hand back (``allowed_origin=REMOTE``).  A node that does not
take all (``takes_all=False``: the robot and the dialogue) drops unread
what none of its handlers listens to, such as the tree's levels and the
robot's poses at the dialogue; the tree takes all, records everything and
refuses whatever is forged.  Zenoh delivers on its own threads; every
sample goes through one queue and
``spin`` hands them to the handlers on the owning thread, in arrival order,
interleaved with this node's own publications as they were made, just as
:class:`~transport.bus.InProcessBus` does.  The run's determinism comes
from lock-step time (:mod:`transport.lockstep`), never from callback
order.

Media (``publish_media``) go under ``hrc/<run_id>/@<topic>``: a verbatim
chunk, which the ``**`` of a node's subscriber never matches, so only a
node that subscribes to media (``subscribe_media``) receives their bytes.
A media sample is the 4-byte length of its JSON envelope, the envelope
(signed like a message's, with the SHA-256 of the bytes in it), then the
bytes, checked against that hash.

Peers: every node declares a liveliness token ``hrc/<run_id>/alive/<role>/<origin>``
(one per bus, since Zenoh tells a subscriber only of the first and the last
token on one key: a stranger's token on ``alive/<role>`` would hide the
going of the real one) and a queryable ``hrc/<run_id>/hello/<role>`` that answers a nonce with a
hello signed with the run's key over that nonce.  A token is only a hint,
since any session can declare one: when a token comes or goes, the bus asks
that role's hello with a fresh nonce.  The role counts as joined (a local
``peer/joined`` message) only on a signed answer over that nonce, and as
gone (``peer/lost``) only when its token went and no signed answer comes.
So a keyless session cannot make a part look joined, nor a replayed hello,
and one that drops a token of its own cannot make a live part look lost.  A
token with no signed answer is refused like a forged message.  A
``spin_until`` waiting on a lost peer stops at once with
:class:`~transport.bus.NoAnswer` instead of waiting out its timeout.
"""

from __future__ import annotations

import fnmatch
import hashlib
import hmac
import json
import logging
import queue
import re
import secrets
import struct
import threading
import time
from dataclasses import dataclass, field

from .bus import JOINED_TOPIC, LOST_TOPIC, REFUSED_TOPIC, Message, NoAnswer, RolePolicy, Routes, describe, may_publish
from .clock import SimClock
from kit.errors import InputError

PROTOCOL_VERSION = 1
PREFIX = "hrc"
JOIN_KEY = f"{PREFIX}/join"  # run-independent: a joining node asks here which run it found
#: what tells a bus's media apart from its messages: each counts its own sequence
MEDIA_ORIGIN = "/media"
log = logging.getLogger(__name__)
#: the largest message a node reads (the longest of a real run, a dialogue turn, is under 2 kB)
MAX_MESSAGE_BYTES = 256 * 1024
#: the deepest nesting of lists and objects a node parses (a real message nests 3 deep)
MAX_NESTING = 16
#: seconds between two log lines about refusals from one claimed sender
REFUSAL_LOG_INTERVAL_S = 1.0
#: refusals recorded in full (bus/refused) per bus; beyond, they are counted
MAX_RECORDED_REFUSALS = 200
#: wall seconds a bus waits for a peer's signed hello (a query that no one serves ends at once)
HELLO_TIMEOUT_S = 10.0
_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')
_JSON_BRACKET = re.compile(rb"[\[\]{}]")


def nesting_too_deep(data: bytes, limit: int = MAX_NESTING) -> bool:
    """Whether the JSON text ``data`` nests lists and objects deeper than ``limit`` (strings do not count)."""
    if data.count(b"[") + data.count(b"{") <= limit:
        return False
    depth = 0
    for bracket in _JSON_BRACKET.findall(_JSON_STRING.sub(b'""', data)):
        depth += 1 if bracket in (b"[", b"{") else -1
        if depth > limit:
            return True
    return False


def read_envelope(data: bytes) -> dict:
    """A message's JSON object, or ValueError saying why it is not one; bounded before it is parsed."""
    if len(data) > MAX_MESSAGE_BYTES:
        raise ValueError(f"{len(data)} bytes, over the {MAX_MESSAGE_BYTES} a message may have")
    if nesting_too_deep(data):
        raise ValueError(f"nested deeper than {MAX_NESTING}")
    try:
        envelope = json.loads(data)
    except RecursionError:
        raise ValueError("nested too deep") from None
    except ValueError as err:
        raise ValueError(f"not a JSON message ({err})") from None
    if not isinstance(envelope, dict):
        raise ValueError("not a JSON object")
    return envelope


def canonical(envelope: dict) -> bytes:
    """The text a signature covers: everything in ``envelope`` but its ``mac``, keys sorted, no spaces."""
    return json.dumps({k: v for k, v in envelope.items() if k != "mac"}, sort_keys=True, separators=(",", ":")).encode()


def mac_of(secret: bytes, envelope: dict) -> str:
    """The HMAC-SHA256 of everything in ``envelope`` but its ``mac``, keyed by the run's secret."""
    return hmac.new(secret, canonical(envelope), hashlib.sha256).hexdigest()


def signed(secret: bytes, envelope: dict) -> bool:
    mac = envelope.get("mac")
    return isinstance(mac, str) and hmac.compare_digest(mac, mac_of(secret, envelope))


def sign(secret: bytes, envelope: dict) -> dict:
    return {**envelope, "mac": mac_of(secret, envelope)}


_MAC_HEAD = b'{"mac":"'
_MAC_END = len(_MAC_HEAD) + 64


def sealed(secret: bytes, envelope: dict) -> bytes:
    """``envelope`` signed, as the bytes a bus sends: its canonical text with the mac put first, so a receiver
    checks the signature over the bytes it got (:func:`seal_checked`) without writing the JSON out again."""
    body = canonical(envelope)
    return _MAC_HEAD + hmac.new(secret, body, hashlib.sha256).hexdigest().encode() + b'",' + body[1:]


def seal_checked(secret: bytes, data: bytes, envelope: dict) -> bool:
    """Whether ``data`` (parsed: ``envelope``) is signed with ``secret``: over its own bytes when it is in the
    form :func:`sealed` writes, else over the envelope written out canonically (what :func:`sign` signs)."""
    mac = envelope.get("mac")
    if not isinstance(mac, str):
        return False
    if data.startswith(_MAC_HEAD) and data[_MAC_END:_MAC_END + 2] == b'",':
        body = b"{" + data[_MAC_END + 2:]
        if hmac.compare_digest(data[len(_MAC_HEAD):_MAC_END], hmac.new(secret, body, hashlib.sha256).hexdigest().encode()):
            return True
    return signed(secret, envelope)


class RefusalLog:
    """Log lines about refused messages, at most one per sender per ``interval_s``, counting those held back.

    The sender is the role a message claims if it is one of ``senders`` (anything else is one "unknown
    sender"), so the number of counters is bounded whatever a hostile peer claims.
    """

    def __init__(self, logger: logging.Logger, senders=(), interval_s: float = REFUSAL_LOG_INTERVAL_S,
                 clock=time.monotonic) -> None:
        self.logger = logger
        self.senders = frozenset(senders)
        self.interval_s = interval_s
        self.clock = clock
        self.held_back: dict[str, int] = {}
        self._last: dict[str, float] = {}
        self._lock = threading.Lock()  # refusals come from Zenoh's threads

    def refused(self, sender: str, line: str) -> None:
        sender = sender if sender in self.senders else "unknown sender"
        with self._lock:
            now = self.clock()
            if now - self._last.get(sender, -float("inf")) < self.interval_s:
                self.held_back[sender] = self.held_back.get(sender, 0) + 1
                return
            self._last[sender] = now
            held = self.held_back.pop(sender, 0)
        self.logger.warning("%s%s", line, f" (and {held} more refused from the {sender} since the last line)" if held else "")

    def close(self) -> None:
        with self._lock:
            held, self.held_back = self.held_back, {}
        for sender, count in held.items():
            self.logger.warning("refused %d more messages from the %s (not logged one by one)", count, sender)


@dataclass
class ZenohEndpoints:
    """Where a node listens and whom it connects to; loopback and no multicast unless told otherwise."""

    listen: list[str] = field(default_factory=list)
    connect: list[str] = field(default_factory=list)
    config_file: str | None = None  # a Zenoh JSON5 config merged under ours (TLS, user/password, access control)
    lease_ms: int = 2000  # a silent peer is declared gone after this long

    def config(self):
        import zenoh

        try:
            config = zenoh.Config.from_file(self.config_file) if self.config_file else zenoh.Config()
        except (zenoh.ZError, OSError) as err:
            raise InputError(f"--zenoh-config {self.config_file}: {str(err).split(' at ')[0]}; give a Zenoh JSON5 config file") from None
        config.insert_json5("mode", json.dumps("router" if self.listen else "client"))
        config.insert_json5("scouting/multicast/enabled", "false")
        config.insert_json5("scouting/gossip/enabled", "false")
        config.insert_json5("listen/endpoints", json.dumps(self.listen))
        config.insert_json5("connect/endpoints", json.dumps(self.connect))
        config.insert_json5("transport/link/tx/lease", str(self.lease_ms))
        return config

    def describe(self) -> str:
        return ", ".join([f"listening on {e}" for e in self.listen] + [f"connected to {e}" for e in self.connect])


def open_session(endpoints: ZenohEndpoints):
    """A Zenoh session, or one line saying what is wrong with the endpoints."""
    import zenoh

    try:
        return zenoh.open(endpoints.config())
    except zenoh.ZError as err:
        text = str(err).split(" at ")[0]
        where = ", ".join(endpoints.listen + endpoints.connect)
        if "Address already in use" in text:
            raise InputError(f"--listen {where}: the port is in use; choose another port or stop what holds it") from None
        if "Unable to connect" in text:
            raise InputError(f"--connect {where}: nothing answers there; start the node that listens first "
                             f"(hrc node tree --listen ...) or check host and port") from None
        raise InputError(f"zenoh: {where}: {text}") from None


def topic_of(run_id: str, key: str) -> str:
    return key[len(PREFIX) + len(run_id) + 2:]


class ZenohBus:
    """One node's bus over a Zenoh session, recorded like the in-process one."""

    def __init__(self, session, run_id: str, role: str, secret: bytes, clock: SimClock | None = None, *,
                 may_publish: RolePolicy, takes_all: bool = True) -> None:
        self.session = session
        #: False: a message no handler of this node listens to is dropped unread (and not recorded here)
        self.takes_all = takes_all
        self._handled = re.compile("(?!)")  # matches nothing until a handler subscribes
        self.run_id = run_id
        self.role = role
        self.may_publish = may_publish
        self.secret = secret
        self.clock = clock or SimClock()
        self.messages: list[Message] = []
        self.refused: list[dict] = []
        self.refusals = 0  # every refusal, also those past MAX_RECORDED_REFUSALS
        self._refusal_log = RefusalLog(log, senders=may_publish)
        self.lost: set[str] = set()
        self.peers: set[str] = set()
        self.peer_checks = 0  # tokens that came or went, checked against their role's hello
        self._peer_lock = threading.Lock()  # checks end on Zenoh's threads
        self._handlers = Routes()
        self._media_handlers = Routes()
        self._media_subscribers: dict[str, object] = {}
        self._media_seq = 0
        self._inbox: queue.Queue = queue.Queue()
        self._seq = 0
        self.origin = secrets.token_hex(8)  # this bus instance: a restarted node starts its sequence afresh
        self._last_seq: dict[str, int] = {}
        self._wall0 = time.perf_counter()
        self._closed = False
        import zenoh

        # a node's own publications are delivered to it when they are made (publish), never again by Zenoh
        self._remote = zenoh.Locality.REMOTE
        self._subscriber = session.declare_subscriber(f"{PREFIX}/{run_id}/**", self._on_sample, allowed_origin=self._remote)
        self._alive = session.liveliness().declare_subscriber(f"{PREFIX}/{run_id}/alive/*/*", self._on_liveliness,
                                                              history=True)
        self._token = None
        self._hello = None
        # Zenoh's default for a put is to drop it when the link is congested; lock-step time needs every message
        self._block = zenoh.CongestionControl.BLOCK

    def join(self) -> None:
        """Say this node is here, once every subscription it needs is declared (so no message meant for it is lost)."""
        self._hello = self.session.declare_queryable(self._hello_key(self.role), self._answer_hello)
        self._token = self.session.liveliness().declare_token(f"{PREFIX}/{self.run_id}/alive/{self.role}/{self.origin}")

    # -- the Bus protocol ------------------------------------------------

    def publish(self, topic: str, payload: dict) -> None:
        self._seq += 1
        message = Message(self.clock.now, time.perf_counter() - self._wall0, topic, dict(payload), self.role, self._seq)
        data = sealed(self.secret, {"v": PROTOCOL_VERSION, "run": self.run_id, "role": self.role, "origin": self.origin,
                                    "seq": self._seq, "sim_t": message.sim_t, "topic": topic, "payload": message.payload})
        self.session.put(f"{PREFIX}/{self.run_id}/{topic}", data, congestion_control=self._block)
        self.messages.append(message)
        self._inbox.put((message, True))

    def subscribe(self, pattern: str, handler) -> None:
        self._handlers.add(pattern, handler)
        # read on Zenoh's threads: swapped whole, never changed in place
        self._handled = re.compile("|".join(fnmatch.translate(p) for p in self._handlers.patterns))

    def publish_media(self, topic: str, header: dict, data: bytes) -> None:
        """Bytes to the nodes that subscribe to them: signed like a message, never recorded."""
        self._media_seq += 1
        envelope = sign(self.secret, {"v": PROTOCOL_VERSION, "run": self.run_id, "role": self.role,
                                      "origin": self.origin + MEDIA_ORIGIN, "seq": self._media_seq, "sim_t": self.clock.now,
                                      "topic": topic, "payload": dict(header), "sha256": hashlib.sha256(data).hexdigest()})
        head = json.dumps(envelope).encode()
        self.session.put(self._media_key(topic), struct.pack(">I", len(head)) + head + data, congestion_control=self._block)
        message = Message(self.clock.now, time.perf_counter() - self._wall0, topic, dict(header), self.role,
                          self._media_seq, bytes(data))
        self._inbox.put((message, True))

    def subscribe_media(self, pattern: str, handler) -> None:
        """``pattern`` in Zenoh's terms as well (``*`` is one chunk of a topic)."""
        self._media_handlers.add(pattern, handler)
        if pattern not in self._media_subscribers:
            self._media_subscribers[pattern] = self.session.declare_subscriber(self._media_key(pattern), self._on_media,
                                                                               allowed_origin=self._remote)

    def _media_key(self, topic: str) -> str:
        return f"{PREFIX}/{self.run_id}/@{topic}"

    def spin(self) -> int:
        delivered = 0
        while True:
            try:
                item = self._inbox.get_nowait()
            except queue.Empty:
                return delivered
            self._deliver(item)
            delivered += 1

    def spin_until(self, done, timeout_s: float = 30.0, waiting_for="an answer", peer="") -> None:
        deadline = time.monotonic() + timeout_s
        while not done():
            gone = [role for role in describe(peer).split(" and ") if role in self.lost]
            if gone:
                raise NoAnswer(f"{' and '.join(gone)} is gone (its process stopped or its link broke) while waiting for "
                               f"{describe(waiting_for)}", " and ".join(gone))
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise NoAnswer(f"no answer within {timeout_s:.0f} s while waiting for {describe(waiting_for)}", describe(peer))
            try:
                item = self._inbox.get(timeout=min(remaining, 0.5))
            except queue.Empty:
                continue
            self._deliver(item)

    def on(self, topic_pattern: str) -> list[Message]:
        return [m for m in self.messages if fnmatch.fnmatchcase(m.topic, topic_pattern)]

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._refusal_log.close()
        # the hello first: peers that see the token go must find no one to answer for this role
        for entity in (self._hello, self._token, self._alive, self._subscriber, *self._media_subscribers.values()):
            if entity is None:
                continue
            try:
                entity.undeclare()
            except Exception:
                pass
        self.session.close()

    # -- delivery ----------------------------------------------------------

    def _deliver(self, item) -> None:
        if isinstance(item, Exception):
            raise item
        item, own = item
        if item.topic in (LOST_TOPIC, JOINED_TOPIC):
            role = item.payload["role"]
            if (role in self.peers) == (item.topic == JOINED_TOPIC):
                return  # a second token of a part already here, or one that never joined going: no news
            (self.lost.add if item.topic == LOST_TOPIC else self.lost.discard)(role)
            (self.peers.discard if item.topic == LOST_TOPIC else self.peers.add)(role)
        elif item.topic == REFUSED_TOPIC:
            self.refused.append(item.payload)
        if item.data is not None:
            for handler in self._media_handlers.handlers(item.topic):
                handler(item)
            return
        if not own:  # own publications were recorded when they were made
            self.messages.append(item)
        for handler in self._handlers.handlers(item.topic):
            handler(item)

    def _on_sample(self, sample) -> None:
        """On a Zenoh thread: check the sample and queue it, or refuse it (nothing may escape into Zenoh)."""
        key = str(sample.key_expr)
        topic = topic_of(self.run_id, key)
        if not self.takes_all and not self._handled.match(topic):
            return  # nothing on this node listens to it, and only a node that takes all records everything
        data = sample.payload.to_bytes()
        try:
            envelope = read_envelope(data)
        except ValueError as err:
            return self._refuse(key, "?", str(err))
        try:
            checked = self._check(key, envelope, topic, data)
        except Exception as err:  # a bug of ours in checking: refused and said, never lost in Zenoh's thread
            return self._refuse(key, "?", f"could not be checked ({type(err).__name__}: {err})")
        if checked is not None:
            self._inbox.put((checked, False))

    def _on_media(self, sample) -> None:
        """On a Zenoh thread: a media sample, checked like a message and its bytes against the signed hash."""
        key = str(sample.key_expr)
        try:
            raw = sample.payload.to_bytes()
            (length,) = struct.unpack(">I", raw[:4])
            envelope = read_envelope(raw[4:4 + length])
            data = raw[4 + length:]
            if self._signed(envelope) and envelope.get("sha256") != hashlib.sha256(data).hexdigest():
                return self._refuse(key, str(envelope.get("role", "?"))[:40], "media bytes that are not the ones signed")
            checked = self._check(key, envelope, topic_of(self.run_id, key).removeprefix("@"), origin_suffix=MEDIA_ORIGIN)
        except (ValueError, struct.error) as err:
            return self._refuse(key, "?", f"not a media message ({err})")
        except Exception as err:  # as in _on_sample: nothing escapes into Zenoh's thread
            return self._refuse(key, "?", f"could not be checked ({type(err).__name__}: {err})")
        if checked is not None:
            self._inbox.put((Message(checked.sim_t, checked.wall_t, checked.topic, checked.payload, checked.role,
                                     checked.seq, data), False))

    def _check(self, key: str, envelope: dict, topic: str, data: bytes | None = None,
               origin_suffix: str = "") -> Message | None:
        """The message a signed envelope (read from ``data``) carries, or None (refused, or our own)."""
        role = str(envelope.get("role", "?"))[:40]
        is_signed = seal_checked(self.secret, data, envelope) if data is not None else self._signed(envelope)
        if envelope.get("origin") == self.origin + origin_suffix and is_signed:
            return None  # our own publication, already delivered locally
        if not is_signed:
            return self._refuse(key, role, "not signed with this run's key (a foreign session)")
        if envelope.get("v") != PROTOCOL_VERSION:
            self._inbox.put(InputError(f"{key}: the {role} speaks protocol version {envelope.get('v')!r}, this node "
                                       f"{PROTOCOL_VERSION}; run the same version of hrc on every node"))
            return None
        if envelope.get("run") != self.run_id:
            return self._refuse(key, role, f"signed for run {envelope.get('run')!r}")
        if envelope.get("topic") != topic:
            return self._refuse(key, role, f"signed for topic {envelope.get('topic')!r}, sent on {topic!r}")
        if not may_publish(self.may_publish, role, topic):
            return self._refuse(key, role, f"a {role} may not publish on {topic}")
        seq, origin = envelope.get("seq"), str(envelope.get("origin"))
        if not isinstance(seq, int):
            return self._refuse(key, role, f"sequence number {seq!r}")
        if seq <= self._last_seq.get(origin, 0):
            return self._refuse(key, role, f"sequence number {seq} already seen (a replay)")
        payload = envelope.get("payload")
        sim_t = envelope.get("sim_t")
        if not isinstance(payload, dict) or not isinstance(sim_t, (int, float)):
            self._inbox.put(InputError(f"{key} from the {role}: malformed message (payload {type(payload).__name__}, "
                                       f"sim_t {sim_t!r}); are both ends the same version of hrc?"))
            return None
        self._last_seq[origin] = seq
        return Message(float(sim_t), time.perf_counter() - self._wall0, topic, payload, role, seq)

    # -- peers: a liveliness token is a hint, a signed hello over our nonce the proof ----------------------

    def _hello_key(self, role: str) -> str:
        return f"{PREFIX}/{self.run_id}/hello/{role}"

    def _answer_hello(self, query) -> None:
        """On a Zenoh thread: this node's hello, signed over the asker's nonce."""
        nonce = query.payload.to_bytes().decode(errors="replace")[:64] if query.payload is not None else ""
        hello = sign(self.secret, {"v": PROTOCOL_VERSION, "run": self.run_id, "role": self.role, "nonce": nonce})
        query.reply(self._hello_key(self.role), json.dumps(hello))

    def _on_liveliness(self, sample) -> None:
        """On a Zenoh thread: a token of ``role`` came or went; ask that role's hello to know which is true."""
        import zenoh

        role = str(sample.key_expr).split("/")[-2]
        if role == self.role or self._closed:
            return
        leaving = sample.kind == zenoh.SampleKind.DELETE
        nonce = secrets.token_hex(16)
        answered: list[bool] = []

        def on_reply(reply) -> None:
            if reply.ok is None:
                return
            why = self._hello_problem(reply.ok.payload.to_bytes(), role, nonce)
            if why:
                self._refuse(self._hello_key(role), role, f"a hello that is {why}")
            else:
                answered.append(True)

        def on_done() -> None:
            self._peer_checked(role, leaving, bool(answered))

        try:
            self.session.get(self._hello_key(role), zenoh.handlers.Callback(on_reply, on_done), payload=nonce,
                             consolidation=zenoh.ConsolidationMode.NONE, timeout=HELLO_TIMEOUT_S)
        except zenoh.ZError:
            pass  # the session is closing

    def _peer_checked(self, role: str, leaving: bool, answered: bool) -> None:
        if answered and not leaving:
            self._local(JOINED_TOPIC, {"role": role})
        elif not answered and leaving:
            self._local(LOST_TOPIC, {"role": role})
        elif not answered:
            self._refuse(f"{PREFIX}/{self.run_id}/alive/{role}", role,
                         "a liveliness token with no hello signed with this run's key (a foreign session)")
        with self._peer_lock:  # after the message it makes, so a test that waits for it finds that message queued
            self.peer_checks += 1

    def _hello_problem(self, data: bytes, role: str, nonce: str) -> str | None:
        """Why an answer to our hello query is not the proof that ``role`` is here, or None."""
        try:
            hello = read_envelope(data)
        except ValueError as err:
            return str(err)
        if not self._signed(hello):
            return "not signed with this run's key"
        if hello.get("nonce") != nonce:
            return "signed, but for another question (a replay)"
        if hello.get("run") != self.run_id or hello.get("role") != role:
            return f"signed for the {str(hello.get('role'))[:40]} of run {str(hello.get('run'))[:40]!r}"
        return None

    def _refuse(self, key: str, role: str, why: str) -> None:
        key = key[:200]
        self._refusal_log.refused(role, f"refused {key} (claims to be the {role}): {why}")
        self.refusals += 1
        if self.refusals <= MAX_RECORDED_REFUSALS:
            self._local(REFUSED_TOPIC, {"key": key, "role": role, "why": why})

    def _local(self, topic: str, payload: dict) -> None:
        """A message about the bus itself, for this node only (recorded, never sent)."""
        self._inbox.put((Message(self.clock.now, time.perf_counter() - self._wall0, topic, payload), False))

    # -- signatures ------------------------------------------------------

    def _mac(self, envelope: dict) -> str:
        return mac_of(self.secret, envelope)

    def _signed(self, envelope: dict) -> bool:
        return signed(self.secret, envelope)
