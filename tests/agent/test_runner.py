"""AgentRunner's I/O loop against stand-ins: a ``VehicleLink`` autospec and a small fake bus.

The link replays a scripted telemetry sequence (vehicle time stamps), the bus hands out a fixed
set of peers and records what is published; the runner must turn each due sample into exactly
one tick (setpoint, state message, log line) and count skipped and late ticks (docs/ARCHITECTURE.md#time).
"""

import dataclasses
import json
import math
import threading
from unittest.mock import create_autospec

import pytest

from mission.agent.core import AgentCore, params_from_plan
from mission.agent.course_hold import MAX_COURSE_ERROR_RAD
from mission.agent.flightlog import FlightLog, read_flight_log
from mission.agent.runner import AgentRunner
from mission.bus import StateMessage, SwarmBus
from mission.bus.inbox import BusStats, Heard
from mission.errors import LinkLost, LinkTimeout
from mission.guidance.wind import wind_vector_enu
from mission.link.base import VehicleLink, VehicleState
from mission.plan import build_plan
from mission.scenario import load_scenario
from tests.agent.params import agent_params, leader_params
from tests.conftest import CONFIG
from vehicles.limits import bank_from_turn_rate

RATE_HZ = 20.0
SPEED = 20.0


def _state(t, x=0.0, y=-50.0, gamma=0.0, mode="GUIDED", armed=True, heartbeat_seq=1):
    return VehicleState(
        time_s=t,
        position_enu_m=(x, y, 100.0),
        velocity_enu_mps=(SPEED, 0.0, 0.0),
        lat_deg=47.0,
        lon_deg=8.0,
        alt_m=100.0,
        gamma_rad=gamma,
        course_rad=gamma,
        bank_rad=0.0,
        turn_rate_radps=0.0,
        airspeed_mps=SPEED,
        groundspeed_mps=SPEED,
        mode=mode,
        armed=armed,
        heartbeat_seq=heartbeat_seq,
    )


def FakeBus(peers=()):
    """A SwarmBus autospec (the real signatures) that hands out ``peers`` and records what the
    runner publishes (``.published``) and follows (``.followed``)."""
    bus = create_autospec(SwarmBus, instance=True)
    heard = {m.id: Heard(m, 0.0) for m in peers}
    bus.published = []
    bus.followed = []
    bus.stats = BusStats(received=0, accepted=0, duplicates=0, dropped={}, ring_full=0)
    bus.latest_all.side_effect = lambda: dict(heard)
    bus.follow.side_effect = bus.followed.append
    bus.publish_state.side_effect = lambda msg: bus.published.append(msg) or len(bus.published)
    return bus


def _scripted_link(samples, stop, newer=None, lost_after_timeouts=None):
    """A VehicleLink autospec whose ``wait_state`` replays ``samples`` (a VehicleState, or
    ``LinkTimeout`` for a silent period), then sets ``stop``. ``newer``: the sample
    ``state()`` returns after a setpoint (a 'late' tick when it is newer)."""
    link = create_autospec(VehicleLink, instance=True)
    script = iter(samples)
    timeouts = [0]

    def wait_state(newer_than_s=None, timeout_s=1.0):
        item = next(script, None)
        if item is None:
            stop.set()
            raise LinkTimeout("script done")
        if item is LinkTimeout:
            timeouts[0] += 1
            raise LinkTimeout("silent")
        assert newer_than_s is None or item.time_s > newer_than_s
        current[0] = item
        return item

    def check():
        if lost_after_timeouts is not None and timeouts[0] >= lost_after_timeouts:
            raise LinkLost("no heartbeat")

    current = [None]
    link.heartbeat_count = 0  # heartbeats heard before the run: every sample's mode is confirmed
    link.statustexts_since.return_value = ([], 0)  # the vehicle says nothing
    link.wait_state.side_effect = wait_state
    link.check.side_effect = check
    # Before the first sample nothing has arrived (the runner asks as its loop begins).
    link.state.side_effect = lambda: newer if newer is not None and current[0] is not None else current[0]
    return link


def _leader_core():
    return AgentCore(leader_params(rate_hz=RATE_HZ))


def _records(path):
    lines = [json.loads(s) for s in path.read_text().splitlines()]
    return [r for r in lines if "u_cmd" in r], [r for r in lines if "event" in r]


