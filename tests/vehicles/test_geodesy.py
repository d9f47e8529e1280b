"""The scalar WGS-84 seam (vehicles.geodesy) against pymap3d, the reference it replaces on the
hot paths: the same points to well below a micrometre / a nano-degree, both ways."""

import math

import pymap3d
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vehicles.errors import VehicleConfigError
from vehicles.geodesy import LocalFrame, ecef_to_geodetic, geodetic_to_ecef

origins = st.tuples(st.floats(-85.0, 85.0), st.floats(-180.0, 180.0), st.floats(-100.0, 3000.0))
offsets = st.tuples(st.floats(-200e3, 200e3), st.floats(-200e3, 200e3), st.floats(-500.0, 10e3))


@settings(max_examples=300, deadline=None)
@given(origin=origins, enu=offsets)
def test_local_frame_agrees_with_pymap3d_both_ways(origin, enu):
    frame = LocalFrame(*origin)
    lat, lon, alt = frame.to_geodetic(*enu)
    ref = pymap3d.enu2geodetic(*enu, *origin)
    assert lat == pytest.approx(float(ref[0]), abs=1e-9)
    assert math.remainder(lon - float(ref[1]), 360.0) == pytest.approx(0.0, abs=1e-9)
    assert alt == pytest.approx(float(ref[2]), abs=1e-6)
    back = frame.to_enu(lat, lon, alt)
    ref_back = pymap3d.geodetic2enu(lat, lon, alt, *origin)
    assert back == pytest.approx(tuple(float(v) for v in ref_back), abs=1e-6)
    assert back == pytest.approx(enu, abs=1e-6)  # and it round-trips


@given(lat=st.floats(-90.0, 90.0), lon=st.floats(-180.0, 180.0), alt=st.floats(-1000.0, 1e5))
def test_ecef_round_trip_everywhere_including_the_poles(lat, lon, alt):
    x, y, z = geodetic_to_ecef(lat, lon, alt)
    assert (x, y, z) == pytest.approx(tuple(float(v) for v in pymap3d.geodetic2ecef(lat, lon, alt)), abs=1e-6)
    lat2, lon2, alt2 = ecef_to_geodetic(x, y, z)
    assert lat2 == pytest.approx(lat, abs=1e-9)
    assert alt2 == pytest.approx(alt, abs=1e-6)
    if abs(lat) < 89.999:  # longitude is undefined on the axis
        assert math.remainder(lon2 - lon, 360.0) == pytest.approx(0.0, abs=1e-9)


def test_a_frame_origin_must_be_finite():
    with pytest.raises(VehicleConfigError, match="lat_deg must be finite"):
        LocalFrame(math.nan, 8.5, 488.0)
