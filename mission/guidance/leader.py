"""Closed-loop leader law: fly the Lemma 1 CC path onto the orbit, then hold the orbit.

Join phase: the CC path is re-planned from the *current* state at every evaluation. On ideal
kinematics the re-planned first arc is the arc already being flown, so this reproduces the
paper's open-loop path exactly; with roll lag, speed changes or wind the leader simply flies
the CC path from wherever it now is (no stale plan to chase).

Hold phase: a Lyapunov vector field about the target (course demand
chi_d = phi + s*(pi/2 + atan(k_r*(r - R)/R)), phi the bearing of the vehicle from the target)
plus the orbit feed-forward s*v/R. Linearised about the orbit it is a damped oscillator with
natural frequency sqrt(1 + k_chi*k_r/Omega)*Omega and damping set by k_chi; gains are given in
units of the orbit rate Omega = v/R so one set works for a 20 m orbit at 28 m/s and a 300 m
orbit at 30 m/s alike. The CC re-plan degenerates on the orbit circle itself (0/0), which is
why the hand-over exists.

Hand-over join -> hold when within ``JOIN_BAND`` of R and ``JOIN_HEADING`` of the orbit
tangent; back to join only if pushed beyond ``REJOIN_BAND`` (hysteresis, no chattering).
Phases are floats (0 join, 1 hold) so the law stays elementwise and numba-compilable.
"""

import numpy as np

from mission.guidance.angles import wrap
from mission.guidance.cc_path import cc_arc_turn_rate

PHASE_JOIN = 0.0
PHASE_HOLD = 1.0

JOIN_BAND = 0.05  # |r - R| / R
JOIN_HEADING = 0.25  # rad from the orbit tangent
REJOIN_BAND = 0.5  # |r - R| / R

HOLD_K_CHI = 2.0  # course-error gain, in units of Omega = v/R (1/s per Omega)
HOLD_K_R = 1.0  # radial-error gain of the vector field (dimensionless)


def orbit_errors(x, y, gamma, target_x, target_y, radius, direction):
    """(radial error r - R in m, course error gamma - tangent heading in rad)."""
    dx = x - target_x
    dy = y - target_y
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    return r - radius, wrap(gamma - (phi + direction * 0.5 * np.pi))


def leader_next_phase(phase, x, y, gamma, target_x, target_y, radius, direction):
    """Phase after one control step (0 join, 1 hold). Elementwise."""
    radial, course = orbit_errors(x, y, gamma, target_x, target_y, radius, direction)
    rel = np.abs(radial) / radius
    joined = np.logical_and(rel < JOIN_BAND, np.abs(course) < JOIN_HEADING)
    keep = np.logical_and(phase >= 0.5, rel < REJOIN_BAND)
    return np.logical_or(joined, keep) * 1.0


def orbit_hold_turn_rate(x, y, gamma, speed, target_x, target_y, radius, direction,
                         k_chi=HOLD_K_CHI, k_r=HOLD_K_R):
    """Vector-field orbit hold (rad/s, + left), unsaturated."""
    dx = x - target_x
    dy = y - target_y
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    omega = direction * speed / radius
    chi_d = phi + direction * (0.5 * np.pi + np.arctan(k_r * (r - radius) / radius))
    return omega + k_chi * np.abs(omega) * wrap(chi_d - gamma)


def leader_turn_rate(phase, x, y, gamma, speed, target_x, target_y, radius, direction, u_min, u_max):
    """Saturated leader command (rad/s, + left) for the current phase. Elementwise."""
    join = cc_arc_turn_rate(x, y, gamma, speed, target_x, target_y, radius, direction)
    hold = orbit_hold_turn_rate(x, y, gamma, speed, target_x, target_y, radius, direction)
    w = np.minimum(np.maximum(phase, 0.0), 1.0)
    demand = (1.0 - w) * join + w * hold
    return np.minimum(np.maximum(demand, u_min), u_max)