def test_one_tick_per_control_period_with_setpoint_message_and_log(tmp_path):
    # Telemetry at twice the control rate: every other sample is between ticks.
    samples = [_state(k * 0.025, x=0.5 * k) for k in range(40)]
    stop = threading.Event()
    link = _scripted_link(samples, stop)
    bus = FakeBus()
    core = _leader_core()
    runner = AgentRunner(core, link, bus, FlightLog(tmp_path / "a.jsonl", {"id": 1}), SPEED)

    stats = runner.run(stop, max_wall_s=30.0)
    runner.log.close()

    assert stats.ticks == 20 and stats.missed == 0 and stats.met_fraction == 1.0
    assert link.send_bank.call_count == 20
    assert len(bus.published) == 20 and bus.poll.call_count == 20
    ticks, _ = _records(tmp_path / "a.jsonl")
    assert [r["t"] for r in ticks] == pytest.approx([k * 0.05 for k in range(20)])
    for rec, call, msg in zip(ticks, link.send_bank.call_args_list, bus.published):
        # The setpoint sent is the logged command's coordinated bank, and the state message
        # carries the own sample it was computed from.
        assert call.args[0] == pytest.approx(bank_from_turn_rate(rec["u_cmd"], SPEED))
        assert msg.id == 1 and msg.role == "leader" and msg.time_s == rec["t"] and msg.x_m == rec["x"]
        assert msg.hops == 0 and msg.root_leader == 1
    assert runner.last_time_s == samples[-1].time_s


def test_gaps_count_as_skipped_and_a_newer_sample_makes_a_tick_late(tmp_path):
    # Ticks 0, 1, then nothing until tick 5: ticks 2-4 were skipped.
    samples = [_state(0.0), _state(0.05), _state(0.25), _state(0.30)]
    stop = threading.Event()
    link = _scripted_link(samples, stop)
    runner = AgentRunner(_leader_core(), link, FakeBus(), FlightLog(tmp_path / "a.jsonl", {}), SPEED)
    stats = runner.run(stop, max_wall_s=30.0)
    assert (stats.ticks, stats.skipped, stats.late, stats.missed) == (4, 3, 0, 3)

    # A sample newer than the one a tick used had already arrived when its setpoint went out.
    stop = threading.Event()
    link = _scripted_link([_state(0.0), _state(0.05)], stop, newer=_state(9.0))
    runner = AgentRunner(_leader_core(), link, FakeBus(), FlightLog(tmp_path / "b.jsonl", {}), SPEED)
    stats = runner.run(stop, max_wall_s=30.0)
    assert (stats.ticks, stats.late, stats.missed) == (2, 2, 2)


def test_silence_checks_the_link_and_a_lost_link_is_retried_not_fatal(tmp_path):
    # A lost vehicle (issue 10): the agent keeps its link, says so, and flies on when it is back.
    stop = threading.Event()
    link = _scripted_link([_state(0.0), LinkTimeout, LinkTimeout, _state(0.05)], stop, lost_after_timeouts=2)
    log = FlightLog(tmp_path / "a.jsonl", {})
    runner = AgentRunner(_leader_core(), link, FakeBus(), log, SPEED)
    runner.run(stop, max_wall_s=30.0)
    log.close()
    _, _, events = read_flight_log(tmp_path / "a.jsonl")
    texts = [e["event"] for e in events]
    assert link.check.call_count >= 2  # once per silent wait
    assert runner.stats.ticks == 2
    assert texts[0].startswith("vehicle link lost: no heartbeat; retrying")
    assert texts[1].startswith("vehicle link back after")


