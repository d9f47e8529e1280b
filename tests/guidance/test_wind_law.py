"""The ground-frame law and the ground-speed hold (mission.guidance.wind)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.guidance.demand import wind_controls
from mission.guidance.wind import (
    AIRSPEED_RATE_MAX,
    MODE_AIR,
    MODE_GROUND,
    PATH_RATE_BAND,
    bank_from_lateral,
    crab,
    ground_rates,
    path_rate,
    step_rates,
    wind_vector_enu,
)
from vehicles.limits import G_MPS2

WIDE = dict(va_min=1.0, va_max=200.0, lat_min=-1e3, lat_max=1e3)


def _step(mode, v, vg, chi, u, wx, wy, **lim):
    lim = {**WIDE, **lim}
    c, s = math.cos(chi), math.sin(chi)
    va, cc, sc = crab(vg, c, s, wx, wy)
    rate, lat, demand = wind_controls(mode, v, vg, va, u, cc, sc, lim["va_min"], lim["va_max"], lim["lat_min"],
                                      lim["lat_max"])  # fmt: skip
    return va, cc, sc, rate, lat, demand, ground_rates(vg, rate, lat, cc, sc)


def test_wind_from_the_west_blows_east():
    wx, wy = wind_vector_enu(10.0, 270.0)
    assert (wx, wy) == (10.0, -10.0 * math.cos(math.radians(270.0))) and abs(wy) < 1e-12


@settings(max_examples=200, deadline=None)
@given(
    v=st.floats(10, 40),
    dv=st.floats(-3, 3),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.5, 0.5),
)
def test_in_still_air_it_is_the_papers_law(v, dv, chi, u):
    va, cc, sc, rate, lat, _, (dchi, dvg) = _step(MODE_GROUND, v, v + dv, chi, u, 0.0, 0.0)
    assert math.isclose(va, v + dv, rel_tol=1e-15) and math.isclose(cc, 1.0, rel_tol=1e-15) and sc == 0.0
    assert math.isclose(dchi, u, rel_tol=1e-12, abs_tol=1e-15)  # chi' = u
    assert math.isclose(lat, (v + dv) * u, rel_tol=1e-12, abs_tol=1e-12)  # bank as in still air
    if abs(0.5 * -dv) < AIRSPEED_RATE_MAX:
        assert math.isclose(dvg, 0.5 * -dv, rel_tol=1e-9, abs_tol=1e-12)  # the hold closes the gap


@settings(max_examples=300, deadline=None)
@given(
    v=st.floats(12, 40),
    ratio=st.floats(0, 0.4),
    wind_dir=st.floats(0, 360),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.2, 0.2),
)
def test_in_steady_wind_the_ground_track_is_the_papers_model(v, ratio, wind_dir, chi, u):
    """On its ground speed, chi' = u and V_g' = 0 exactly, and the bank is never more than the
    still-air bank for the same u (unsaturated: the hold's rate is within its limit)."""
    wx, wy = wind_vector_enu(ratio * v, wind_dir)
    va, cc, sc, rate, lat, demand, (dchi, dvg) = _step(MODE_GROUND, v, v, chi, u, wx, wy)
    if abs(demand) > AIRSPEED_RATE_MAX:
        return
    assert math.isclose(va, math.hypot(v * math.cos(chi) - wx, v * math.sin(chi) - wy), rel_tol=1e-12)
    assert math.isclose(dchi, u, rel_tol=1e-9, abs_tol=1e-12)
    assert abs(dvg) < 1e-9
    assert abs(lat) <= v * abs(u) * (1 + 1e-12) + 1e-12
    assert math.isclose(rate, v * u * sc, rel_tol=1e-9, abs_tol=1e-12)  # about v u sin(crab)
    assert abs(bank_from_lateral(lat)) <= math.atan(v * abs(u) / G_MPS2) + 1e-12


def test_airspeed_saturation_is_reported_and_the_course_still_turns():
    v, u = 20.0, 0.15
    wx, wy = wind_vector_enu(8.0, 0.0)  # from the north
    chi = 0.0  # flying east, crab into the wind
    va, cc, sc, rate, lat, demand, (dchi, _) = _step(MODE_GROUND, v, v, chi, u, wx, wy)
    assert abs(demand) > 0
    # Now pin the airspeed at its upper bound: no positive rate, the demand differs (reported).
    _, _, _, rate_b, _, demand_b, (dchi_b, dvg_b) = _step(MODE_GROUND, v, v, chi, u, wx, wy, va_max=va)
    assert demand_b == demand and rate_b <= 0.0 and (rate_b != demand_b or demand_b <= 0.0)
    assert math.isclose(dchi_b, u, rel_tol=1e-9)  # the bank makes up for it, the course still turns
    # And the rate limit.
    _, _, _, rate_c, _, _, _ = _step(MODE_GROUND, v, v - 10.0, chi, u, wx, wy)
    assert abs(rate_c) <= AIRSPEED_RATE_MAX


def test_bank_limits_clip_the_lateral_acceleration():
    _, _, _, _, lat, _, _ = _step(MODE_GROUND, 20.0, 20.0, 0.0, 2.0, 0.0, 0.0, lat_min=-3.0, lat_max=5.0)
    assert lat == 5.0


def test_air_mode_is_a_heading_rate_at_constant_airspeed():
    v, u = 20.0, 0.1
    wx, wy = wind_vector_enu(6.0, 90.0)
    chi = 1.0
    vg = 20.0
    va, cc, sc, rate, lat, _, (dchi, dvg) = _step(MODE_AIR, v, vg, chi, u, wx, wy)
    assert rate == 0.0 and lat == va * u
    # psi' = lat / va = u: the course rate is u's projection, and the ground speed changes.
    assert math.isclose(dchi * vg, lat * cc, rel_tol=1e-12)
    assert dvg == -lat * sc


def test_elementwise_on_arrays():
    chi = np.linspace(-3, 3, 7)
    va, cc, sc = crab(np.full(7, 20.0), np.cos(chi), np.sin(chi), 5.0, -2.0)
    assert va.shape == (7,) and np.allclose(cc**2 + sc**2, 1.0)


@settings(max_examples=300, deadline=None)
@given(
    mode=st.sampled_from([MODE_GROUND, MODE_AIR]),
    v=st.floats(12, 40),
    dv=st.floats(-5, 5),
    ratio=st.floats(0, 0.45),
    wind_dir=st.floats(0, 360),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.3, 0.3),
    va_max=st.floats(20, 60),
)
def test_the_engines_fused_step_is_the_composition(mode, v, dv, ratio, wind_dir, chi, u, va_max):
    from mission.guidance.demand import wind_step

    wx, wy = wind_vector_enu(ratio * v, wind_dir)
    lim = dict(va_min=0.6 * v, va_max=va_max, lat_min=-6.0, lat_max=5.0)
    va = crab(v + dv, math.cos(chi), math.sin(chi), wx, wy)[0]
    flown = path_rate(mode, v, v + dv, va, u, lim["va_min"], lim["va_max"])  # u V_g / v on a bound
    va, cc, sc, rate, lat, demand, (dchi, dvg) = _step(mode, v, v + dv, chi, flown, wx, wy, **lim)
    if cc <= 0.2:
        return  # beyond the crab floor the two guard differently
    f = wind_step(mode, v, v + dv, u, 0.0, math.cos(chi), math.sin(chi), wx, wy, *lim.values())
    for got, want in zip(f, (dchi, dvg, va, lat, rate - (1.0 - mode) * demand)):
        assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    mode=st.sampled_from([MODE_GROUND, MODE_AIR]),
    v=st.floats(12, 40),
    ratio=st.floats(0, 0.3),
    wind_dir=st.floats(0, 360),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.1, 0.1),
    error=st.floats(-0.3, 0.3),
)
def test_the_course_hold_flies_a_gusts_swing_out(mode, v, ratio, wind_dir, chi, u, error):
    # A gust has swung the course by ``error`` from the one the law steered: in ground mode the
    # aircraft turns back at k_c * error on top of u (and nothing changes with no error); air
    # mode, today's law, has no course hold.
    from mission.guidance.demand import wind_step
    from mission.guidance.wind import COURSE_HOLD_GAIN

    wx, wy = wind_vector_enu(ratio * v, wind_dir)
    c, s = math.cos(chi), math.sin(chi)
    held = wind_step(mode, v, v, u, error, c, s, wx, wy, *WIDE.values())
    plain = wind_step(mode, v, v, u, 0.0, c, s, wx, wy, *WIDE.values())
    want = u - COURSE_HOLD_GAIN * error if mode == MODE_GROUND else plain[0]
    assert math.isclose(held[0], want, rel_tol=1e-9, abs_tol=1e-12)
    if mode == MODE_GROUND:
        assert math.isclose(plain[0], u, rel_tol=1e-9, abs_tol=1e-12)


