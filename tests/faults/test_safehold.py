"""Safe reactions of the agent's core: a follower that loses its out-neighbour (and has no valid
new one) holds an orbit, never flies wings-level, and rejoins when a neighbour is back."""

from hypothesis import given
from hypothesis import strategies as st

from mission.agent.core import AgentCore, OwnState, PeerState
from mission.agent.safehold import SafeHold, hold_turn_rate
from tests.agent.params import agent_params

RATE = 20.0


@given(lo=st.floats(-10, -1e-3), hi=st.floats(1e-3, 10))
def test_hold_rate_is_inside_the_limits_on_the_side_with_more_authority(lo, hi):
    u = hold_turn_rate(lo, hi)
    assert lo < u < hi and u != 0.0
    assert (u > 0) == (hi >= -lo)


def test_hold_tracker_reports_start_and_end_once():
    hold = SafeHold()
    assert hold.update(1.0, True, "x")[0].startswith("safe hold: orbiting in place")
    assert hold.update(1.05, True, "x") == []
    assert hold.update(2.0, False, "out-neighbour 3")[0].startswith("safe hold ended after 1.00 s")


def test_hold_tracker_hands_over_once_after_its_timeout_and_takes_back_on_rejoin():
    hold = SafeHold(timeout_s=30.0)
    hold.update(10.0, True, "x")
    assert hold.update(39.9, True, "x") == [] and not hold.handed_over
    assert "handing over to the autopilot" in hold.update(40.0, True, "x")[0] and hold.handed_over
    assert hold.update(41.0, True, "x") == []
    assert (
        hold.update(45.0, False, "out-neighbour 3")[0].endswith("(setpoints resume while the vehicle is in GUIDED)")
        and not hold.handed_over
    )


def _core(**kw):
    return AgentCore(agent_params(u_min=-0.4, u_max=0.2, rate_hz=RATE, stale_s=1.5, formation_timeout_s=0.5, **kw))


def _leader(t, seq):
    return PeerState(1, "leader", t, 100.0, 0.0, 1.0, 20.0, 0.1, None, 0, 1, seq)


def test_follower_orbits_when_its_neighbour_goes_and_rejoins_when_it_is_back():
    core, seq = _core(), 0
    cmds = []
    for k in range(int(20 * RATE)):
        t = k / RATE
        own = OwnState(t, 0.0, 0.0, 0.0, 20.0, 0.0)
        gone = 5.0 <= t < 12.0  # the leader's bus is cut off for 7 s
        if not gone:
            seq += 1
        peers = {} if gone else {1: _leader(t, seq)}
        cmds.append(core.step(own, peers))
    during = [c for c in cmds if 5.5 <= c.time_s < 12.0]
    events = [e for c in cmds for e in c.events]
    # Assert: committed before, held the orbit (never 0 = wings level) while alone, rejoined after.
    assert cmds[int(4 * RATE)].out_neighbour == 1
    assert during and all(c.out_neighbour is None and c.u_cmd == hold_turn_rate(-0.4, 0.2) for c in during)
    assert any(e.startswith("safe hold: orbiting in place") for e in events)
    assert any(e.startswith("safe hold ended") for e in events)
    assert cmds[-1].out_neighbour == 1 and cmds[-1].u_cmd != hold_turn_rate(-0.4, 0.2)


def test_long_hold_stops_the_setpoints_and_a_neighbour_back_restores_them():
    # Alone from 5 s to 30 s with a 10 s hold timeout: steering from 5 to 15 s (the orbit), none
    # after (the vehicle's failsafe flies it), steering again on the first tick the leader is back.
    core, seq, cmds = _core(hold_timeout_s=10.0), 0, []
    for k in range(int(35 * RATE)):
        t = k / RATE
        gone = 5.0 <= t < 30.0
        seq += not gone
        cmds.append(core.step(OwnState(t, 0.0, 0.0, 0.0, 20.0, 0.0), {} if gone else {1: _leader(t, seq)}))
    steer = {round(c.time_s, 3): c.steer for c in cmds}
    assert all(v for t, v in steer.items() if t < 14.99)
    assert not any(v for t, v in steer.items() if 15.0 <= t < 30.0)
    assert all(v for t, v in steer.items() if t >= 30.0) and cmds[-1].out_neighbour == 1
