"""What `mission check` passes converges in `mission sim`; what it fails does not.

Random scenes (seeded): one leader with a 100-300 m orbit anywhere within 600 m of the target,
one to three followers, bank limits of 20-45 degrees (asymmetric), half of them with gains
drawn at random (some stable, some slow, some unstable), half with the gains the stack picks.
Every scene is checked one by one and flown as one batch through the kernel `mission sim` uses.
"""

import numpy as np

from mission.check import certify, failed
from mission.plan import build_plan
from mission.scenario import scenario_from_dict
from mission.sim.run import simulate_many

DURATION_S, DT_S = 400.0, 0.02
N_SCENES = 32


def _scene(rng, k):
    bank = float(rng.uniform(20, 45))
    r0, bearing = rng.uniform(0, 600), rng.uniform(-np.pi, np.pi)
    vehicles = [
        {
            "id": 1,
            "role": "leader",
            "position": [float(r0 * np.cos(bearing)), float(r0 * np.sin(bearing))],
            "gamma": float(rng.uniform(-np.pi, np.pi)),
            "speed": float(rng.uniform(18, 30)),
            "orbit_radius": float(rng.uniform(100, 300)),
        }
    ]
    for vid in range(2, 2 + int(rng.integers(1, 4))):
        vehicles.append(
            {
                "id": vid,
                "role": "follower",
                "position": [float(c) for c in rng.uniform(-500, 500, 2)],
                "gamma": float(rng.uniform(-np.pi, np.pi)),
                "speed": float(rng.uniform(15, 30)),
            }
        )
    gains = {"c1": float(rng.uniform(0.01, 0.3)), "c2": float(rng.uniform(0.0, 0.3))} if rng.random() < 0.5 else {}
    raw = {
        "schema": 1,
        "name": f"scene{k}",
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "guidance": gains,
        "sim": {"duration": DURATION_S, "dt": DT_S},
        "defaults": {"bank_limits_deg": [bank, bank * float(rng.uniform(0.5, 1.0))]},
        "vehicle": vehicles,
    }
    return build_plan(scenario_from_dict(raw, source=f"<scene {k}>"))


def test_check_passes_exactly_the_random_scenes_that_converge_in_sim():
    rng = np.random.default_rng(20261224)
    plans = [p for p in (_scene(rng, k) for k in range(N_SCENES)) if not p.no_path]  # sim refuses those
    findings = [certify(p) for p in plans]
    passed = [not failed(f) for f in findings]
    converged = [s["converged"] for s in simulate_many(plans, DURATION_S, DT_S)]
    mismatches = [
        (p.scenario.name, ok, conv, [f.line() for f in fs if f.status == "fail"])
        for p, fs, ok, conv in zip(plans, findings, passed, converged)
        if ok != conv
    ]
    assert not mismatches, mismatches
    # Not vacuous: both verdicts occur, and so does a leader whose CC arc does not fit but flies in.
    assert 0 < sum(passed) < len(plans), passed
    assert any(f.check == "leader" and f.status == "info" for fs in findings for f in fs)


def test_leader_whose_cc_arc_does_not_fit_but_whose_approach_does_is_info():
    raw = {
        "schema": 1,
        "name": "far",
        "world": {"target": [0.0, 0.0], "origin": {"lat": 47.0, "lon": 8.0}},
        "guidance": {"c1": 0.1, "c2": 0.05},
        "sim": {"duration": 900.0, "dt": 0.01},
        "defaults": {"bank_limits_deg": [30.0, 30.0]},
        "vehicle": [
            {"id": 1, "role": "leader", "position": [300.0, 0.0], "gamma": 0.0, "speed": 25.0, "orbit_radius": 250.0},
            {"id": 2, "role": "follower", "position": [250.0, 50.0], "gamma": 0.0, "speed": 22.0},
        ],
    }
    plan = build_plan(scenario_from_dict(raw, source="far.toml"))
    (leader,) = [f for f in certify(plan) if f.check == "leader"]
    assert leader.status == "info" and not leader.data["cc_arc_fits"] and leader.data["joins"], leader.line()
    assert leader.data["arc_rate"] < leader.data["limits"][0]  # the CC arc needs more than the right limit
    assert "vector-field approach" in leader.message
    assert not failed(certify(plan))
    (summary,) = simulate_many([plan], 900.0, 0.01)
    assert summary["converged"]
