"""The backend's fused tick (sim_bridge.tick) computes exactly what autopilot_step does.

autopilot_step (with the c172x elevator map) is the definition of the loops; the fused tick is
the same arithmetic in one frame. Compared bit for bit on random states, sensors, targets,
limits and gains. The one allowed difference is the trig: the reference goes through numpy
(``np.tan``/``np.arctan``, which on AVX-512 machines can differ from libm by an ulp), the tick
through ``math``; the comparison swaps the reference's two trig calls for the ``math`` ones, and
a separate test bounds what that swap changes.
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sim_bridge import autopilot, c172x, lateral
from sim_bridge.autopilot import AutopilotState, Gains, Sensors, Targets, autopilot_step
from sim_bridge.lateral import BankLimits, LateralGains, LateralState
from sim_bridge.longitudinal import LongitudinalGains, LongitudinalState
from sim_bridge.tick import G_MPS2, FusedTick


def _math_yaw_rate(phi, v):
    return G_MPS2 * math.tan(phi) / v


def _math_bank_for_yaw_rate(r, v):
    return -math.atan(-r * v / G_MPS2)


@pytest.fixture
def math_trig(monkeypatch):
    monkeypatch.setattr(lateral, "coordinated_yaw_rate", _math_yaw_rate)
    monkeypatch.setattr(autopilot, "bank_for_yaw_rate", _math_bank_for_yaw_rate)


def f(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def scaled(cls):
    """Every field of a gains dataclass scaled by its own random factor (new fields included)."""
    names = [fl.name for fl in dataclasses.fields(cls)]
    return st.tuples(*[f(0.2, 5.0) for _ in names]).map(
        lambda k: cls(**{n: getattr(cls(), n) * x for n, x in zip(names, k)})
    )


gains = st.builds(
    Gains,
    scaled(LateralGains).map(
        lambda g: dataclasses.replace(g, damaged_roll_rate_factor=min(g.damaged_roll_rate_factor, 1.0))
    ),
    scaled(LongitudinalGains),
)
limits = st.builds(BankLimits, f(0.05, 1.05), f(0.05, 1.05)) | st.just(BankLimits(0.5, 0.5))


@st.composite
def cases(draw):
    """A tick near the branches: settled or not, bank setpoint reached or slewing, saturations."""
    lim = draw(limits)
    s_lat = LateralState(draw(f(-1.1, 1.1)), draw(f(-0.12, 0.12)), draw(f(-0.6, 0.6)), draw(f(-0.6, 0.6)))
    s_lon = LongitudinalState(
        draw(f(-0.2, 0.2)), draw(f(0.0, 1.0)), draw(f(-0.2, 0.2)), draw(f(-0.6, 0.6)), draw(f(-0.7, 0.7))
    )
    near = s_lat.bank_sp_rad
    phi = near + draw(f(-0.05, 0.05)) if draw(st.booleans()) else draw(f(-1.2, 1.2))
    p = draw(f(-0.04, 0.04) | f(-1.0, 1.0))
    tas = draw(f(20.0, 60.0))
    m = Sensors(phi, draw(f(-0.5, 0.5)), p, draw(f(-1.0, 1.0)), draw(f(-0.3, 0.3)), draw(f(-0.6, 0.6)),
                tas, draw(f(400.0, 800.0)), draw(f(-5.0, 5.0)))  # fmt: skip
    if draw(st.booleans()):
        bank = s_lat.bank_sp_rad + draw(f(-0.02, 0.02)) if draw(st.booleans()) else draw(f(-1.2, 1.2))
        t = Targets(lim.clip(bank), None, draw(f(400.0, 800.0)), draw(f(20.0, 60.0)))
    else:
        t = Targets(0.0, draw(f(-0.6, 0.6)), draw(f(400.0, 800.0)), draw(f(20.0, 60.0)))
    extra = (draw(f(-0.6, 0.6)), draw(f(-0.5, 0.45)))  # pitch trim norm, elevator position
    dt = draw(st.sampled_from([1.0 / 24.0, 1.0 / 60.0, 0.1]))
    return AutopilotState(s_lat, s_lon), m, t, lim, draw(gains), dt, extra


def reference(s, m, t, lim, g, dt, extra, backlash):
    s2, out = autopilot_step(s, m, t, lim, g, dt)
    elev = c172x.elevator_command(out.elevator, *extra) if backlash else out.elevator
    return s2, (float(out.aileron), float(elev), float(out.rudder), float(out.throttle))


@pytest.mark.usefixtures("math_trig")
@pytest.mark.parametrize("backlash", [True, False])
@given(case=cases())
def test_one_tick_equals_autopilot_step_bit_for_bit(backlash, case):
    s, m, t, lim, g, dt, extra = case
    want_state, want_out = reference(s, m, t, lim, g, dt, extra, backlash)
    tick = FusedTick(s, t, lim, g, dt, backlash)
    got_out = tick(*(getattr(m, n) for n in Sensors.__struct_fields__), *extra)
    assert got_out == want_out
    assert tick.state == want_state


@pytest.mark.usefixtures("math_trig")
def test_a_flight_of_ticks_with_command_and_limit_changes_stays_equal():
    """Many ticks in a row through a toy roll/pitch response, so the integrators, the settled
    gate and the saturations all get exercised with the state carried over."""
    g, dt = Gains(), 1.0 / 24.0
    lim = BankLimits(math.radians(35.0), math.radians(12.0))
    t = Targets(0.0, None, 600.0, 33.0)
    s = AutopilotState(LateralState(aileron_i=-0.18, rudder_i=0.06), LongitudinalState(0.05, 0.55))
    tick = FusedTick(s, t, lim, g, dt, backlash=True)
    phi = theta = p = q = 0.0
    alt, tas, elev_pos, settled_ticks = 590.0, 31.0, 0.0, 0
    plan = {0: Targets(math.radians(-25.0), None, 600.0, 33.0), 300: Targets(0.0, 0.12, 620.0, 38.0), 600: None}
    for i in range(900):
        if i in plan:
            if plan[i] is None:
                lim = BankLimits(math.radians(20.0), math.radians(30.0))
                tick.set_limits(lim)
                t = Targets(lim.clip(math.radians(40.0)), None, t.alt_m, t.tas_mps)
            else:
                t = plan[i]
            tick.set_targets(t)
        m = Sensors(phi, theta, p, q, 0.01 * math.sin(0.1 * i), 9.8 * math.tan(phi) / tas,
                    tas, alt, 2.0 * math.sin(theta))  # fmt: skip
        s, want = reference(s, m, t, lim, g, dt, (0.1, elev_pos), True)
        got = tick(*(getattr(m, n) for n in Sensors.__struct_fields__), 0.1, elev_pos)
        assert got == want and tick.state == s, i
        lat = s.lateral
        settled_ticks += lat.bank_sp_rad == t.bank_rad and abs(lat.bank_sp_rad - phi) < g.lateral.settled_window_rad
        # toy plant: roll rate follows aileron, pitch follows elevator, the rest drifts along
        p += (2.0 * got[0] - p) * 0.5
        phi += p * dt
        q += (-1.5 * got[1] - q) * 0.5
        theta += q * dt
        alt += 2.0 * math.sin(theta) * dt
        tas += (got[3] - 0.55) * 2.0 * dt
        elev_pos = c172x.elevator_rad_from_norm(got[1] + 0.1)
    assert settled_ticks > 50  # the coordination-trim branch was really taken


def test_the_trig_swap_is_an_ulp_at_most():
    """What the comparisons above swap: numpy's tan/arctan vs libm's, on the loops' range."""
    x = np.linspace(-1.1, 1.1, 20001)
    assert np.max(np.abs(np.tan(x) - np.array([math.tan(v) for v in x])) / np.abs(np.tan(x) + 1e-300)) < 4e-16
    y = np.linspace(-3.0, 3.0, 20001)
    assert np.max(np.abs(np.arctan(y) - np.array([math.atan(v) for v in y]))) < 4e-16
