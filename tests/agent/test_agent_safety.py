"""Agent-side safety with real processes on 127.0.0.1 (docs/guides/safety.md): the pilot wins, a disarm stops
the agent, a second agent for one aircraft is refused before it sends anything."""

from __future__ import annotations

import os
import signal

import pytest
from pymavlink import mavutil

from mission.agent.flightlog import read_flight_log
from tests.bus.helpers import read_line
from tests.waiting import wait_for
from vehicles.mavlink_profile import COMPANION_COMPONENT, MODES

from .stack import Stack

pytestmark = [pytest.mark.integration]
GUIDED, LOITER = MODES["GUIDED"], MODES["LOITER"]


@pytest.fixture
def stack(tmp_path):
    s = Stack(tmp_path)
    yield s
    s.close()


def agent_tlog(path):
    """(direction, message) of an agent's .tlog in order: 'out' = sent by the agent."""
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    out = []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() == "BAD_DATA":
            continue
        out.append(("out" if msg.get_srcComponent() == COMPANION_COMPONENT else "in", msg))
    return out


def test_pilot_override_is_not_undone_and_a_disarm_stops_the_agent(stack, tmp_path):
    stack.start_vehicle()
    agent = stack.start_agent()
    stack.wait_agent_flying(agent)
    gcs = stack.gcs()
    gcs.wait_heartbeat(lambda hb: hb.custom_mode == GUIDED, timeout_s=10.0)
    assert stack.state().pilot_override is False

    gcs.set_mode("LOITER")  # the pilot takes over
    wait_for(lambda: stack.state().pilot_override, 10.0, "pilot_override in the agent's state")
    # For 8 vehicle seconds (well past the 3 s setpoint timeout) the vehicle stays where the pilot put it.
    t0 = gcs.wait_state().time_s
    t = t0
    while t < t0 + 8.0:
        st = gcs.wait_state(newer_than_s=t, timeout_s=3.0)
        assert st.mode == "LOITER", st.mode
        t = st.time_s
    assert stack.state().pilot_override is True and agent.poll() is None

    gcs.set_mode("GUIDED")  # handed back: the agent steers again
    wait_for(lambda: not stack.state().pilot_override, 10.0, "pilot_override cleared")
    gcs.disarm(force=True)
    assert agent.wait(20.0) == 0
    assert "disarmed" in agent.stderr.read()

    _, _, events = read_flight_log(tmp_path / "agent" / "agent-1-1.jsonl")
    texts = [e["event"] for e in events]
    assert any(t.startswith("pilot override: vehicle switched to LOITER") for t in texts), texts
    assert any(t.startswith("pilot override ended") for t in texts), texts
    assert any("disarmed" in t for t in texts), texts
    # The vehicle's own words are in the agent's log too (here: it took our setpoints again).
    back_at = next(e["t"] for e in events if e["event"].startswith("pilot override ended"))
    assert any(e["event"] == "vehicle says: GUIDED: external attitude control" and e["t"] >= back_at for e in events)

    # From the agent's own .tlog: after the first LOITER heartbeat it never asked for a mode, and
    # it sent (almost) no setpoints until the vehicle was in GUIDED again.
    tlog = agent_tlog(tmp_path / "agent" / "agent-1-1.tlog")
    first_loiter = next(
        k for k, (d, m) in enumerate(tlog) if d == "in" and m.get_type() == "HEARTBEAT" and m.custom_mode == LOITER
    )
    back = next(
        k
        for k, (d, m) in enumerate(tlog)
        if k > first_loiter and d == "in" and m.get_type() == "HEARTBEAT" and m.custom_mode == GUIDED
    )
    after = [m for d, m in tlog[first_loiter:] if d == "out"]
    commands = [m for m in after if m.get_type() in ("SET_MODE", "COMMAND_LONG", "COMMAND_INT")]
    # Only the DO_REPOSITION that sets its GUIDED target again (entering GUIDED reset it), once
    # back in GUIDED: never a mode.
    assert [m.command for m in commands] == [mavutil.mavlink.MAV_CMD_DO_REPOSITION], commands
    assert next(k for k, (_d, m) in enumerate(tlog) if m is commands[0]) > back
    during = [m for d, m in tlog[first_loiter:back] if d == "out" and m.get_type() == "SET_ATTITUDE_TARGET"]
    resumed = [m for d, m in tlog[back:] if d == "out" and m.get_type() == "SET_ATTITUDE_TARGET"]
    assert len(during) <= 2, len(during)  # a tick whose sample predates the heartbeat
    assert len(resumed) >= 5


