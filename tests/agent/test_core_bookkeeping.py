"""AgentCore's per-peer bookkeeping (fresh / stale / left, clock offsets), which runs for every peer
on every tick, and the bus's StateMessage taken as a peer state as it is."""

import pytest

from mission.agent.core import AgentCore, OwnState, PeerState
from mission.bus import StateMessage
from tests.agent.params import agent_params

ORDER = {1: 0, 2: 1, 3: 2}


def follower(stale_s=1.5):
    return AgentCore(agent_params(order=ORDER, stale_s=stale_s, formation_timeout_s=0.0, holddown_s=0.0))


def peer(i, t, seq, x=0.0, role=None, hops=None):
    role = role or ("leader" if i == 1 else "follower")
    hops = 0 if role == "leader" else hops
    return PeerState(i, role, t, x, 10.0 * i, 0.3, 20.0, 0.1, None, hops, 1 if hops is not None else None, seq)


def own(t):
    return OwnState(t, 50.0, 0.0, 1.0, 20.0, 0.0)


def test_a_peer_that_stops_sending_goes_stale_and_is_dropped_with_the_reason():
    core = follower(stale_s=0.5)
    cmd = core.step(own(0.0), {1: peer(1, 0.0, 1)})
    assert cmd.out_neighbour == 1
    t, events = 0.0, []
    for _ in range(20):  # the same seq again and again: nothing new heard from 1
        t += 0.05
        cmd = core.step(own(t), {1: peer(1, 0.0, 1)})
        events += cmd.events
        if cmd.out_neighbour is None:
            break
    assert cmd.out_neighbour is None
    assert t == pytest.approx(0.55, abs=0.051)  # just after 0.5 s without a new seq
    assert any("stale" in e for e in events)


def test_new_seqs_keep_a_peer_fresh_and_the_offset_is_the_least_lag():
    core = follower()
    for k, lag in enumerate([0.30, 0.10, 0.20, 0.15]):
        t = 1.0 + 0.05 * k
        cmd = core.step(own(t), {1: peer(1, t - lag, k + 1)})
    assert cmd.out_neighbour == 1 and cmd.neighbour_seq == 4
    assert core._offset[1] == pytest.approx(0.10)


def test_a_peer_that_left_is_forgotten_and_starts_afresh_when_heard_again():
    core = follower()
    core.step(own(0.0), {1: peer(1, 0.0, 1), 3: peer(3, 0.0, 1, hops=1)})
    assert set(core._seen) == {1, 3}
    cmd = core.step(own(0.05), {1: peer(1, 0.05, 2)})  # 3 left the bus
    assert set(core._seen) == {1} and 3 not in core._offset
    core.step(own(0.10), {1: peer(1, 0.10, 3), 3: peer(3, 0.0, 1, hops=1)})  # back, seq restarted
    assert core._seen[3].seq == 1 and core._seen[3].at_s == 0.10
    assert cmd.out_neighbour == 1


def test_bus_state_messages_steer_exactly_as_peer_states():
    a, b = follower(), follower()
    for k in range(40):
        t = 0.05 * k
        ps = {1: peer(1, t - 0.02, k + 1, x=3.0 * k), 3: peer(3, t - 0.03, k + 1, x=-2.0 * k, hops=1)}
        msgs = {
            i: StateMessage(
                id=p.id,
                role=p.role,
                time_s=p.time_s,
                x_m=p.x_m,
                y_m=p.y_m,
                lat_deg=47.0,
                lon_deg=8.0,
                alt_m=100.0,
                gamma_rad=p.gamma_rad,
                speed_mps=p.speed_mps,
                turn_rate_radps=p.turn_rate_radps,
                out_neighbour=p.out_neighbour,
                hops=p.hops,
                root_leader=p.root_leader,
                seq=p.seq,
            )
            for i, p in ps.items()
        }
        assert a.step(own(t), ps) == b.step(own(t), msgs)


def test_seeded_start_positions_are_the_formation_snapshot_whatever_is_heard_in_flight():
    # Arrange: follower 3 at (0, 0), leaders 1 and 2. At the start 1 is nearer (10 m against 15 m);
    # by the time 1's first state is heard in flight it has flown 20 m away.
    def nearest_follower():
        return AgentCore(
            agent_params(id=3, order={1: 0, 2: 1, 3: 2}, graph="nearest", formation_timeout_s=0.0, holddown_s=0.0)
        )

    def lead(i, x, y):
        return PeerState(i, "leader", 0.3, x, y, 0.0, 20.0, 0.0, None, 0, i, 1)

    heard = {1: lead(1, 30.0, 0.0), 2: lead(2, 0.0, 15.0)}
    at_start = OwnState(0.3, 0.0, 0.0, 1.0, 20.0, 0.0)
    unseeded, seeded = nearest_follower(), nearest_follower()
    seeded.seed_formation({1: (10.0, 0.0), 2: (0.0, 15.0), 3: (0.0, 0.0)})
    # Act
    late = unseeded.step(at_start, heard)
    exchanged = seeded.step(at_start, heard)
    # Assert: in flight the late first state would choose 2; the exchanged start positions choose 1
    assert (late.out_neighbour, exchanged.out_neighbour) == (2, 1)
    with pytest.raises(ValueError, match="after the first step"):
        seeded.seed_formation({1: (0.0, 0.0)})
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match=r"non-finite start position of aircraft \[2\]"):
            nearest_follower().seed_formation({1: (10.0, 0.0), 2: (bad, 15.0)})


