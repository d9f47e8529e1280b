"""Random scenarios for Monte Carlo studies (one leader, followers in a box, paper-like limits)."""

import numpy as np

from mission.plan import Plan, build_plan
from mission.scenario import scenario_from_dict


def random_plans(
    n_scenarios: int,
    per_scenario: int = 5,
    seed: int = 0,
    box_m: float = 100.0,
    c1: float = 1.0,
    c2: float = 0.9,
    graph: str = "nearest-connected",
) -> list[Plan]:
    """``n_scenarios`` independent scenes: leader 1 at 28 m/s on a 20 m orbit, followers at
    15-40 m/s, all placed uniformly in a ``box_m`` square about the target, limits [-8, +4] rad/s."""
    rng = np.random.default_rng(seed)
    half = box_m / 2

    def point():
        return [float(c) for c in rng.uniform(-half, half, 2)]

    plans = []
    for k in range(n_scenarios):
        vehicles = [
            {
                "id": 1,
                "role": "leader",
                "position": point(),
                "gamma": float(rng.uniform(-np.pi, np.pi)),
                "speed": 28.0,
                "orbit_radius": 20.0,
            }
        ]
        for vid in range(2, per_scenario + 1):
            vehicles.append(
                {
                    "id": vid,
                    "role": "follower",
                    "position": point(),
                    "gamma": float(rng.uniform(-np.pi, np.pi)),
                    "speed": float(rng.uniform(15, 40)),
                }
            )
        raw = {
            "schema": 1,
            "name": f"mc{k}",
            "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
            "guidance": {"c1": c1, "c2": c2, "graph": graph},
            "defaults": {"turn_rate_limits": [-8.0, 4.0]},
            "vehicle": vehicles,
        }
        plans.append(build_plan(scenario_from_dict(raw, source=f"<monte-carlo {k}>")))
    return plans
