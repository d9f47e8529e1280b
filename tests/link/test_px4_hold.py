"""The agent's PX4 speed and height hold (mission/link/px4_hold.py), pure: no vehicle, no sockets.

The closed-loop cases fly a small plant shaped like the PX4 vehicle's OFFBOARD emulation
(vehicles/px4/offboard.ThrustModel: thrust flies an airspeed through the FW_THR/FW_AIRSPD map
and a thrust deficit sinks), with the airspeed following its command in 2 s.
"""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.link.px4_hold import CLIMB_I_LIMIT, HoldLimits, SpeedHeightHold
from vehicles.px4.offboard import ThrustModel

LIMITS = HoldLimits(-30.0, 30.0, 0.0, 0.6, 1.0, 28.0, 30.0, 55.0)
MODEL = ThrustModel(0.6, 28.0, 30.0, 55.0, 5.0)


def fly(hold, seconds, sink_mps=0.0, gust=lambda t: 0.0, height=100.0, speed=30.0, dt=0.1):
    """Closed loop; returns [(t, height, airspeed, pitch, thrust)]."""
    out, t = [], 0.0
    while t < seconds:
        measured = speed + gust(t)
        pitch, thrust = hold.step(t, height, measured)
        flown = MODEL.flown_pitch(pitch, thrust, measured)
        height += (measured * math.sin(flown) - sink_mps) * dt
        speed += (MODEL.airspeed(thrust) - speed) * dt / 2.0
        out.append((t, height, measured, pitch, thrust))
        t += dt
    return out


def test_on_target_flies_trim_level():
    hold = SpeedHeightHold(limits=LIMITS, speed_mps=30.0, height_m=100.0)
    for k in range(50):
        pitch, thrust = hold.step(0.1 * k, 100.0, 30.0)
    assert pitch == pytest.approx(0.0, abs=1e-12) and thrust == pytest.approx(0.6)


def test_thrust_schedule_is_px4s_about_trim():
    assert LIMITS.thrust_for(30.0, 30.0) == pytest.approx(0.6)
    assert LIMITS.thrust_for(55.0, 30.0) == pytest.approx(1.0)
    assert LIMITS.thrust_for(28.0, 30.0) == pytest.approx(0.0)
    assert LIMITS.thrust_for(42.5, 30.0) == pytest.approx(0.8)
    assert LIMITS.thrust_for(80.0, 30.0) == 1.0 and LIMITS.thrust_for(10.0, 30.0) == 0.0
    plain = HoldLimits()  # no FW_AIRSPD_*: linear about the target
    assert plain.thrust_for(31.0, 30.0) == pytest.approx(0.65)


@settings(max_examples=60, deadline=None)
@given(
    samples=st.lists(
        st.tuples(st.floats(0.0, 0.6), st.floats(-500.0, 500.0), st.floats(0.0, 80.0)), min_size=1, max_size=40
    ),
    p_lo=st.floats(-45.0, -1.0),
    p_hi=st.floats(1.0, 45.0),
    thr=st.tuples(st.floats(0.0, 0.3), st.floats(0.3, 0.7), st.floats(0.7, 1.0)),
)
def test_pitch_and_thrust_stay_inside_the_vehicles_limits(samples, p_lo, p_hi, thr):
    lim = HoldLimits(p_lo, p_hi, *thr, 20.0, 30.0, 50.0)
    hold = SpeedHeightHold(limits=lim, speed_mps=30.0, height_m=0.0)
    t = 0.0
    for dt, height, airspeed in samples:
        t += dt
        pitch, thrust = hold.step(t, height, airspeed)
        assert math.radians(p_lo) - 1e-12 <= pitch <= math.radians(p_hi) + 1e-12
        assert thr[0] <= thrust <= thr[2]
        assert abs(hold._climb_integral) <= CLIMB_I_LIMIT


def test_height_integral_flies_out_a_steady_sink():
    """A 1 m/s sink the P term alone would leave as 5 m (0.2/s): the integral takes it out."""
    run = fly(SpeedHeightHold(limits=LIMITS, speed_mps=30.0, height_m=100.0), 300.0, sink_mps=1.0)
    assert abs(run[-1][1] - 100.0) < 0.3
    assert min(r[1] for r in run) > 93.0


def test_climb_integral_does_not_wind_up_on_a_long_climb():
    """200 m below the target the climb sits on CLIMB_MAX for ~35 s: the integral stays frozen
    all that time, so the aircraft arrives with only the PI's own small overshoot."""
    hold = SpeedHeightHold(limits=LIMITS, speed_mps=30.0, height_m=300.0)
    run = fly(hold, 30.0, height=100.0)
    assert run[-1][1] < 280.0 and hold._climb_integral == 0.0  # still climbing flat out: frozen
    run = fly(hold, 200.0, height=run[-1][1], speed=run[-1][2])
    assert max(r[1] for r in run) < 306.0  # a wound-up integral (+2 m/s) would overshoot by ~25 m
    assert abs(run[-1][1] - 300.0) < 0.5


def test_a_short_gust_moves_the_thrust_less_than_a_raw_airspeed_would():
    """A +4 m/s gust for 2 s reads as airspeed. On the raw reading the same P (0.25 m/s flown per
    m/s) would ask 29 m/s, half-way to FW_AIRSPD_MIN: thrust 0.3; through the low-pass the
    thrust stays above 0.4 and the height dips less than 4 m."""
    hold = SpeedHeightHold(limits=LIMITS, speed_mps=30.0, height_m=100.0)
    run = fly(hold, 40.0, gust=lambda t: 4.0 if 10.0 <= t < 12.0 else 0.0)
    assert LIMITS.thrust_for(30.0 - 0.25 * 4.0, 30.0) == pytest.approx(0.3)
    assert min(r[4] for r in run) > 0.4
    assert min(r[1] for r in run) > 96.0
    assert abs(run[-1][1] - 100.0) < 2.0  # back (the slow integral still settling)


def test_speed_target_change_is_flown():
    hold = SpeedHeightHold(limits=LIMITS, speed_mps=30.0, height_m=100.0)
    fly(hold, 10.0)
    hold.speed_mps = 40.0
    run = fly(hold, 60.0)
    assert run[-1][2] == pytest.approx(40.0, abs=0.3)
