"""Guidance in a steady wind: the ground-frame law and the ground-speed hold (docs/guides/wind.md).

The paper's law is written for ``p' = v a(gamma)``, ``gamma' = u``. In a wind ``w`` an aircraft
flies ``p' = V_a a(psi) + w`` (air heading ``psi``, airspeed ``V_a``). The ground-frame law
("ground" mode) makes the ground track obey the paper's model exactly:

- the law runs on the course over ground ``chi`` (own and the neighbour's), and its ``u`` is a
  *course* rate;
- the aircraft holds its ground speed ``V_g`` at its scenario speed by commanding airspeed.

With crab ``c = psi - chi``, the ground acceleration is ``V_a' a(psi) + (L) a_perp(psi)`` (``L``
the lateral acceleration the bank gives, ``g tan(bank)``), so

    V_g chi' = V_a' sin c + L cos c,        V_g' = V_a' cos c - L sin c.

The hold asks ``V_a' = k (v - V_g) cos c + V_g u sin c`` (the second term is the feed-forward
the course rate needs, about ``v u sin c``), clipped to the airframe's airspeed rate and range;
the lateral channel then banks for ``L = (V_g u - V_a' sin c) / cos c`` with the rate it
actually got. Unsaturated: ``chi' = u`` and ``V_g' = k (v - V_g)`` exactly; on the orbit
``L = v u cos c``, never more than the still-air ``v u``. (The formula ``L = V_g u / cos c`` is
the constant-airspeed case, PX4 NPFG's feed-forward: with the hold the lift does less.)

When the airspeed saturates (upwind on the top of its range, downwind on the bottom) the ground
speed gives and the hold cannot restore it; the law's ``u`` is then flown as the course rate
``u V_g / v`` (:func:`path_rate`), so the path keeps the curvature ``u / v`` the law asks for and
the aircraft only falls behind (or runs ahead) along it. Turning at ``u`` whatever ``V_g``
shrank the ground circle to ``V_g / u`` upwind. With headroom the law flies ``u`` itself (the
hold restores ``V_g = v`` in 2 s, and turning at ``u`` keeps the phase); the two blend over the
last PATH_RATE_BAND of the range. Pinned on the bottom (``V_g > v``) the bank,
``V_g^2 u / (v cos c)``, is more than the still-air ``v u`` (the bank limits still clip). The
leaders' law feeds forward the scenario speed ``v``: its orbit rate ``v / R`` flown as
``V_g / R`` on a bound is the same ground circle; feeding ``V_g`` too would count it twice.

Gusts: the air velocity is continuous, so a gust moves the ground velocity at once. The hold
takes the along-course part back (2 s); the **course hold** takes the course part back: the
course error ``e`` (how far a gust has swung the course away from the one the law has been
steering, accumulated at each gust, forgotten with the same 2 s time constant) is flown out by
asking the course rate ``u - k_c e``. Without it a gust's course swing stays until the slow
formation law notices the drift it causes (a cross gust of sigma for a correlation time T
displaces the track by ~sigma T, against ~sigma / k_c with the hold). ``e`` is zero without gusts,
so in still air and in a steady wind the law is exactly the one above. It forgets ``e`` whether
or not the bank could fly it out, so a bank limit cannot wind it up.

"air" mode is today's law for comparison: course in, ``u`` applied as an air *heading* rate,
constant airspeed: ``V_a' = 0``, ``L = V_a u``.

Everything is elementwise (numpy arrays or numba scalars: arithmetic and ufuncs only), so the
agent, the numpy reference and the numba kernel run this very source.
"""

import numpy as np

from vehicles.limits import G_MPS2

MODE_GROUND = 0.0  # the ground-frame law + ground-speed hold
MODE_AIR = 1.0  # today's law: course in, u as a heading rate, constant airspeed

