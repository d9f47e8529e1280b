"""Lemma 1 circle-circle (CC) path onto an orbit about the target, and orbit-direction choice.

The second circle of the paper's CC path is the orbit itself (centre = target, radius R,
direction s = +1 CCW / -1 CW). The first circle starts at the vehicle's oriented point and is
tangent to the orbit with matching direction of travel. Writing its signed radius rho
(rho > 0: left/CCW turn, centre at p + rho*n, n the left normal of the heading), tangency with
matching direction requires |o_A - T| = |rho - s*R|, which is linear in rho:

    rho = (R^2 - |d|^2) / (2 (d.n + s R)),   d = p - T.

So the CC path is unique for a given (R, s) — the position of B on the orbit does not matter,
as docs/guides/paper-findings.md found. We work with the curvature kappa = 1/rho, which stays finite when the first
arc degenerates into a straight line (d.n = -sR).
"""

import numpy as np

from mission.guidance.angles import TWO_PI, wrap

# Below this fraction of R^2 the start point is on the orbit circle itself: the CC arc
# degenerates (radius -> 0 unless already tangent) and the curvature is clamped instead of
# dividing by ~zero; the leader law hands over to orbit hold there anyway.
_DEGENERATE_FRACTION = 1e-9


def cc_curvature(x, y, gamma, target_x, target_y, radius, direction):
    """Signed curvature (1/m, + left) of the CC path's first arc from (x, y, gamma).

    ``direction`` is +1 for a CCW orbit, -1 for CW. Elementwise.
    """
    return cc_curvature_unit(x, y, np.cos(gamma), np.sin(gamma), target_x, target_y, radius, direction)


def cc_curvature_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction):
    """:func:`cc_curvature` with the heading given as its cos/sin (the batch kernel has them)."""
    dx = x - target_x
    dy = y - target_y
    d_dot_n = -dx * sin_gamma + dy * cos_gamma
    num = 2.0 * (d_dot_n + direction * radius)
    den = radius * radius - (dx * dx + dy * dy)
    floor = _DEGENERATE_FRACTION * radius * radius
    den_safe = np.copysign(np.maximum(np.abs(den), floor), den)
    return num / den_safe


def cc_arc_turn_rate(x, y, gamma, speed, target_x, target_y, radius, direction):
    """Turn rate (rad/s, + left) that flies the CC path's first arc at ``speed``."""
    return speed * cc_curvature(x, y, gamma, target_x, target_y, radius, direction)


def cc_arc_turn_rate_unit(x, y, cos_gamma, sin_gamma, speed, target_x, target_y, radius, direction):
    """:func:`cc_arc_turn_rate` with the heading given as its cos/sin."""
    return speed * cc_curvature_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction)


def orbit_turn_rate(speed, radius, direction):
    """Steady orbit turn rate omega = s*v/R (rad/s, + left)."""
    return direction * speed / radius


def cc_junction_normal_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction, kappa):
    """Unit vector from the target along the line of both centres, ``(o_A - T) / (rho - s R)``.

    The junction with the orbit is ``T - s R n_t``; the junction heading h has ``n_t`` as its
    left normal. Written as ``(kappa d + n) / (1 - s R kappa)`` (``o_A = p + n/kappa``) it stays
    exact when the first arc is nearly straight (``kappa -> 0``: ``n_t -> n``), where going
    through the arc's centre loses every digit. Elementwise.
    """
    den = 1.0 - direction * radius * kappa
    floor = _DEGENERATE_FRACTION
    den_safe = np.copysign(np.maximum(np.abs(den), floor), den)  # 0 only on the orbit itself
    ntx = (kappa * (x - target_x) - sin_gamma) / den_safe
    nty = (kappa * (y - target_y) + cos_gamma) / den_safe
    return ntx, nty


