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

Approach: when the CC arc from the current state needs more turn than the limits allow (e.g.
starting near the target, heading outward, with a tight orbit), re-planning a saturated CC
path does not converge — each re-plan flips the arc and the leader wanders (a property test
found this). The leader then flies the vector field, which joins from anywhere within the
limits, until a CC arc fits again with 10% to spare (hysteresis), and then flies the CC path.
The same applies when the unique CC path is absurdly long: ``CC_MAX_DETOUR`` below.
Phases are floats (0 join, 1 hold, 2 approach) so the law stays elementwise and
numba-compilable; the vector field serves both hold and approach.

What went wrong before (hypothesis found the starts; tests/guidance/test_leader.py keeps them):

- From (231, -258), heading -0.5 rad, 25 m/s, R 150 m, +-35 deg, the leader did not settle
  8-10 m off the orbit, and the join band was not to blame: it flew a CC path that was valid but
  absurd. The CC solution there is a loop nearly a full turn round the orbit, touching it
  internally: first a 1.42 km right loop of 8.6 km, refused only just by the width bound then
  used (radius <= 4 x max(R, r) = 1.39 km); 0.9 s of approach later it had flipped through
  the straight-line case (d.n = -s R) to a 1.24 km left loop of 7.4 km, accepted, and flown
  for 285 s of the 300. The leader reached hold at 3 m and 0.23 rad with 5 s left, still
  settling ("8-10 m off"), or, from 233, not at all. The width bound also threw the leader out
  of good CC arcs part-way (r shrinks along an arc, its radius does not), so it cycled
  join/approach up to 27 times. Now the bound is on the arc's *length*,
  ``L <= r + CC_MAX_DETOUR*R``: a detour of at most one orbit circumference beyond the distance
  to the target. Along a flown arc L falls at v and r at most at v, so an accepted arc stays
  accepted, and the loop (7.4 km vs 1.3 km) is refused.
- With a weak side (35 deg left, 12 deg right: 300 m tightest right circle at 25 m/s), 8-10 %
  of starts never joined: the vector field turned the shorter way, i.e. a large error to the
  weak side slowly right, and the leader circled right at 300 m about the target with its
  course demand (which turns with its bearing from the target) turning as fast as it did,
  forever. The field now turns the way that is quicker at full rate, but never more than half
  a turn against the orbit direction (:func:`~mission.guidance.angles.turn_error`): always the
  quicker way locks a weak-side orbit the same way in a tight strong-side circle. With
  symmetric limits this is ``wrap`` bit for bit, and the paper's cases never leave the join
  and hold phases' small errors: their trajectories are unchanged to the last bit.
"""

import numpy as np

from mission.guidance.angles import saturate, turn_error, wrap
from mission.guidance.cc_path import cc_arc_angle_length_unit, cc_arc_turn_rate_unit, cc_curvature_unit

PHASE_JOIN = 0.0
PHASE_HOLD = 1.0
PHASE_APPROACH = 2.0

JOIN_BAND = 0.05  # |r - R| / R
JOIN_HEADING = 0.25  # rad from the orbit tangent
REJOIN_BAND = 0.5  # |r - R| / R
ARC_REENTRY = 0.9  # approach -> join once the CC arc needs at most this fraction of the limit
CC_MAX_DETOUR = 2.0 * np.pi  # longest first arc worth flying: distance to the target + this x R

HOLD_K_CHI = 2.0  # course-error gain, in units of Omega = v/R (1/s per Omega)
HOLD_K_R = 1.0  # radial-error gain of the vector field (dimensionless)


def orbit_errors(x, y, gamma, target_x, target_y, radius, direction):
    """(radial error r - R in m, course error gamma - tangent heading in rad)."""
    dx = x - target_x
    dy = y - target_y
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    return r - radius, wrap(gamma - (phi + direction * 0.5 * np.pi))


def leader_next_phase(phase, x, y, gamma, speed, target_x, target_y, radius, direction, u_min, u_max):
    """Phase after one control step (0 join, 1 hold, 2 approach). Elementwise."""
    return leader_next_phase_unit(
        phase, x, y, gamma, np.cos(gamma), np.sin(gamma), speed, target_x, target_y, radius, direction, u_min, u_max
    )


def leader_next_phase_unit(
    phase, x, y, gamma, cos_gamma, sin_gamma, speed, target_x, target_y, radius, direction, u_min, u_max
):
    """:func:`leader_next_phase` with the heading's cos/sin given as well (the batch kernel)."""
    radial, course = orbit_errors(x, y, gamma, target_x, target_y, radius, direction)
    rel = np.abs(radial) / radius
    joined = np.logical_and(rel < JOIN_BAND, np.abs(course) < JOIN_HEADING)
    in_hold = np.logical_and(phase >= 0.5, phase < 1.5)
    hold = np.logical_or(joined, np.logical_and(in_hold, rel < REJOIN_BAND)) * 1.0
    kappa = cc_curvature_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction)
    arc = speed * kappa
    used = np.maximum(arc / u_max, arc / u_min)  # fraction of the limit on the arc's side
    threshold = 1.0 - (1.0 - ARC_REENTRY) * (phase >= 1.5)
    _, length = cc_arc_angle_length_unit(x, y, cos_gamma, sin_gamma, target_x, target_y, radius, direction, kappa)
    short_enough = length <= np.hypot(x - target_x, y - target_y) + threshold * CC_MAX_DETOUR * radius
    arc_fits = np.logical_and(used <= threshold, short_enough) * 1.0
    return hold * PHASE_HOLD + (1.0 - hold) * (1.0 - arc_fits) * PHASE_APPROACH


def orbit_hold_turn_rate(
    x, y, gamma, speed, target_x, target_y, radius, direction, u_min, u_max, k_chi=HOLD_K_CHI, k_r=HOLD_K_R
):
    """Vector-field orbit hold (rad/s, + left), unsaturated.

    The course error is turned the way that is quicker under the limits (:func:`turn_error`),
    not the shorter way: with a weak side, a large error to that side is turned through the
    strong side, else the leader can circle at its weak-side radius forever (see module doc).
    """
    dx = x - target_x
    dy = y - target_y
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    omega = direction * speed / radius
    chi_d = phi + direction * (0.5 * np.pi + np.arctan(k_r * (r - radius) / radius))
    return omega + k_chi * np.abs(omega) * turn_error(chi_d - gamma, u_min, u_max, direction)


def leader_demand(phase, x, y, gamma, cos_gamma, sin_gamma, speed, target_x, target_y, radius, direction, u_min, u_max):
    """Unsaturated leader demand (rad/s, + left) for the current phase: the one phase dispatch.

    Join (0) flies the re-planned CC arc; hold (1) and approach (2) fly the vector field.
    Written as a blend, not a branch, so it stays elementwise (the phase is an array in the
    numpy reference); for the phases' values it picks exactly one term.
    """
    join = cc_arc_turn_rate_unit(x, y, cos_gamma, sin_gamma, speed, target_x, target_y, radius, direction)
    hold = orbit_hold_turn_rate(x, y, gamma, speed, target_x, target_y, radius, direction, u_min, u_max)
    w = np.minimum(np.maximum(phase, 0.0), 1.0)
    return (1.0 - w) * join + w * hold


def leader_turn_rate(phase, x, y, gamma, speed, target_x, target_y, radius, direction, u_min, u_max):
    """Saturated leader command (rad/s, + left) for the current phase. Elementwise."""
    demand = leader_demand(
        phase, x, y, gamma, np.cos(gamma), np.sin(gamma), speed, target_x, target_y, radius, direction, u_min, u_max
    )
    return saturate(demand, u_min, u_max)
