"""The bounded tables behind MAVLink sockets, without sockets: an LRU never grows past its cap
and keeps the most recent keys; TCP slots give way in the stated order; UDP peers owe a
heartbeat once per unproven frame."""

from hypothesis import given
from hypothesis import strategies as st

from vehicles.transport.bounds import TCP_FIRST_FRAME_S, BoundedLru
from vehicles.transport.tcp_slots import TcpSlots
from vehicles.transport.udp_peers import UdpPeers


@given(st.integers(1, 8), st.lists(st.integers(0, 20), max_size=200))
def test_an_lru_holds_at_most_its_cap_and_the_most_recent_keys(cap, keys):
    table, model, evicted = BoundedLru(cap), [], 0  # model: keys, least recent first
    for k in keys:
        table.touch(k, k)
        model = [m for m in model if m != k] + [k]
        if len(model) > cap:
            model, evicted = model[1:], evicted + 1
    assert list(table) == model and len(table) <= cap
    assert table.evicted == evicted


def test_recent_makes_a_key_the_last_to_go():
    table = BoundedLru(2)
    table.touch("a", 1)
    table.touch("b", 2)
    assert table.recent("a") == 1
    table.touch("c", 3)
    assert set(table) == {"a", "c"} and table.evicted == 1
    assert table.recent("missing") is None


def test_tcp_slots_reclaim_frameless_clients_then_unsigned_then_idle():
    slots = TcpSlots(idle_evict_s=10.0)
    slots.accepted("quiet", 0.0)
    slots.accepted("watcher", 0.0)
    slots.accepted("gcs", 0.0)
    slots.framed("watcher", proven=False, now=0.5)  # well-formed, unsigned
    slots.framed("gcs", proven=True, now=0.5)
    assert slots.frameless(TCP_FIRST_FRAME_S) == []  # still within its grace
    assert slots.frameless(TCP_FIRST_FRAME_S + 0.1) == ["quiet"]
    slots.forget("quiet")
    assert slots.give_way(1.0, signing_on=True) == ("watcher", "tcp_evicted_unsigned")
    assert slots.give_way(1.0, signing_on=False) is None  # both live: nobody gives way
    assert slots.give_way(10.6, signing_on=False) == ("watcher", "tcp_evicted")
    slots.forget("watcher")
    assert slots.give_way(1.0, signing_on=True) is None  # a signed, live client keeps its slot


def test_udp_peers_owe_one_heartbeat_per_unproven_frame_and_serve_proven_ones():
    peers = UdpPeers(timeout_s=10.0)
    assert not peers.any_live(0.0)
    peers.unproven(("10.0.0.1", 1))
    assert peers.any_live(0.0) and peers.live(0.0) == []
    assert peers.take_owed(0.0) == [("10.0.0.1", 1)]
    assert peers.take_owed(0.0) == [] and not peers.any_live(0.0)
    peers.proven(("10.0.0.2", 2), 0.0)
    peers.unproven(("10.0.0.2", 2))  # a destination anyway: not sent the heartbeat twice
    assert peers.take_owed(1.0) == []
    assert peers.live(9.9) == [("10.0.0.2", 2)] and peers.live(10.1) == []


def test_an_agent_remembers_a_bounded_number_of_ignored_sources():
    from mission.link.pinning import VehiclePin
    from vehicles.transport.bounds import MAX_IGNORED_SOURCES
    from vehicles.transport.counters import Counters

    pin, counters = VehiclePin(7), Counters()
    assert pin.admit(("127.0.0.1", 14550), counters)  # pins the vehicle
    pin.connected = True
    for port in range(3000):  # a spoofer names a new source per datagram
        assert not pin.admit(("127.0.0.1", 20000 + port), counters)
    assert len(pin.ignored_sources) == MAX_IGNORED_SOURCES
    assert counters.extra["foreign_source"] == 3000
    assert ("127.0.0.1", 20000 + 2999) in pin.ignored_sources  # the latest are kept