# The cases _pinned builds: an aircraft, a wind, a course, a command, and how far its ground speed
# is from v on the top or the bottom of its airspeed range.
PINNED_CASES = dict(
    v=st.floats(12, 40),
    ratio=st.floats(0.05, 0.4),
    wind_dir=st.floats(0, 360),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.15, 0.15),
    short=st.floats(0.5, 4.0),
    top=st.booleans(),
)


def _pinned(v, ratio, wind_dir, chi, short, top, headroom=0.0):
    """An aircraft ``short`` m/s below (top) or above (bottom) its ground speed ``v``, its airspeed
    ``headroom`` m/s off that bound of its range: (ground speed, cos chi, sin chi, wind, bounds)."""
    wx, wy = wind_vector_enu(ratio * v, wind_dir)
    c, s = math.cos(chi), math.sin(chi)
    vg = v - short if top else v + short
    va = math.hypot(vg * c - wx, vg * s - wy)
    bounds = (1.0, va + headroom) if top else (va - headroom, 200.0)
    return vg, c, s, wx, wy, bounds


@settings(max_examples=300, deadline=None)
@given(**PINNED_CASES)
def test_on_a_bound_of_the_airspeed_range_the_path_keeps_its_curvature(v, ratio, wind_dir, chi, u, short, top):
    """The airspeed on the top of its range with the ground speed ``short`` below v (upwind in a
    gust), or on the bottom with it above (downwind): the course turns at u V_g / v, so the ground
    path keeps the law's curvature u / v and the aircraft falls behind (runs ahead) along it; the
    old law turned at u and shrank (widened) the circle to V_g / u. On the top the hold gets no
    airspeed rate and the bank turns it alone: V_g^2 u / (v cos c), the constant-airspeed bank of
    that path; on the bottom (V_g > v) that is more than the still-air bank v |u|."""
    vg, c, s, wx, wy, bounds = _pinned(v, ratio, wind_dir, chi, short, top)
    lat_max = 50.0
    dchi, _, _, lat, clip = step_rates(MODE_GROUND, v, vg, u, 0.0, c, s, wx, wy, *bounds, -lat_max, lat_max)
    _, cos_c, _ = crab(vg, c, s, wx, wy)
    if abs(lat) >= lat_max or cos_c <= 0.2:
        return  # the bank limit clipped, or beyond the crab floor
    assert math.isclose(dchi / vg, u / v, rel_tol=1e-9, abs_tol=1e-12)
    # The bound clipped the hold (it asked for airspeed beyond the bound and got none): on the top
    # a demand to speed up (clip < 0), on the bottom one to slow down. A clip of the other sign is
    # the airspeed-rate limit (the hold got +-AIRSPEED_RATE_MAX, not zero), e.g. v 30, w/V 0.375
    # from 174 deg, chi 0, u 0.125, 0.5 m/s short on the top: the turn's crab asks -1.008 m/s^2.
    if clip != 0.0 and (clip < 0.0) == top:
        assert math.isclose(lat, vg * vg * u / (v * cos_c), rel_tol=1e-9, abs_tol=1e-9)