def test_follower_follows_the_neighbour_it_chose_and_steers_on_it(tmp_path):
    leader_msg = StateMessage(
        id=1,
        role="leader",
        time_s=0.0,
        x_m=0.0,
        y_m=50.0,
        lat_deg=47.0,
        lon_deg=8.0,
        alt_m=100.0,
        gamma_rad=0.0,
        speed_mps=SPEED,
        turn_rate_radps=0.0,
        out_neighbour=None,
        hops=0,
        root_leader=1,
        seq=1,
    )
    core = AgentCore(agent_params(rate_hz=RATE_HZ))
    stop = threading.Event()
    # Own aircraft at (0, -50) heading east; the leader due north of it, also heading east.
    link = _scripted_link([_state(k * 0.05) for k in range(5)], stop)
    bus = FakeBus([leader_msg])
    runner = AgentRunner(core, link, bus, FlightLog(tmp_path / "f.jsonl", {}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()

    assert bus.followed[-1] == 1
    assert all(m.out_neighbour == 1 and m.hops == 1 and m.root_leader == 1 for m in bus.published[1:])
    # It heard everyone until the out-neighbour's own subscription delivered (the mock's
    # followed_heard is truthy from the start), then only the out-neighbour.
    assert [c.args[0] for c in bus.listen_wide.call_args_list] == [False] * 5
    ticks, events = _records(tmp_path / "f.jsonl")
    assert any("out-neighbour 1" in e["event"] for e in events)
    # Bearing to the leader ~+90 deg off the nose (it is extrapolated 1 m east at t = 0.05 s),
    # headings equal: u = C2*sin(e2) just under the left limit 1, a left turn, so a negative
    # (left-wing-down) bank.
    assert 0.99 < ticks[1]["u_cmd"] <= 1.0
    assert link.send_bank.call_args.args[0] < 0


def test_out_of_guided_no_setpoint_goes_out_and_disarmed_ends_the_run(tmp_path):
    # The pilot wins (docs/guides/safety.md): RTL by someone else stops the setpoints but not the ticks; back
    # in GUIDED they resume; disarmed ends the loop with its reason.
    modes = ["GUIDED", "RTL", "RTL", "GUIDED"]
    samples = [_state(k * 0.05, mode=m) for k, m in enumerate(modes)] + [_state(0.2, armed=False)]
    stop = threading.Event()
    link = _scripted_link(samples + [_state(0.25)], stop)
    bus = FakeBus()
    runner = AgentRunner(_leader_core(), link, bus, FlightLog(tmp_path / "a.jsonl", {}), SPEED)
    stats = runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    assert stats.ticks == 5 and link.send_bank.call_count == 2  # ticks 0 and 3 steered
    assert [m.pilot_override for m in bus.published] == [False, True, True, False, False]
    assert runner.stop_reason is not None and "disarmed" in runner.stop_reason
    assert not stop.is_set()  # it ended on its own, before the script ran out


def test_a_follower_hears_everyone_until_its_out_neighbour_is_heard_on_its_own_and_a_leader_no_one(tmp_path):
    leader_msg = StateMessage(
        id=1, role="leader", time_s=0.0, x_m=0.0, y_m=0.0, lat_deg=47.0, lon_deg=8.0, alt_m=100.0, gamma_rad=0.0,
        speed_mps=SPEED, turn_rate_radps=0.0, out_neighbour=None, hops=0, root_leader=1, seq=1,
    )  # fmt: skip
    core = AgentCore(agent_params(rate_hz=RATE_HZ))
    stop = threading.Event()
    link = _scripted_link([_state(k * 0.05) for k in range(5)], stop)
    bus = FakeBus([leader_msg])

    def follow(j):  # the narrow subscription delivers from the third tick on
        bus.followed.append(j)
        bus.followed_heard = len(bus.followed) >= 3

    bus.follow.side_effect = follow
    runner = AgentRunner(core, link, bus, FlightLog(tmp_path / "f.jsonl", {}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    assert bus.followed == [1] * 5
    assert [c.args[0] for c in bus.listen_wide.call_args_list] == [True, True, False, False, False]

    stop = threading.Event()
    bus = FakeBus()
    runner = AgentRunner(_leader_core(), _scripted_link([_state(k * 0.05) for k in range(3)], stop), bus,
                         FlightLog(tmp_path / "l.jsonl", {}), SPEED)  # fmt: skip
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    assert [c.args[0] for c in bus.listen_wide.call_args_list] == [False] * 3


def test_the_first_tick_is_on_a_sample_taken_in_after_the_loop_began(tmp_path):
    # Arrange: a link holding a sample from before the loop (taken in while the agent armed and set
    # speed and altitude), and samples 0.1 s of vehicle time later; waiting, it gives the first
    # sample newer than asked, as a real link does
    stop = threading.Event()
    held, fresh = _state(0.0), [_state(0.1 + k * 0.05) for k in range(6)]
    link = _scripted_link([], stop)
    current = [held]

    def wait_state(newer_than_s=None, timeout_s=1.0):
        for st in [current[0], *fresh]:
            if newer_than_s is None or st.time_s > newer_than_s:
                current[0] = st
                return st
        stop.set()
        raise LinkTimeout("script done")

    link.wait_state.side_effect = wait_state
    link.state.side_effect = lambda: current[0]
    runner = AgentRunner(_leader_core(), link, FakeBus(), FlightLog(tmp_path / "h.jsonl", {}), SPEED)
    # Act
    stats = runner.run(stop)
    # Assert: no tick on the held sample, so none skipped after it
    ticks, _ = _records(tmp_path / "h.jsonl")
    assert [round(r["t"], 2) for r in ticks] == [0.1, 0.15, 0.2, 0.25, 0.3, 0.35]
    assert stats.skipped == 0 and stats.missed == 0


def test_a_follower_waiting_on_its_tree_edge_hears_it_alone_until_the_wait_is_over(tmp_path):
    # Leader 1 at (0, 50), followers 3 at (0, -40) and we (2) at (0, -50): the snapshot's tree is
    # 3 -> 1, 2 -> 3. Aircraft 3 never gets a path (hops None): we wait on it, hearing it alone,
    # for 0.1 s + 2 levels x 0.05 s, then choose among everyone heard (the leader, at once).
    def msg(i, role, y, hops):
        return StateMessage(
            id=i, role=role, time_s=0.0, x_m=0.0, y_m=y, lat_deg=47.0, lon_deg=8.0, alt_m=100.0, gamma_rad=0.0,
            speed_mps=SPEED, turn_rate_radps=0.0, out_neighbour=None, hops=hops, root_leader=None, seq=1,
        )  # fmt: skip

    params = agent_params(
        rate_hz=RATE_HZ, order={1: 0, 2: 1, 3: 2}, leaders=frozenset({1}), order_timeout_s=0.1, tree_level_s=0.05
    )
    core = AgentCore(params)
    core.seed_formation({1: (0.0, 50.0), 2: (0.0, -50.0), 3: (0.0, -40.0)})
    assert (core.tree_edge, core.waiting_on) == (3, 3)
    stop = threading.Event()
    link = _scripted_link([_state(k * 0.05) for k in range(8)], stop)
    bus = FakeBus([msg(1, "leader", 50.0, 0), msg(3, "follower", -40.0, None)])  # followed_heard: truthy
    runner = AgentRunner(core, link, bus, FlightLog(tmp_path / "f.jsonl", {}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    wide = [c.args[0] for c in bus.listen_wide.call_args_list]
    # ticks 0-3 (t < 0.2 s): 3 alone; tick 4: the wait is over, the leader chosen and heard alone
    assert bus.followed[:4] == [3] * 4 and wide[:4] == [False] * 4
    assert bus.followed[4:] == [1] * 4 and wide[4:] == [False] * 4
    _, events = _records(tmp_path / "f.jsonl")
    assert any("out-neighbour 1" in e["event"] and "order wait timed out" in e["event"] for e in events)


def _on_orbit_in_wind(core, seconds=3.0, swing_at_s=1.5, swing_rad=0.1):
    """Leader 1 of config/wind.toml on its orbit at its ground speed in the 6.5 m/s wind, its GPS
    course turning at the orbit rate, plus a gust's swing of the course at ``swing_at_s``."""
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    r = plan.vehicle(1).orbit_radius
    v = core.p.wind.ground_speed_mps
    we, wn = wind_vector_enu(6.5, 250.0)
    out = []
    for k in range(int(round(seconds * RATE_HZ))):
        t = k / RATE_HZ
        th = v * t / r  # counter-clockwise (orbit direction +1)
        course = th + math.pi / 2 + (swing_rad if t >= swing_at_s - 1e-9 else 0.0)
        ge, gn = v * math.cos(course), v * math.sin(course)
        ae, an = ge - we, gn - wn
        out.append(
            dataclasses.replace(
                _state(t, x=r * math.cos(th), y=r * math.sin(th), gamma=math.atan2(an, ae)),
                course_rad=course, velocity_enu_mps=(ge, gn, 0.0), airspeed_mps=math.hypot(ae, an),
                groundspeed_mps=v, turn_rate_radps=v / r,
            )
        )  # fmt: skip
    return out


def test_the_log_records_the_course_hold_error_in_wind_and_null_in_still_air(tmp_path):
    plan = build_plan(load_scenario(CONFIG / "wind.toml"))
    assert plan.vehicle(1).orbit_direction == 1
    core = AgentCore(params_from_plan(plan, 1))
    samples = _on_orbit_in_wind(core)
    stop = threading.Event()
    runner = AgentRunner(core, _scripted_link(samples, stop), FakeBus(), FlightLog(tmp_path / "w.jsonl", {}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    ticks, _ = _records(tmp_path / "w.jsonl")
    assert len(ticks) == len(samples)
    before = [r["ce"] for r in ticks if r["t"] < 1.5 - 1e-9]
    after = [r["ce"] for r in ticks if r["t"] >= 1.5 - 1e-9]
    # Flying what it is told (the orbit rate): no error; the gust's swing: the swing, at once. The
    # scripted course then ignores the hold's correction, which the estimate counts as more error.
    assert max(abs(e) for e in before) < 1e-6
    assert after[0] == pytest.approx(0.1, abs=1e-3)
    assert all(0.1 - 1e-3 <= e <= MAX_COURSE_ERROR_RAD for e in after)

    stop = threading.Event()
    link = _scripted_link([_state(k * 0.05, x=0.5 * k) for k in range(10)], stop)
    runner = AgentRunner(_leader_core(), link, FakeBus(), FlightLog(tmp_path / "s.jsonl", {}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    ticks, _ = _records(tmp_path / "s.jsonl")
    assert len(ticks) == 10 and all("ce" in r and r["ce"] is None for r in ticks)  # no [wind]: null
