"""Real zenoh on 127.0.0.1: a `mission bus` router subprocess, client sessions, agent processes."""

import signal
import time
import uuid

import msgspec
import pytest
import zenoh

from mission.bus import SCHEMA_VERSION, BusConfig, DropReason, SwarmBus, encode
from mission.bus.config import session_config
from mission.errors import BusError
from tests.bus.helpers import follower, leader, python_cmd, spawn, stop

pytestmark = pytest.mark.integration


@pytest.fixture
def swarm():
    """A swarm name of its own per test, so tests sharing a router do not hear each other."""
    return "t" + uuid.uuid4().hex[:10]


def bus_config(router, swarm):
    return BusConfig(swarm=swarm, connect=(router.endpoint,))


def test_router_prints_where_it_listens(router):
    assert router.banner.startswith("mission bus: zenoh router ")
    assert f"listening on {router.endpoint}" in router.banner  # (then the monotonic readiness stamp)


def test_two_sessions_exchange_states_and_see_each_other(router, swarm):
    with SwarmBus(bus_config(router, swarm), own_id=1) as one, SwarmBus(bus_config(router, swarm), own_id=2) as two:
        assert one.wait_until(lambda b: b.alive_ids() == {1, 2}, 5.0)

        put_utc = time.time()
        seq_one = one.publish_state(leader(1))
        seq_two = two.publish_state(follower(2, out=1))

        assert two.wait_until(lambda b: b.latest(1) is not None, 5.0)
        assert one.wait_until(lambda b: b.latest(2) is not None, 5.0)
        # The router stamped each as it passed (zenoh's timestamp, this host's clock): the agents
        # learn their neighbours' clock offsets from it (AgentCore._clock_offset).
        for heard in (two.latest(1), one.latest(2)):
            assert put_utc <= heard.relayed_utc <= time.time()
        heard_one, heard_two = two.latest(1).msg, one.latest(2).msg
        assert heard_one.nonce != heard_two.nonce and heard_one.nonce > 0  # random per session
        assert heard_one == leader(1, seq=seq_one, nonce=heard_one.nonce)
        assert heard_two == follower(2, out=1, seq=seq_two, nonce=heard_two.nonce)
        assert set(one.latest_all()) == {2}  # never our own state
        assert one.stats.dropped_total == two.stats.dropped_total == 0
    assert not one.is_open and not two.is_open


def test_narrow_subscription_follows_one_aircraft(router, swarm):
    cfg = bus_config(router, swarm)
    with SwarmBus(cfg, own_id=1) as one, SwarmBus(cfg, own_id=3) as three, SwarmBus(cfg, own_id=2) as two:
        two.follow(1)
        assert two.wait_until(lambda b: {1, 3} <= b.alive_ids(), 5.0)

        for _ in range(1, 6):
            one.publish_state(leader(1))
            three.publish_state(leader(3))
        assert two.wait_until(lambda b: b.latest(1) is not None and b.latest(1).msg.seq == 5, 5.0)

        assert two.following == 1
        assert two.stats.duplicates >= 1  # the wide and the narrow ring both carried aircraft 1
        assert two.stats.dropped_total == 0
        two.follow(None)
        assert two.following is None


def test_listen_wide_off_hears_only_the_followed_aircraft_then_everyone_again(router, swarm):
    cfg = bus_config(router, swarm)
    with SwarmBus(cfg, own_id=1) as one, SwarmBus(cfg, own_id=3) as three, SwarmBus(cfg, own_id=2) as two:
        two.follow(1)
        assert two.wait_until(lambda b: {1, 3} <= b.alive_ids(), 5.0)
        for _ in range(50):  # until both are heard, and aircraft 1 on the narrow subscription too
            one.publish_state(leader(1))
            three.publish_state(leader(3))
            if two.wait_until(lambda b: b.latest(3) is not None and b.followed_heard, 0.1):
                break
        assert two.latest(3) is not None and two.followed_heard

        two.listen_wide(False)
        two.listen_wide(False)  # idempotent
        before = two.latest(3).msg.seq
        for _ in range(10):
            three.publish_state(leader(3))
            last = one.publish_state(leader(1))
        assert two.wait_until(lambda b: b.latest(1).msg.seq == last, 5.0)  # the followed one: heard
        assert two.latest(3).msg.seq == before  # nobody else (the wide subscription is gone)

        two.listen_wide(True)
        for _ in range(50):
            three.publish_state(leader(3))
            if two.wait_until(lambda b: b.latest(3).msg.seq > before, 0.1):
                break
        assert two.latest(3).msg.seq > before
        assert two.stats.dropped_total == 0


def test_publishing_someone_elses_state_or_nan_is_refused_locally(router, swarm):
    with SwarmBus(bus_config(router, swarm), own_id=1) as one, SwarmBus(bus_config(router, swarm)) as observer:
        with pytest.raises(BusError, match="published by aircraft 1"):
            one.publish_state(leader(2))
        with pytest.raises(BusError, match="non_finite"):
            one.publish_state(leader(1, gamma_rad=float("nan")))
        with pytest.raises(BusError, match="without an aircraft id"):
            observer.publish_state(leader(1))


def test_a_second_session_with_the_same_id_is_refused(router, swarm):
    with SwarmBus(bus_config(router, swarm), own_id=4), SwarmBus(bus_config(router, swarm)) as observer:
        assert observer.wait_until(lambda b: 4 in b.alive_ids(), 5.0)  # the router has the token
        with pytest.raises(BusError, match="already present"):
            SwarmBus(bus_config(router, swarm), own_id=4).open()


