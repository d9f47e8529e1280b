import math

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from mission.guidance.cc_path import cc_path, direction_feasibility
from mission.guidance.radii import proposition1_radius

coords = st.floats(-200, 200)
headings = st.floats(-math.pi, math.pi)
radii = st.floats(5, 150)
dirs = st.sampled_from([1.0, -1.0])


def _fly_arc(x, y, g, kappa, angle, n=400):
    """Integrate the first arc exactly (constant curvature) through ``angle`` radians."""
    rho = 1.0 / kappa
    turn = np.sign(kappa) * angle
    cx, cy = x - rho * math.sin(g), y + rho * math.cos(g)
    g_end = g + turn
    return cx + rho * math.sin(g_end), cy - rho * math.cos(g_end), g_end


@given(coords, coords, headings, radii, dirs)
def test_cc_path_is_tangent_and_continuous(x, y, g, R, s):
    p = cc_path(x, y, g, 0.0, 0.0, R, s)
    kappa = float(p["curvature"])
    assume(abs(kappa) > 1e-6 and abs(abs(1 / kappa) - R) > 1e-3 * R)
    assume(abs(math.hypot(x, y) - R) > 1e-3 * R)
    tx, ty, th = float(p["tangent_x"]), float(p["tangent_y"]), float(p["tangent_heading"])
    # The junction lies on the orbit...
    assert math.isclose(math.hypot(tx, ty), R, rel_tol=1e-6)
    # ...on the first circle...
    cx, cy = float(p["centre_x"]), float(p["centre_y"])
    assert math.isclose(math.hypot(tx - cx, ty - cy), abs(1 / kappa), rel_tol=1e-6)
    # ...where the orbit's direction of travel is the junction heading (tangency, same sense).
    orbit_heading = math.atan2(ty, tx) + s * math.pi / 2
    assert abs(math.remainder(th - orbit_heading, 2 * math.pi)) < 1e-6
    # Flying the first arc from the start point ends exactly at the junction, with that heading:
    # position and heading are continuous.
    ex, ey, eg = _fly_arc(x, y, g, kappa, float(p["arc_angle"]))
    scale = max(R, abs(1 / kappa))
    assert math.hypot(ex - tx, ey - ty) < 1e-6 * scale
    assert abs(math.remainder(eg - th, 2 * math.pi)) < 1e-6
    # ...and its length is the angle it turns over the curvature.
    assert math.isclose(float(p["arc_length"]), float(p["arc_angle"]) / abs(kappa), rel_tol=1e-6)


@given(coords, coords, headings, radii, dirs, st.floats(-1e-7, 1e-7))
def test_cc_arc_length_stays_exact_as_the_first_arc_straightens(x, y, g, R, s, tilt):
    # Start on the line tangent to the orbit ahead (d.n = -s R: a straight first leg), tilted a
    # hair: the curvature -> 0 and the arc -> the segment to the tangent point, whose length the
    # angle/curvature quotient would lose.
    assume(math.hypot(x, y) > R * 1.01)
    phi, r = math.atan2(y, x), math.hypot(x, y)
    # Heading such that the left normal n has d.n = -s R: the tangent line's heading.
    g = phi + s * (math.pi / 2 + math.acos(R / r)) + tilt
    p = cc_path(x, y, g, 0.0, 0.0, R, s)
    kappa, length = float(p["curvature"]), float(p["arc_length"])
    tx, ty = float(p["tangent_x"]), float(p["tangent_y"])
    assert math.isclose(math.hypot(tx, ty), R, rel_tol=1e-6)
    seg = math.sqrt(r * r - R * R)  # the tangent segment
    # Nearly straight, either way round: a first arc from a heading tilted by t off the tangent
    # turns ~2t over the segment, so its curvature is ~2t/seg (not bounded by 1/R: a start just
    # outside the orbit has a short segment).
    assert abs(kappa) < 4.0 * abs(tilt) / seg + 1e-6 / R
    assert math.isclose(length, seg, rel_tol=1e-5)


def test_spec_case2_leader6_direction_rates():
    # docs/guides/paper-findings.md: leader 6 at R = 49.28 needs a 38.9 rad/s arc for CCW, -6.42 rad/s for CW.
    f = direction_feasibility(-31.0, 33.0, 1.43, 87.0, 0.0, 0.0, 49.28, -8.0, 4.0)
    assert math.isclose(f[1][0], 38.9, abs_tol=0.05) and not f[1][2]
    assert math.isclose(f[-1][0], -6.42, abs_tol=0.01) and f[-1][2]


@given(coords, coords, headings, st.floats(5, 40), radii, st.floats(-3, -0.05), st.floats(0.05, 3))
def test_auto_direction_is_feasible_whenever_either_is(x, y, g, v, R, lo, hi):
    from mission.plan.plan import _leader_directions  # the planner's choice of direction

    f = direction_feasibility(x, y, g, v, 0.0, 0.0, R, lo, hi)

    class V:  # minimal vehicle spec for the planner
        is_leader, orbit_direction, position_m, gamma_rad, speed_mps, turn_rate_limits = (
            True,
            "auto",
            (x, y),
            g,
            v,
            (lo, hi),
        )

    class S:
        vehicles = (V,)
        wind = None  # still air: the design wind does not weigh in

        class world:
            target_m = (0.0, 0.0)

    ((s, source, _),) = _leader_directions(S, [(R, "scenario")], np.array([0]), np.array([True]))
    assert source == "auto"
    if f[1][2] or f[-1][2]:
        assert f[s][2], f"auto picked an infeasible {s} while {f} has a feasible one"


def test_proposition1_radius_rule():
    assert proposition1_radius(6, 45.277, 2.236, 1.0, 0.6667) == 45.277 + 6 * 0.6667
    assert proposition1_radius(6, 2.0, 45.0, 1.0, 0.6667) == 2.0
    assert proposition1_radius(6, 30.0, None, 2.0, 0.6667) == 15.0