@settings(max_examples=200, deadline=None)
@given(**PINNED_CASES, frac=st.floats(0.0, 1.0))
def test_the_path_rate_blends_over_the_band_continuously(v, ratio, wind_dir, chi, u, short, top, frac):
    # ``frac`` of PATH_RATE_BAND off the bound: u + (1 - frac) u (V_g / v - 1), from u V_g / v on
    # the bound to u at the band's edge (and beyond it).
    vg, c, s, wx, wy, (lo, hi) = _pinned(v, ratio, wind_dir, chi, short, top, frac * PATH_RATE_BAND)
    va = math.hypot(vg * c - wx, vg * s - wy)
    if va < 1.0 + 3 * PATH_RATE_BAND:
        return  # the top case's floor of 1 m/s would be on the band as well
    got = path_rate(MODE_GROUND, v, vg, va, u, lo, hi)
    assert math.isclose(got, u * (1.0 + (1.0 - frac) * (vg / v - 1.0)), rel_tol=1e-6, abs_tol=1e-9)
    far = path_rate(MODE_GROUND, v, vg, va, u, lo - 2 * PATH_RATE_BAND * (not top), hi + 2 * PATH_RATE_BAND * top)
    assert far == u


@settings(max_examples=300, deadline=None)
@given(
    mode=st.sampled_from([MODE_GROUND, MODE_AIR]),
    v=st.floats(12, 40),
    dv=st.floats(-5, 5),
    ratio=st.floats(0, 0.4),
    wind_dir=st.floats(0, 360),
    chi=st.floats(-math.pi, math.pi),
    u=st.floats(-0.2, 0.2),
    error=st.floats(-0.3, 0.3),
    low=st.floats(0.3, 1.0),
    high=st.floats(1.0, 2.0),
)
def test_off_the_band_at_v_or_in_air_mode_it_is_the_old_law_bit_for_bit(
    mode, v, dv, ratio, wind_dir, chi, u, error, low, high
):
    # While the airspeed has headroom (the hold unsaturated), at V_g = v (still air, a steady
    # wind) and in air mode, every output is the law without path_rate (u flown as it is).
    import mission.guidance.wind as law

    wx, wy = wind_vector_enu(ratio * v, wind_dir)
    c, s = math.cos(chi), math.sin(chi)
    vg = v + dv
    va = math.hypot(vg * c - wx, vg * s - wy)
    lo, hi = low * va, high * va
    if min(hi - va, va - lo) < PATH_RATE_BAND and mode == MODE_GROUND and dv != 0.0:
        vg, dv = v, 0.0  # on the band: only V_g = v is the old law
        va = math.hypot(vg * c - wx, vg * s - wy)
    assert path_rate(mode, v, vg, va, u, lo, hi) == u
    args = (mode, v, vg, u, error, c, s, wx, wy, lo, hi, -6.0, 5.0)
    got = step_rates(*args)
    saved = law.path_rate
    law.path_rate = lambda mode, target_gs, ground_speed, airspeed, u, va_min, va_max: u
    try:
        assert got == law.step_rates(*args)
    finally:
        law.path_rate = saved