def cc_arc_angle_length_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction, kappa):
    """(angle turned in rad, in [0, 2 pi); length in m) of the CC path's first arc of curvature
    ``kappa`` (:func:`cc_curvature_unit`) from (x, y, heading cos/sin) to the orbit. Elementwise.

    The length is ``angle/|kappa|``, except up to half a turn, where it is taken from the chord
    (``chord * (a/2)/sin(a/2)``): a near-straight first leg has a tiny angle over a tiny
    curvature, and the chord keeps its digits. Nothing here branches, so it compiles for numba.
    """
    ntx, nty = cc_junction_normal_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction, kappa)
    # Junction heading's unit vector (n_t is its left normal), measured from the start heading.
    hx, hy = nty, -ntx
    turn = np.arctan2(cos_gamma * hy - sin_gamma * hx, cos_gamma * hx + sin_gamma * hy)
    angle = np.mod(np.sign(kappa) * turn, TWO_PI)
    chord = np.hypot(target_x - direction * radius * ntx - x, target_y - direction * radius * nty - y)
    half = 0.5 * angle
    by_chord = chord * (half / np.maximum(np.sin(half), 1e-300) + (half == 0.0))
    by_angle = angle / np.maximum(np.abs(kappa), 1e-300)
    short = (angle <= np.pi) * 1.0
    return angle, short * by_chord + (1.0 - short) * by_angle


def cc_path(x, y, gamma, target_x, target_y, radius, direction):
    """Full CC geometry for one or many start points.

    Returns a dict of arrays: ``curvature`` (1/m), ``centre_x``/``centre_y`` of the first arc
    (nan when it is a straight line), ``tangent_x``/``tangent_y`` and ``tangent_heading`` where
    the path joins the orbit, ``arc_angle`` (rad, >= 0, turned on the first arc; nan for a
    straight first leg) and ``arc_length`` (m, finite for a straight leg too).
    """
    c, s = np.cos(gamma), np.sin(gamma)
    kappa = cc_curvature_unit(x, y, c, s, target_x, target_y, radius, direction)
    straight = np.abs(kappa) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(straight, np.nan, 1.0 / np.where(straight, 1.0, kappa))
    cx, cy = x - rho * s, y + rho * c
    ntx, nty = cc_junction_normal_unit(x, y, c, s, target_x, target_y, radius, direction, kappa)
    arc, length = cc_arc_angle_length_unit(x, y, c, s, target_x, target_y, radius, direction, kappa)
    return {
        "curvature": kappa,
        "centre_x": cx,
        "centre_y": cy,
        "tangent_x": target_x - direction * radius * ntx,
        "tangent_y": target_y - direction * radius * nty,
        "tangent_heading": wrap(np.arctan2(-ntx, nty)),  # n = (-sin h, cos h)  =>  h = atan2(-n_x, n_y)
        "arc_angle": np.where(straight, np.nan, arc),
        "arc_length": length,
    }


def direction_feasibility(x, y, gamma, speed, target_x, target_y, radius, u_min, u_max, margin=0.0):
    """For CCW (+1) and CW (-1): the arc rate, orbit rate and whether both are inside the limits.

    Scalars in, a dict ``{+1: (arc_rate, orbit_rate, feasible, utilisation), -1: ...}`` out.
    ``utilisation`` is the largest fraction of the relevant-side limit used (lower is better).
    ``margin`` shrinks the limits (fraction) so that 'feasible' leaves room for disturbances.
    """
    out = {}
    lo, hi = u_min * (1.0 - margin), u_max * (1.0 - margin)
    for s in (1.0, -1.0):
        arc = float(cc_arc_turn_rate(x, y, gamma, speed, target_x, target_y, radius, s))
        orbit = float(orbit_turn_rate(speed, radius, s))
        feasible = bool(lo <= arc <= hi and lo < orbit < hi)
        util = max(_utilisation(arc, u_min, u_max), _utilisation(orbit, u_min, u_max))
        out[int(s)] = (arc, orbit, feasible, util)
    return out


def _utilisation(u, u_min, u_max):
    return u / u_max if u >= 0 else u / u_min
