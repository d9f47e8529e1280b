"""Angle helpers. Radians; elementwise; numba-compilable."""

import numpy as np

from vehicles.limits import TWO_PI, saturate, wrap  # noqa: F401  (re-exported: their one home)

# Largest |angle| for which the polynomials below are exact to rounding. One RK4 stage of the
# batch kernel turns by at most dt*max|u| (the command is saturated), 0.08 rad for the paper's
# limits at dt = 0.01; the kernel falls back to libm when a run's limits and dt could exceed it.
SMALL_ANGLE_RAD = 0.1

# Taylor coefficients of sin(a)/a - 1 and cos(a) - 1 in powers of a^2. For |a| <= 0.1 the first
# omitted terms (a^11/11!, a^12/12!) are below 3e-18 relative: under half an ulp.
_S1, _S2, _S3, _S4 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_C1, _C2, _C3, _C4, _C5 = -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0


def turn_error(angle_rad, u_min, u_max, direction):
    """``angle_rad`` (a course error, + = turn left) as the turn a vehicle circling in
    ``direction`` (+1 left/CCW, -1 right/CW) under limits ``u_min < 0 < u_max`` should make.

    An error can be turned away either way round. Against ``direction`` the turn is taken only
    while it is also the quicker one at full rate, and never beyond half a turn: with limit
    ``w`` against and ``f`` with the direction, turning ``a`` against takes ``a/w`` and the other
    way ``(2*pi - a)/f``, so the cut is ``a* = pi * min(1, 2w/(w + f))`` and the result lies in
    ``[-a*, 2*pi - a*)`` (mirrored for ``direction = -1``). Symmetric limits give ``a* = pi``,
    i.e. :func:`wrap`. A damaged aileron (35 deg left, 12 deg right) circling left gives
    ``a* = 1.46`` rad. Why not simply the quicker way: a vehicle that circles *against* the orbit
    direction at full rate around the target drags a course field that rotates with its bearing
    along, and can stay locked in that circle forever (a property test found both locks: at the
    weak side's 300 m radius and at the strong side's 91 m one). Elementwise, numba-compilable.
    """
    left, right = 0.5 * (1.0 + direction), 0.5 * (1.0 - direction)  # exactly 1/0 or 0/1
    against = left * -u_min + right * u_max  # |limit| of a turn against the direction
    along = left * u_max + right * -u_min
    cut = np.pi * np.minimum(1.0, 2.0 * against / (against + along))
    a = direction * angle_rad
    return direction * (a - TWO_PI * np.floor((a + cut) / TWO_PI))


def los_bearing(x_from, y_from, x_to, y_to):
    """Line-of-sight bearing (rad, CCW from east, ENU) from one point to another."""
    return np.arctan2(y_to - y_from, x_to - x_from)


def sin_cosm1_small(a):
    """``(sin a, cos a - 1)`` for ``|a| <= SMALL_ANGLE_RAD`` by polynomial, no libm call.

    ``cos a - 1`` rather than ``cos a`` keeps the small correction's own precision when it is
    added to a unit vector (see :func:`rotate_small`). Elementwise.
    """
    a2 = a * a
    sin = a + a * a2 * (_S1 + a2 * (_S2 + a2 * (_S3 + a2 * _S4)))
    cosm1 = a2 * (_C1 + a2 * (_C2 + a2 * (_C3 + a2 * (_C4 + a2 * _C5))))
    return sin, cosm1


def rotate_small(cos_h, sin_h, a):
    """``(cos(h + a), sin(h + a))`` from ``(cos h, sin h)`` for ``|a| <= SMALL_ANGLE_RAD``.

    The batch kernel carries each heading's cos/sin as state and advances it by the angle one
    RK4 stage turns, instead of calling libm cos/sin of the heading at every stage; the result
    agrees with ``np.cos/np.sin(h + a)`` to a few ulp (tests/guidance check it). Elementwise.
    """
    s, cm1 = sin_cosm1_small(a)
    return cos_h + (cos_h * cm1 - sin_h * s), sin_h + (sin_h * cm1 + cos_h * s)
