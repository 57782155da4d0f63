"""The bus: queued delivery in publication order, patterns, the record."""

import pytest

from transport.bus import InProcessBus
from transport.clock import SimClock


def test_delivery_is_queued_ordered_and_recorded():
    clock = SimClock()
    bus = InProcessBus(clock)
    seen = []
    bus.subscribe("a/issue", lambda m: seen.append(("exact", m.topic, m.payload["n"])))
    bus.subscribe("*/issue", lambda m: seen.append(("pattern", m.topic, m.payload["n"])))
    bus.subscribe("a/issue", lambda m: m.payload["n"] == 1 and bus.publish("b/issue", {"n": 2}))
    bus.publish("a/issue", {"n": 1})
    assert seen == []  # nothing is delivered inside publish
    clock.advance(1.5)
    assert bus.spin() == 2
    assert seen == [("exact", "a/issue", 1), ("pattern", "a/issue", 1), ("pattern", "b/issue", 2)]
    assert [(m.topic, m.sim_t) for m in bus.messages] == [("a/issue", 0.0), ("b/issue", 1.5)]
    assert [m.topic for m in bus.on("b/*")] == ["b/issue"]


def test_a_handler_loop_is_reported_not_hung():
    bus = InProcessBus(max_messages=50)
    bus.subscribe("ping", lambda m: bus.publish("ping", {}))
    bus.publish("ping", {})
    with pytest.raises(RuntimeError, match="handler loop"):
        bus.spin()


def test_routes_keep_the_subscription_order_and_learn_of_a_late_handler():
    """Red if Routes' per-topic list is kept after a new subscription (the late handler would never be called)
    or loses the order handlers subscribed in, names and patterns alike."""
    from transport.bus import Routes

    routes = Routes()
    routes.add("*/issue", "pattern first")
    routes.add("pink_bar/issue", "by name second")
    assert routes.handlers("pink_bar/issue") == ("pattern first", "by name second")
    assert routes.handlers("pink_bar/step") == ()
    routes.add("pink_bar/*", "late")
    assert routes.handlers("pink_bar/issue") == ("pattern first", "by name second", "late")
    assert routes.handlers("pink_bar/step") == ("late",)
