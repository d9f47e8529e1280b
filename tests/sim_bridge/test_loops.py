"""The pure pieces of the inner loops: no JSBSim here."""

import math

import pytest

from sim_bridge.c172x import backlash_inverse, elevator_norm_from_rad, elevator_rad_from_norm
from sim_bridge.lateral import (
    BankLimits,
    LateralGains,
    LateralState,
    bank_for_yaw_rate,
    coordinated_yaw_rate,
    lateral_step,
    slew_bank,
)

DAMAGED_RIGHT = BankLimits(math.radians(35.0), math.radians(12.0))


def test_bank_limits_clip_each_side_and_name_the_damaged_one():
    assert DAMAGED_RIGHT.clip(math.radians(30.0)) == pytest.approx(math.radians(12.0))
    assert DAMAGED_RIGHT.clip(math.radians(-50.0)) == pytest.approx(math.radians(-35.0))
    assert DAMAGED_RIGHT.damaged_side == 1
    assert BankLimits(0.2, 0.5).damaged_side == -1
    assert BankLimits(0.4, 0.4).damaged_side == 0


def test_rolling_toward_the_damaged_side_is_slower():
    g = LateralGains(roll_rate_radps=math.radians(20.0), damaged_roll_rate_factor=0.5)
    right = slew_bank(1.0, 0.0, DAMAGED_RIGHT, g, 0.1)
    left = slew_bank(-1.0, 0.0, DAMAGED_RIGHT, g, 0.1)
    assert right == pytest.approx(math.radians(1.0))
    assert left == pytest.approx(-math.radians(2.0))


def test_yaw_rate_and_bank_round_trip():
    for phi in (-0.6, -0.1, 0.0, 0.2, 0.5):
        assert bank_for_yaw_rate(coordinated_yaw_rate(phi, 33.0), 33.0) == pytest.approx(phi)
    assert coordinated_yaw_rate(0.3, 33.0) > 0.0  # right bank, clockwise turn


def test_lateral_step_never_asks_past_the_bank_limit():
    s = LateralState()
    for _ in range(2000):  # even with a wound-up turn trim the setpoint stays inside the limit
        s, aileron, rudder = lateral_step(
            s, math.radians(12.0), DAMAGED_RIGHT, math.radians(12.0), 0.0, 0.0, 0.0, 33.0, LateralGains(), 0.025
        )
    assert s.bank_sp_rad <= math.radians(12.0) + 1e-12
    assert -1.0 <= aileron <= 1.0 and -1.0 <= rudder <= 1.0


def test_rudder_opposes_sideslip():
    _, _, rudder = lateral_step(
        LateralState(), 0.0, DAMAGED_RIGHT, 0.0, 0.0, math.radians(3.0), 0.0, 33.0, LateralGains(), 0.025
    )
    assert rudder < 0.0  # on the c172x rudder + drives beta +


@pytest.mark.parametrize("desired, actual, expected", [(0.10, 0.0, 0.125), (-0.10, 0.0, -0.125), (0.05, 0.05, 0.05)])
def test_backlash_inverse_leads_by_half_the_band(desired, actual, expected):
    assert backlash_inverse(desired, actual, 0.05) == pytest.approx(expected)


def test_elevator_scale_round_trip_both_sides():
    for n in (-0.7, -0.1, 0.0, 0.2, 0.9):
        assert elevator_norm_from_rad(elevator_rad_from_norm(n)) == pytest.approx(n)
    assert elevator_rad_from_norm(1.0) == pytest.approx(math.radians(23.0), rel=1e-3)
    assert elevator_rad_from_norm(-1.0) == pytest.approx(-math.radians(28.0), rel=1e-3)


def test_aileron_command_leads_the_actuator_dead_band_in_the_direction_of_travel():
    from sim_bridge.c172x import _DEG, AILERON_HYSTERESIS_RAD, aileron_command

    at_rest = 0.1 * 15.0 * _DEG  # the left surface already where +0.1 puts it: no lead
    assert aileron_command(0.1, at_rest) == pytest.approx(0.1)
    up = aileron_command(0.1, 0.0)  # moving up: half a band beyond, on the +15° scale
    assert up == pytest.approx(0.1 + 0.5 * AILERON_HYSTERESIS_RAD / (15.0 * _DEG))
    down = aileron_command(-0.1, 0.0)  # moving down: on the -20° scale
    assert down == pytest.approx(-0.1 - 0.5 * AILERON_HYSTERESIS_RAD / (20.0 * _DEG))
    assert aileron_command(5.0, 0.0) == 1.0 and aileron_command(-5.0, 0.0) == -1.0