# The hold's gain on the ground-speed error (1/s): a 2 s time constant, slower than the bank loop,
# about what a TECS with its default 5 s time constant follows without overshoot.
GROUND_SPEED_GAIN = 0.5
# Airspeed rate the hold may ask for (m/s^2): ~0.1 g, what a small fixed wing gains in level
# flight at cruise power (and sheds easily), and the mock vehicle's airspeed slew; the hold needs ~v u sin(crab) in steady wind
# (0.6 m/s^2 for 20 m/s on a 200 m orbit at w/V = 0.3).
AIRSPEED_RATE_MAX = 1.0
# Time constant (s) with which a bound of the airspeed range is approached instead of crossed.
AIRSPEED_BOUND_TAU = 1.0
# The course hold's gain (1/s): the same 2 s time constant as the ground-speed hold, so a gust's
# swing of the ground velocity is taken back alike in both components; a 0.1 rad swing of a
# 25 m/s aircraft asks ~1.2 m/s^2 (7 deg of bank) at first.
COURSE_HOLD_GAIN = 0.5
# Airspeed (m/s) within which of a bound of its range the hold counts as saturated for
# path_rate (fully at the bound): about what the hold covers in the last second of its approach.
PATH_RATE_BAND = 1.0
CRAB_COS_MIN = 0.2  # cos(crab) floor: beyond ~78 deg of crab the aircraft cannot make its course


def wind_vector_enu(speed_mps, from_deg):
    """Velocity (east, north) m/s of a wind ``speed_mps`` blowing FROM ``from_deg`` (cw from north)."""
    rad = np.radians(from_deg)
    return -speed_mps * np.sin(rad), -speed_mps * np.cos(rad)


def crab(ground_speed, cos_chi, sin_chi, wind_x, wind_y):
    """``(V_a, cos c, sin c)``: airspeed and crab ``c = psi - chi`` of an aircraft whose ground
    velocity is ``ground_speed * (cos chi, sin chi)`` in the wind ``(wind_x, wind_y)``.

    The air velocity ``V_g a(chi) - w`` in the course frame; no atan2 (the kernel's inner loop).
    """
    along = ground_speed - (wind_x * cos_chi + wind_y * sin_chi)
    across = -(-wind_x * sin_chi + wind_y * cos_chi)  # air velocity's component to the left of chi
    airspeed = np.sqrt(along * along + across * across)
    inv = 1.0 / np.maximum(airspeed, 1e-9)
    return airspeed, along * inv, across * inv


def airspeed_rate(target_gs, ground_speed, airspeed, u, cos_c, sin_c, va_min, va_max, rate_max=AIRSPEED_RATE_MAX):
    """The ground-speed hold: airspeed rate (m/s^2) to hold ``ground_speed`` at ``target_gs`` while
    the course turns at ``u``, clipped to ``+-rate_max`` and so that the airspeed approaches its
    range ``[va_min, va_max]`` with time constant AIRSPEED_BOUND_TAU, never crossing it.

    Returns ``(rate, demand)``: the caller reports saturation where they differ.
    """
    demand = GROUND_SPEED_GAIN * (target_gs - ground_speed) * cos_c + ground_speed * u * sin_c
    low = np.maximum(-rate_max, (va_min - airspeed) / AIRSPEED_BOUND_TAU)
    high = np.minimum(rate_max, (va_max - airspeed) / AIRSPEED_BOUND_TAU)
    return np.minimum(np.maximum(demand, low), np.maximum(high, low)), demand


def lateral_accel(ground_speed, u, rate, cos_c, sin_c, lat_min, lat_max):
    """Lateral acceleration (m/s^2, + left) that turns the course at ``u`` given the airspeed rate
    ``rate`` the aircraft is getting; clipped to ``[lat_min, lat_max]`` (the bank limits)."""
    want = (ground_speed * u - rate * sin_c) / np.maximum(cos_c, CRAB_COS_MIN)
    return np.minimum(np.maximum(want, lat_min), lat_max)


def controls(mode, target_gs, ground_speed, airspeed, u, cos_c, sin_c, va_min, va_max, lat_min, lat_max):
    """``(airspeed rate, lateral acceleration, airspeed-rate demand)`` for saturated command ``u``.

    ``mode`` MODE_GROUND: the hold and the course-rate bank above. MODE_AIR: constant airspeed,
    ``u`` as a heading rate (``L = V_a u``; ``u`` is within the still-air limits, so is the bank).
    """
    rate, demand = airspeed_rate(target_gs, ground_speed, airspeed, u, cos_c, sin_c, va_min, va_max)
    lat = lateral_accel(ground_speed, u, rate, cos_c, sin_c, lat_min, lat_max)
    ground = 1.0 - mode
    return ground * rate, ground * lat + mode * airspeed * u, ground * demand