def test_no_router_is_a_clear_bus_error(swarm):
    from tests.bus.helpers import free_port

    with pytest.raises(BusError, match="cannot join swarm bus"):
        SwarmBus(BusConfig(swarm=swarm, connect=(f"tcp/127.0.0.1:{free_port()}",)), own_id=1).open()


def test_presence_of_a_killed_process_vanishes_and_its_state_is_forgotten(router, swarm):
    agent = spawn(python_cmd("tests.bus.agent_proc", "--bus", router.endpoint, "--swarm", swarm, "--id", "7"))
    try:
        with SwarmBus(bus_config(router, swarm)) as observer:
            events = []
            observer.on_presence(lambda aircraft_id, alive: events.append((aircraft_id, alive)))
            assert observer.wait_until(lambda b: 7 in b.alive_ids() and b.latest(7) is not None, 20.0)

            stop(agent, signal.SIGKILL)

            assert observer.wait_until(lambda b: 7 not in b.alive_ids(), 5.0)
            assert observer.latest(7) is None
            assert events == [(7, True), (7, False)]
    finally:
        stop(agent, signal.SIGKILL)


def test_an_agent_process_exits_cleanly_on_sigterm(router, swarm):
    agent = spawn(python_cmd("tests.bus.agent_proc", "--bus", router.endpoint, "--swarm", swarm, "--id", "8"))
    try:
        with SwarmBus(bus_config(router, swarm)) as observer:
            assert observer.wait_until(lambda b: b.latest(8) is not None, 20.0)
            assert stop(agent, signal.SIGTERM) == 0  # its session closed; nothing hung at exit
            assert observer.wait_until(lambda b: 8 not in b.alive_ids(), 5.0)
    finally:
        stop(agent, signal.SIGKILL)


def test_garbage_and_spoofed_samples_are_counted_and_do_not_disturb_delivery(router, swarm):
    agent = spawn(python_cmd("tests.bus.agent_proc", "--bus", router.endpoint, "--swarm", swarm, "--id", "5"))
    try:
        with (
            SwarmBus(bus_config(router, swarm), own_id=2) as me,
            zenoh.open(session_config(bus_config(router, swarm))) as raw,
        ):
            assert me.wait_until(lambda b: b.latest(5) is not None and b.latest(5).msg.seq > 5, 20.0)
            prefix = f"circumnav/{swarm}"
            nan = msgspec.msgpack.decode(encode(leader(5)))
            nan[6] = float("inf")
            v2 = msgspec.msgpack.decode(encode(leader(5)))
            v2[0] = SCHEMA_VERSION + 1
            nonce = me.latest(5).msg.nonce
            attacks = [
                (f"{prefix}/5/state", b"\xc1\xc1 garbage", DropReason.MALFORMED),
                (f"{prefix}/5/state", b"\x00" * 4096, DropReason.OVERSIZED),
                (f"{prefix}/5/state", msgspec.msgpack.encode(v2), DropReason.VERSION),
                (f"{prefix}/5/state", msgspec.msgpack.encode(nan), DropReason.NON_FINITE),
                (f"{prefix}/5/state", msgspec.msgpack.encode(leader(5, hops=3, seq=2**40)), DropReason.INVALID),
                (f"{prefix}/5/state", encode(leader(6, seq=2**40)), DropReason.SPOOFED),
                (f"{prefix}/2/state", encode(follower(2, seq=2**40)), DropReason.SPOOFED),
                (f"{prefix}/five/state", encode(leader(5, seq=2**40)), DropReason.BAD_KEY),
                (f"{prefix}/5/state", encode(leader(5, seq=1, nonce=nonce)), DropReason.OUT_OF_ORDER),
                (f"{prefix}/5/state", encode(leader(5, seq=2**63 - 1, nonce=nonce)), DropReason.SEQ_JUMP),
                (f"{prefix}/5/state", encode(leader(5, seq=2**40)), DropReason.NEW_SESSION),
            ]
            for _ in range(3):
                for key, payload, _reason in attacks:
                    raw.put(key, payload)
                    me.poll()  # drain often: the narrow ring holds one sample, the wide ring many

            seq_before = me.latest(5).msg.seq
            assert me.wait_until(lambda b: sum(b.stats.dropped.values()) >= 3 * len(attacks) - 6, 5.0)
            assert me.wait_until(lambda b: b.latest(5).msg.seq >= seq_before + 10, 5.0)  # still flowing

            dropped = me.stats.dropped
            for reason in {reason for _key, _payload, reason in attacks}:
                assert dropped.get(reason.value, 0) >= 1, (reason, me.stats)
            last = me.latest(5).msg
            assert last == leader(5, time_s=last.time_s, seq=last.seq, nonce=nonce)
            assert set(me.latest_all()) == {5}
    finally:
        stop(agent, signal.SIGKILL)


def test_presence_resync_after_ring_overflow_gives_the_true_alive_set(router, swarm, monkeypatch):
    import mission.bus.session as session_module

    monkeypatch.setattr(session_module, "PRESENCE_RING", 2)  # so that three tokens overflow it
    cfg = bus_config(router, swarm)
    with SwarmBus(cfg, own_id=1), SwarmBus(cfg, own_id=2), SwarmBus(cfg, own_id=3), SwarmBus(cfg) as observer:
        assert observer.wait_until(lambda b: b.alive_ids() == {1, 2, 3}, 5.0)
        with SwarmBus(cfg, own_id=4), SwarmBus(cfg, own_id=5):
            assert observer.wait_until(lambda b: b.alive_ids() == {1, 2, 3, 4, 5}, 5.0)
        assert observer.wait_until(lambda b: b.alive_ids() == {1, 2, 3}, 5.0)
