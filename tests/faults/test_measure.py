"""What the summary says about a fault, from synthetic flight logs: the faulted aircraft counts as
rejoined when it flew with the swarm at the end of the flight, not in the ticks it logged while
the run broke up (its neighbour's agent exited first and it logged a safe hold on the way out)."""

import numpy as np
import pytest

from mission.faults.measure import flight_end_wall, measure_faults
from mission.report.summary import Track

DT = 0.05
RADIUS = {1: 20.0, 2: 25.0, 3: 30.0}
RATE = -0.8


def _track(i, t_end, outs, roots, events):
    t = np.arange(0.0, t_end + 1e-9, DT)
    phase = RATE * t
    return Track(
        id=i,
        t=t,
        wall=t.copy(),  # time scale 1, one machine: wall == vehicle time
        x=RADIUS[i] * np.cos(phase),
        y=RADIUS[i] * np.sin(phase),
        u=np.full(t.size, RATE),
        sat=np.zeros(t.size, bool),
        out=outs(t[-1]),
        root=roots(t[-1]),
        events=events,
        late=0,
        skipped=0,
        ticks=t.size,
        outs=[outs(s) for s in t],
        roots=[roots(s) for s in t],
    )


def _swarm(follower_back_after_heal: bool):
    stopped = [{"t": 60.0, "event": "stopped"}]
    leader = _track(1, 60.0, lambda s: None, lambda s: 1, stopped)

    def out(s):
        if 10.0 <= s < 20.0 or s > 60.0:  # partitioned; and the leader's agent gone at the end
            return None
        return 1 if follower_back_after_heal or s < 10.0 else None

    events = [{"t": 10.5, "event": "safe hold: orbiting in place"}, {"t": 60.1, "event": "stopped"}]
    follower = _track(2, 60.1, out, lambda s: None if out(s) is None else 1, events)
    return {1: leader, 2: follower}


def _measure(tracks):
    rows = [{"id": i, "radius_expected": RADIUS[i], "turn_rate_expected": RATE} for i in sorted(tracks)]
    rec = {"id": 2, "action": "partition", "at": 10.0, "duration": 10.0, "injected_wall": 10.0, "ended_wall": 20.0}
    return measure_faults([rec], tracks, rows, (0.0, 0.0), {1: "leader", 2: "follower"}, 1.0)[0]


def test_flight_ends_with_the_first_aircraft_to_stop():
    assert flight_end_wall(_swarm(True), lost={}) == 60.0


def test_follower_that_flew_with_the_swarm_to_the_end_rejoined():
    f = _measure(_swarm(True))
    assert f["rejoined"] and f["rejoined_after_s"] <= DT + 1e-9, f
    assert f["loiter_after_s"] == 0.5
    assert f["reconverged_after_s"] is not None, f


def test_follower_still_alone_at_the_end_did_not_rejoin():
    f = _measure(_swarm(False))
    assert not f["rejoined"] and f["rejoined_after_s"] is None, f


def _restart_of_two(in_neighbour_events):
    """Aircraft 2's router restarts at 10 s for 1 s; aircraft 3 followed 2 when it did."""
    stopped = [{"t": 60.0, "event": "stopped"}]
    tracks = {
        1: _track(1, 60.0, lambda s: None, lambda s: 1, stopped),
        2: _track(2, 60.0, lambda s: 1, lambda s: 1, stopped),
        3: _track(3, 60.2, lambda s: 2, lambda s: 1, [*in_neighbour_events, {"t": 60.2, "event": "stopped"}]),
    }
    rows = [{"id": i, "radius_expected": RADIUS[i], "turn_rate_expected": RATE} for i in sorted(tracks)]
    rec = {"id": 2, "action": "restart-router", "at": 10.0, "injected_wall": 10.0, "ended_wall": 11.0}
    roles = {1: "leader", 2: "follower", 3: "follower"}
    return measure_faults([rec], tracks, rows, (0.0, 0.0), roles, 1.0)[0]


DROP = {"t": 11.0, "event": "dropped out-neighbour 2: left the bus"}


@pytest.mark.parametrize(
    "events, after",
    [
        ([], 0.0),  # the restart was over before it noticed: nothing to re-select
        ([DROP, {"t": 11.3, "event": "out-neighbour 1: nearest"}], 1.3),
        ([DROP, {"t": 11.5, "event": "out-neighbour 2: nearest"}], 1.5),  # back in time: 2 again is right
        ([DROP, {"t": 11.05, "event": "no out-neighbour yet: hold-down"}], None),  # never committed again
        ([{"t": 60.1, "event": "dropped out-neighbour 2: left the bus"}], 0.0),  # the run breaking up
    ],
)
def test_in_neighbour_reselection_counts_from_its_drop_to_its_next_commit(events, after):
    f = _restart_of_two(events)
    assert f["in_neighbours"] == [3]
    assert f["reselected_after_s"] == (None if after is None else pytest.approx(after)), f
