"""`orbit_direction = "auto"`: Theorem 3 for the whole tree ranks before the leader's CC arc.

A leader whose CC arc does not fit joins by its vector field (`mission check` says INFO), but no
gains fix a follower whose orbit rate is outside its limits. The built-in's aircraft 3 banks 35°
left and 12° right, so it can fly only the CCW orbit; with the leader's start heading perturbed,
about half the scenes have a CCW arc that does not fit the leader, and the old ranking then
flipped to CW (half of `mission sweep --compare-designed`'s scenes were dropped for Theorem 3).
"""

import dataclasses
import math

from mission.guidance.cc_path import direction_feasibility
from mission.plan import build_plan
from mission.scenario import load_scenario
from mission.sweep.scenes import perturb, scene_rng

BUILTIN = "mission/scenario/builtin.toml"


def test_perturbed_builtin_scenes_keep_a_direction_every_follower_can_hold():
    sc = load_scenario(BUILTIN)
    sc = dataclasses.replace(sc, guidance=dataclasses.replace(sc.guidance, c1=0.05, c2=0.1))
    arc_misfits = 0
    for k in range(24):
        plan = build_plan(perturb(sc, scene_rng(0, k), 10.0, math.pi))
        leader = plan.vehicle(1)
        for vp in plan.vehicles:
            lo, hi = sc.vehicle(vp.id).turn_rate_limits
            assert lo < vp.omega_root < hi, (k, vp.id)
        spec = plan.scenario.vehicle(1)
        feas = direction_feasibility(
            *spec.position_m, spec.gamma_rad, spec.speed_mps, 0.0, 0.0, leader.orbit_radius, *spec.turn_rate_limits
        )
        arc_misfits += not feas[leader.orbit_direction][2]
    assert arc_misfits > 0  # the case the ranking is about occurred