def ground_rates(ground_speed, rate, lat, cos_c, sin_c):
    """``(chi', V_g')`` from the airspeed rate and lateral acceleration, in a wind steady over the step."""
    inv = 1.0 / np.maximum(ground_speed, 1e-6)
    return (rate * sin_c + lat * cos_c) * inv, rate * cos_c - lat * sin_c


def bank_from_lateral(lat):
    """Bank (rad, MAVLink sign: + right) for lateral acceleration ``lat`` (+ left)."""
    return -np.arctan(lat / G_MPS2)


def course_hold(mode, u, course_error):
    """The course rate to fly: the law's ``u`` less the course hold's ``k_c e`` (ground mode only)."""
    return u - (1.0 - mode) * COURSE_HOLD_GAIN * course_error


def path_rate(mode, target_gs, ground_speed, airspeed, u, va_min, va_max):
    """The course rate that flies the law's command ``u`` (ground mode): ``u`` while the airspeed
    has headroom (the hold restores ``V_g = v`` within 2 s), ``u V_g / v`` with the airspeed on a
    bound of ``[va_min, va_max]`` (the path curvature ``u / v`` the law asks for, at the ground
    speed the hold cannot restore), linear in between over the last PATH_RATE_BAND of the range
    so the law stays continuous. Exactly ``u`` in air mode, at ``V_g = v`` and off the band."""
    headroom = np.minimum(va_max - airspeed, airspeed - va_min)
    pinned = np.minimum(np.maximum(1.0 - headroom / PATH_RATE_BAND, 0.0), 1.0)
    return u + (1.0 - mode) * pinned * u * (ground_speed / target_gs - 1.0)


def course_error_decay(dt_s):
    """Factor by which the course error is forgotten over ``dt_s`` (the engines hold ``e`` over a step)."""
    return np.exp(-COURSE_HOLD_GAIN * dt_s)


def step_rates(
    mode, target_gs, ground_speed, u, course_error, cos_chi, sin_chi, wind_x, wind_y, va_min, va_max, lat_min, lat_max
):
    """``(chi', V_g', V_a, lateral acceleration, airspeed-rate clip)`` of an aircraft flying the
    saturated course-rate command ``u`` with course error ``course_error`` (:func:`course_hold`):
    :func:`crab`, :func:`controls` and :func:`ground_rates`
    fused for the engines' innermost loop, with one square root and one division (the three
    reciprocals ``1/V_a``, ``1/cos c``, ``1/V_g`` from a single one). The clip is the hold's
    rate minus its demand: non-zero where the airspeed rate or range saturated it.
    """
    along = ground_speed - (wind_x * cos_chi + wind_y * sin_chi)
    across = wind_x * sin_chi - wind_y * cos_chi
    airspeed = np.sqrt(along * along + across * across)
    along_g = np.maximum(along, CRAB_COS_MIN * airspeed)
    vg_g = np.maximum(ground_speed, 1e-6)
    r = 1.0 / np.maximum(airspeed * along_g * vg_g, 1e-30)
    cos_c = along * along_g * vg_g * r
    sin_c = across * along_g * vg_g * r
    u = course_hold(mode, path_rate(mode, target_gs, ground_speed, airspeed, u, va_min, va_max), course_error)
    rate, demand = airspeed_rate(target_gs, ground_speed, airspeed, u, cos_c, sin_c, va_min, va_max)
    want = (ground_speed * u - rate * sin_c) * (airspeed * airspeed * vg_g * r)
    ground = 1.0 - mode
    lat = ground * np.minimum(np.maximum(want, lat_min), lat_max) + mode * airspeed * u
    rate = ground * rate
    dchi = (rate * sin_c + lat * cos_c) * (airspeed * along_g * r)
    return dchi, rate * cos_c - lat * sin_c, airspeed, lat, rate - ground * demand
