"""JSBSimBackend on simulated time: turn rates, bank limits, holds, signs, wind, silence."""

import math
import statistics
import subprocess
import sys

import pytest

from sim_bridge.backend import JSBSimBackend
from sim_bridge.errors import SimulatorError

from .conftest import ORIGIN_ALT_M, G, fly, initial

TURN_RATE_TOL = 0.03  # "within a few percent" of g*tan(phi)/V
ALT_TOL_M = 5.0  # altitude band held through rolls and steady turns
TAS_TOL_MPS = 1.5  # airspeed band held through rolls and steady turns


def steady(states, last_s):
    return [s for s in states if s.time_s >= states[-1].time_s - last_s]


def mean_yaw_rate(states):
    """Mean heading rate (rad/s, + clockwise) from unwrapped yaw over ``states``."""
    total = 0.0
    for a, b in zip(states, states[1:]):
        total += math.remainder(b.yaw_rad - a.yaw_rad, 2.0 * math.pi)
    return total / (states[-1].time_s - states[0].time_s)


@pytest.fixture(scope="module")
def turns():
    """One aircraft: level 5 s, 25° left 40 s, 50° right (limit 12°) 40 s, 35° left (limit) 40 s."""
    b = JSBSimBackend(initial())
    legs = {}
    fly(b, 5.0)
    for name, bank_deg in (("left25", -25.0), ("right_limit", 50.0), ("left_limit", -35.0)):
        b.command_bank(math.radians(bank_deg))
        legs[name] = fly(b, 40.0)
    return legs


@pytest.mark.slow
@pytest.mark.parametrize("leg, bank_deg", [("left25", -25.0), ("right_limit", 12.0), ("left_limit", -35.0)])
def test_bank_command_gives_the_coordinated_turn_rate(turns, leg, bank_deg):
    tail = steady(turns[leg], 15.0)
    v = statistics.fmean(s.airspeed_mps for s in tail)
    expected = G * math.tan(math.radians(bank_deg)) / v
    assert mean_yaw_rate(tail) == pytest.approx(expected, rel=TURN_RATE_TOL)


@pytest.mark.slow
def test_damaged_side_limit_holds(turns):
    states = turns["right_limit"]
    # a 37° roll from 25° left onto the limit overshoots it by ~1.4° for a moment, then sits on it
    assert max(math.degrees(s.roll_rad) for s in states) <= 12.0 + 2.0
    assert statistics.fmean(math.degrees(s.roll_rad) for s in steady(states, 15.0)) == pytest.approx(12.0, abs=0.5)


@pytest.mark.slow
@pytest.mark.parametrize("leg", ["left25", "right_limit", "left_limit"])
def test_altitude_and_airspeed_hold_during_turns(turns, leg):
    states = turns[leg]
    alts = [s.alt_m - (ORIGIN_ALT_M + 100.0) for s in states]
    speeds = [s.airspeed_mps - 33.0 for s in states]
    assert max(abs(a) for a in alts) < ALT_TOL_M
    assert max(abs(v) for v in speeds) < TAS_TOL_MPS


def test_damaged_side_rolls_slower():
    def time_to(bank_deg):
        b = JSBSimBackend(initial())
        b.command_bank(math.radians(bank_deg))
        for s in fly(b, 10.0, 0.025):
            if abs(math.degrees(s.roll_rad)) >= 10.0:
                return s.time_s
        return math.inf

    assert time_to(12.0) > 1.3 * time_to(-12.0)


def test_turn_rate_command_holds_the_rate():
    b = JSBSimBackend(initial())
    b.command_turn_rate(-0.12)  # counter-clockwise (left), inside the 35° limit at 33 m/s
    tail = steady(fly(b, 40.0), 15.0)
    assert mean_yaw_rate(tail) == pytest.approx(-0.12, rel=TURN_RATE_TOL)
    assert statistics.fmean(s.roll_rad for s in tail) < 0.0


def test_turn_rate_command_beyond_the_limit_gets_the_limit():
    b = JSBSimBackend(initial())
    b.command_turn_rate(0.5)  # right, far beyond 12° of bank
    tail = steady(fly(b, 30.0), 10.0)
    assert statistics.fmean(math.degrees(s.roll_rad) for s in tail) == pytest.approx(12.0, abs=0.5)