def test_second_agent_for_the_same_aircraft_is_refused_before_any_command(stack, tmp_path):
    stack.start_vehicle()
    first = stack.start_agent()
    stack.wait_agent_flying(first)
    gcs = stack.gcs()
    # The second agent talks to the vehicle's other link, so anything it sent would reach it.
    second = stack.start_agent(link=1, log_dir="second")
    assert second.wait(60.0) != 0
    err = second.stderr.read()
    assert "already has an agent" in err and "nothing was sent" in err and "Traceback" not in err
    assert not list((tmp_path / "second").glob("agent-1-*.tlog"))  # it never opened the vehicle link
    assert first.poll() is None
    hb = gcs.wait_heartbeat(timeout_s=5.0)
    assert hb.custom_mode == GUIDED


def test_second_agent_on_another_bus_is_refused_by_the_vehicles_steering_owner(stack, tmp_path):
    stack.start_vehicle()
    first = stack.start_agent()
    stack.wait_agent_flying(first)
    gcs = stack.gcs()
    # Another swarm name: the bus cannot see the first agent, the vehicle's CN_STEER_OWNER can.
    second = stack.start_agent(link=1, log_dir="second", swarm=stack.swarm + "b")
    assert second.wait(60.0) != 0
    err = second.stderr.read()
    assert "being steered by system 1 component 191" in err and "Traceback" not in err, err
    sent = [m.get_type() for d, m in agent_tlog(tmp_path / "second" / "agent-1-1.tlog") if d == "out"]
    assert sent and not set(sent) & {"COMMAND_LONG", "COMMAND_INT", "SET_MODE", "SET_ATTITUDE_TARGET", "PARAM_SET"}
    assert first.poll() is None
    assert gcs.wait_heartbeat(timeout_s=5.0).custom_mode == GUIDED


def _line_with(stream, text: str, max_lines: int):
    """The first line of ``stream`` holding ``text`` (None if it ends or goes quiet first), and all read."""
    lines = []
    for _ in range(max_lines):
        line = read_line(stream, 60.0)
        lines.append(line)
        if not line or text in line:
            return line or None, lines
    return None, lines


def test_a_restart_while_its_own_ids_still_own_the_steering_waits_for_that_to_end(stack, tmp_path):
    """A killed agent owns the vehicle's steering for 3 s (vehicle time) after its last setpoint: a
    restart inside that window (kill -9, restarted at once) waits for it to end, then flies. The
    first agent here is still alive and steering when the second asks, so the wait is sure to be
    seen; it is killed once the second says it waits. (A twin that keeps steering: refused, above.)"""
    stack.start_vehicle()
    first = stack.start_agent()
    stack.wait_agent_flying(first)
    # Another swarm name: the bus cannot see the first agent, only the vehicle's CN_STEER_OWNER can.
    second = stack.start_agent(link=1, log_dir="second", swarm=stack.swarm + "b")
    line, lines = _line_with(second.stderr, "waiting up to", 20)
    assert line and "own ids" in line, lines
    os.kill(first.pid, signal.SIGKILL)
    out, seen = _line_with(second.stdout, "flying", 100)
    assert out, (seen, second.poll())
    assert second.poll() is None
    _, _, records = read_flight_log(next((tmp_path / "second").glob("agent-1-*.jsonl")))
    events = [e["event"] for e in records]
    assert any("steered by our own ids" in e for e in events), events