def test_a_clock_standing_still_teaches_no_offset():
    # Arrange: the peer's vehicle is held at t = 0 (its state republished before arming) while
    # ours already flies; it arms 0.09 s of our time later, then its stamps run 0.09 s behind ours
    core = follower()
    heard = [(0.0, 0.0), (0.05, 0.0), (0.10, 0.01), (0.15, 0.06), (0.20, 0.11)]
    # Act
    for seq, (t, peer_t) in enumerate(heard, start=1):
        core.step(own(t), {1: peer(1, peer_t, seq)})
    # Assert: the offset is the running clock's, not the 0 of the stamps that stood still
    assert core._offset[1] == pytest.approx(0.09)


def _phased_run(late_tick=None, relay_times=True, ticks=90):
    """Follower 2 behind leader 1 whose telemetry is sampled 40 ms before ours (another phase), its
    clock 7 s behind ours. Wall = vehicle time (rate 1). Our tick k takes in our sample 0.5 ms after
    it came, except ``late_tick``: 13 ms, when the leader's next state has already been relayed.
    Returns the demand of every tick, and the core."""
    from types import SimpleNamespace

    from mission.agent.runner import heard_own_times

    offset, phase, period = 7.0, 0.04, 0.05
    core = follower()
    demands = []
    for k in range(ticks):
        sampled = k * period + phase  # wall time of our sample k
        read = sampled + (0.013 if k == late_tick else 0.0005)
        j = int((read - 0.001) // period)  # the leader's latest state relayed (1 ms after it was sampled)
        nb = PeerState(1, "leader", j * period, 30.0 * j * period, 0.0, 0.0, 30.0, 0.0, None, 0, 1, j + 1)
        heard = heard_own_times({1: SimpleNamespace(relayed_utc=j * period + 0.001)}, sampled + offset, read, 1.0)
        cmd = core.step(OwnState(sampled + offset, 0.0, 60.0, 0.0, 30.0, 0.0), {1: nb}, heard if relay_times else None)
        demands.append(cmd.u_demand)
    return demands, core


def test_with_relay_times_a_late_tick_under_another_phase_leaves_the_neighbours_clock_offset_alone():
    on_time, core = _phased_run()
    late, late_core = _phased_run(late_tick=60)
    # The offset is the truth (7 s) plus the leader's 1 ms to its router less our 0.5 ms of reading,
    # before and after the late tick (one sample 12.5 ms off in a window of 41).
    assert core._clock_offset(1, 0.0) == pytest.approx(7.0005, abs=1e-9)
    assert late_core._clock_offset(1, 0.0) == pytest.approx(7.0005, abs=1e-9)
    assert late[61:] == pytest.approx(on_time[61:], abs=1e-12)  # nothing of it stays


def test_without_relay_times_one_late_tick_under_another_phase_moves_the_offset_for_good():
    # The stamp-only estimate (the fallback, e.g. peer-to-peer sessions without a router): why the
    # relay times are there. Its least lag is 40 ms off (the phase) and one late tick moves it 50 ms.
    on_time, core = _phased_run(relay_times=False)
    late, late_core = _phased_run(late_tick=60, relay_times=False)
    assert core._clock_offset(1, 0.0) == pytest.approx(7.04, abs=1e-9)
    assert late_core._clock_offset(1, 0.0) == pytest.approx(6.99, abs=1e-9)
    assert max(abs(a - b) for a, b in zip(late[61:], on_time[61:])) > 1e-3


def test_relay_times_far_from_what_the_stamps_allow_are_not_trusted():
    # A router's clock 2 s off (NTP down between hosts): its relay times say the neighbour's states
    # are 2 s older than they are. The least-lag estimate (40 ms off here: the phase) is used instead.
    from types import SimpleNamespace

    from mission.agent.runner import heard_own_times

    core = follower()
    for k in range(60):
        sampled = k * 0.05 + 0.04
        nb = PeerState(1, "leader", k * 0.05, 0.0, 0.0, 0.0, 30.0, 0.0, None, 0, 1, k + 1)
        relayed = SimpleNamespace(relayed_utc=k * 0.05 + 0.001 - 2.0)
        core.step(
            OwnState(sampled + 7.0, 0.0, 60.0, 0.0, 30.0, 0.0),
            {1: nb},
            heard_own_times({1: relayed}, sampled + 7.0, sampled + 0.0005, 1.0),
        )
    assert core._clock_offset(1, 0.0) == pytest.approx(7.04, abs=1e-9)