def test_state_signs_follow_mavlink():
    b = JSBSimBackend(initial(yaw_rad=math.radians(90.0)))  # heading east
    s0 = fly(b, 1.0)[-1]
    assert s0.ve_mps == pytest.approx(33.0, abs=0.5) and abs(s0.vn_mps) < 0.5
    assert s0.groundspeed_mps == pytest.approx(33.0, abs=0.5)
    b.command_bank(math.radians(10.0))  # right wing down
    states = fly(b, 8.0)
    s = states[-1]
    assert s.roll_rad > 0.0
    assert s.yaw_rad > s0.yaw_rad  # clockwise from north
    assert s.vn_mps < 0.0  # east turning right goes south
    assert all(-math.pi < x.yaw_rad <= math.pi for x in states)
    assert s.climb_mps == pytest.approx(-s.vd_mps)
    assert 0.0 < s.throttle_pct <= 100.0
    assert s.lat_deg < 47.397742 + 0.01 and s.lon_deg > 8.545594  # flew east


def test_yaw_wraps_through_south():
    b = JSBSimBackend(initial(yaw_rad=math.radians(170.0)))
    b.command_bank(math.radians(12.0))
    states = fly(b, 10.0)
    assert any(s.yaw_rad < 0.0 for s in states) and all(-math.pi < s.yaw_rad <= math.pi for s in states)


def test_altitude_and_airspeed_commands_are_followed():
    b = JSBSimBackend(initial())
    b.command_altitude(ORIGIN_ALT_M + 130.0)
    b.command_airspeed(38.0)
    tail = steady(fly(b, 60.0), 10.0)
    assert statistics.fmean(s.alt_m for s in tail) == pytest.approx(ORIGIN_ALT_M + 130.0, abs=2.0)
    assert statistics.fmean(s.airspeed_mps for s in tail) == pytest.approx(38.0, abs=0.5)


def test_steady_wind_moves_the_ground_track():
    b = JSBSimBackend(initial(yaw_rad=math.radians(90.0), wind_ne_mps=(5.0, 0.0)))  # east, wind to the north
    s = fly(b, 5.0)[-1]
    assert s.airspeed_mps == pytest.approx(33.0, abs=0.5)
    assert s.vn_mps == pytest.approx(5.0, abs=0.5)
    assert s.groundspeed_mps == pytest.approx(math.hypot(33.0, 5.0), abs=0.5)


def test_set_bank_limits_reclips():
    b = JSBSimBackend(initial())
    b.command_bank(math.radians(-30.0))
    b.set_bank_limits(math.radians(20.0), math.radians(20.0))
    tail = steady(fly(b, 30.0), 10.0)
    assert statistics.fmean(math.degrees(s.roll_rad) for s in tail) == pytest.approx(-20.0, abs=0.5)


def test_steps_add_up_exactly():
    b = JSBSimBackend(initial())
    for _ in range(100):
        b.step(0.01)
    assert b.state().time_s == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize(
    "over, match",
    [
        (dict(airspeed_mps=15.0), "airspeed"),
        (dict(alt_m=ORIGIN_ALT_M + 5.0), "too low"),
        (dict(yaw_rad=float("nan")), "yaw_rad"),
        (dict(bank_right_limit_rad=0.0), "right limit"),
    ],
)
def test_bad_initial_state_is_refused(over, match):
    with pytest.raises(SimulatorError, match=match):
        JSBSimBackend(initial(**over))


def test_bad_commands_and_options_are_refused():
    with pytest.raises(SimulatorError, match="unknown option"):
        JSBSimBackend(initial(), bogus=1)
    b = JSBSimBackend(initial())
    with pytest.raises(SimulatorError, match="finite"):
        b.command_bank(float("inf"))
    with pytest.raises(SimulatorError, match="dt_s"):
        b.step(-1.0)


@pytest.mark.integration
def test_no_jsbsim_output_on_stdout(tmp_path):
    code = (
        "import math\n"
        "from vehicles.backend import InitialState\n"
        "from sim_bridge.backend import JSBSimBackend\n"
        "b = JSBSimBackend(InitialState(47.4, 8.5, 588.0, 488.0, 0.0, 33.0, 0.6, 0.2))\n"
        "b.step(1.0)\n"
    )
    import os

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    env.pop("JSBSIM_DEBUG", None)  # the backend must silence JSBSim by itself
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""
    assert "JSBSim" not in done.stderr
    assert list(tmp_path.iterdir()) == []  # and no JSBout*.csv in the working directory
