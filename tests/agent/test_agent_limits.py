"""The agent steers within the tighter of the scenario's and the vehicle's bank limits (docs/guides/safety.md)."""

from __future__ import annotations

import math

import pytest

from mission.agent.flightlog import read_flight_log
from mission.agent.vehicle_limits import require_holdable, steering_limits
from mission.errors import InfeasibleError
from tests.waiting import wait_for
from vehicles.limits import turn_rate_limits_from_bank

from .stack import SOLO, Stack

# The solo leader starts on its orbit heading the wrong way: it must turn hard to join.
WRONG_WAY = SOLO.replace("course_deg = 0.0", "course_deg = 180.0")


def test_tighter_side_wins_and_the_difference_is_one_line():
    lim = steering_limits(3, (35.0, 12.0), (25.0, 20.0), 30.0, "CN_ROLL_LFT_DEG/CN_ROLL_RGT_DEG")
    assert lim.bank_deg == (25.0, 12.0)
    assert lim.turn_rate == pytest.approx(tuple(float(x) for x in turn_rate_limits_from_bank(25.0, 12.0, 30.0)))
    assert "\n" not in lim.warning and "25°/12°" in lim.warning and "35°/12°" in lim.warning
    same = steering_limits(3, (35.0, 12.0), (35.0, 12.0), 30.0)
    assert same.warning is None and same.bank_deg == (35.0, 12.0)
    unknown = steering_limits(3, (30.0, 30.0), None, 30.0)
    assert unknown.bank_deg == (30.0, 30.0) and "no bank-limit parameter" in unknown.warning


def test_limits_that_cannot_hold_the_orbit_are_refused():
    lim = steering_limits(1, (30.0, 30.0), (5.0, 5.0), 25.0)
    with pytest.raises(InfeasibleError, match="cannot hold the swarm's orbit turn rate"):
        require_holdable(1, lim, 25.0 / 300.0)
    require_holdable(1, steering_limits(1, (30.0, 30.0), (20.0, 20.0), 25.0), 25.0 / 300.0)


@pytest.fixture
def stack(tmp_path):
    s = Stack(tmp_path, scenario_text=WRONG_WAY)
    yield s
    s.close()


@pytest.mark.integration
def test_the_vehicles_tighter_bank_limits_are_applied(stack, tmp_path):
    stack.start_vehicle()
    gcs = stack.gcs()
    # The airframe's own limit is tighter than the scenario's 30 degrees (a parameter may tighten it).
    assert gcs.set_param("CN_ROLL_LFT_DEG", 20.0) == pytest.approx(20.0)
    assert gcs.set_param("CN_ROLL_RGT_DEG", 20.0) == pytest.approx(20.0)
    # `mission start`'s preflight calls a vehicle limit below the scenario's a no-go; past it (as
    # `mission swarm` goes, with --skip-preflight) the agent still never steers beyond the vehicle's.
    agent = stack.start_agent(extra=["--skip-preflight"])
    stack.wait_agent_flying(agent)
    log = tmp_path / "agent" / "agent-1-1.jsonl"
    wait_for(lambda: len(read_flight_log(log)[1]) >= 200, 60.0, "10 s of ticks")
    err_lines = []
    agent.terminate()
    agent.wait(20.0)
    err_lines = agent.stderr.read().splitlines()
    warnings = [line for line in err_lines if "warning:" in line]
    assert len(warnings) == 1 and "20°/20°" in warnings[0] and "30°/30°" in warnings[0], err_lines
    _, ticks, events = read_flight_log(log)
    (limits,) = [e for e in events if e["event"] == "steering limits"]
    assert limits["bank_deg"] == [20.0, 20.0]
    banks = [abs(t["bank"]) for t in ticks]
    # The turn onto the orbit saturates at the vehicle's 20 degrees (to within the airspeed's
    # wobble between the limit's speed and the flown one), never near the scenario's 30.
    assert max(banks) == pytest.approx(math.radians(20.0), abs=math.radians(1.0))
    assert max(banks) < math.radians(21.0)


@pytest.mark.integration
def test_vehicle_limits_too_tight_for_the_orbit_refuse_before_any_command(stack, tmp_path):
    stack.start_vehicle()
    gcs = stack.gcs()
    gcs.set_param("CN_ROLL_LFT_DEG", 5.0)
    agent = stack.start_agent(extra=["--skip-preflight"])  # the agent's own refusal, not the preflight's
    assert agent.wait(60.0) != 0
    err = agent.stderr.read()
    assert "cannot hold the swarm's orbit turn rate" in err and "Traceback" not in err
    hb = gcs.wait_heartbeat(timeout_s=5.0)
    assert hb.custom_mode != 15 and not hb.base_mode & 128  # never GUIDED, never armed
