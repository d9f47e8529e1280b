"""DO_REPOSITION on the px4 vehicle (docs/reference/px4.md): Commander takes it only with the
CHANGE_MODE flag and switches to Hold; the navigator loiters about the point, at param7 AMSL,
at NAV_LOITER_RAD, clockwise, while armed and inside the geofence."""

import math

import pytest

from vehicles.endpoint.commands import VehicleCommand
from vehicles.loiter import holdable_radius
from vehicles.mavlink_profile import mavlink as M
from vehicles.px4 import handlers

from ..link.conftest import ORIGIN
from .test_px4 import fly, px4  # noqa: F401 (px4 is a fixture)

pytestmark = pytest.mark.integration  # the endpoint binds a UDP socket (its link), though no test talks on it
NORTH_600 = 600.0 / 111_320.0  # degrees of latitude, ~600 m


def reposition(v, lat: float, lon: float, alt: float, flags: float = 1.0) -> int:
    cmd = VehicleCommand(
        M.MAV_CMD_DO_REPOSITION, (-1.0, flags, 0.0, 0.0), round(lat * 1e7), round(lon * 1e7), alt,
        M.MAV_FRAME_GLOBAL_INT, 0,
    )  # fmt: skip
    return handlers.run(v, v.links[0], cmd).result


@pytest.mark.parametrize("flags", [0.0, 2.0, 3.0, math.nan])
def test_without_exactly_the_change_mode_flag_it_is_unsupported(px4, flags):  # noqa: F811
    px4.set_armed(True)
    assert reposition(px4, ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m + 100, flags) == M.MAV_RESULT_UNSUPPORTED
    assert px4.mode_name == "STABILIZED"


def test_it_holds_about_the_point_at_param7_amsl_at_nav_loiter_rad(px4):  # noqa: F811
    px4.set_armed(True)
    lat, lon, alt = ORIGIN.lat_deg + NORTH_600, ORIGIN.lon_deg, ORIGIN.alt_m + 130.0
    assert reposition(px4, lat, lon, alt) == M.MAV_RESULT_ACCEPTED
    assert px4.mode_name == "AUTO.LOITER"
    fly(px4, 120.0)
    s = px4._state
    east, north, up = px4._home_frame.to_enu(s.lat_deg, s.lon_deg, s.alt_m)
    # NAV_LOITER_RAD, clockwise (to the right), widened to what the airframe's right bank can hold
    radius = holdable_radius(px4.params["NAV_LOITER_RAD"], s.airspeed_mps, px4._bank_limits[1])
    assert math.hypot(east, north - 600.0) == pytest.approx(radius, rel=0.1)
    assert up == pytest.approx(130.0, abs=5.0)


def test_disarmed_it_switches_but_keeps_no_point_and_the_geofence_refuses_one_outside(px4):  # noqa: F811
    lat, lon = ORIGIN.lat_deg + NORTH_600, ORIGIN.lon_deg
    assert reposition(px4, lat, lon, ORIGIN.alt_m + 100) == M.MAV_RESULT_ACCEPTED and px4.mode_name == "AUTO.LOITER"
    assert px4._nav.centre[0] != pytest.approx(lat)  # not armed: the navigator ignored the point
    px4.set_armed(True)
    assert px4.params.set_many({"GF_MAX_HOR_DIST": 300.0}) is None
    assert reposition(px4, lat, lon, ORIGIN.alt_m + 100) == M.MAV_RESULT_ACCEPTED
    assert px4._nav.centre[0] != pytest.approx(lat)  # 600 m out, beyond 300: refused, Hold where it is
