"""Full stack on five different JSBSim airframes (config/jsbsim_mixed.toml): c172x leader, J3Cub,
c172p (damaged right aileron), c172r and c182 followers, each with the gains identified from its
own model at start-up. Router, vehicle processes, agents, real zenoh; readiness from
announcements and liveliness. The swarm must converge (the summary's own judgement) and every
follower end on its v_i/|omega| orbit behind the right leader."""

import pytest

from mission.scenario import load_scenario
from tests.conftest import CONFIG
from tests.swarm.shared import fly_jsbsim_swarm

pytest.importorskip("jsbsim")
pytestmark = [pytest.mark.integration, pytest.mark.slow]

# 10x failed now and then on a busy 2-core machine (every radius within 0.3%, not converged), and
# so did 5x once in CI (2026-12-17): a 16 s wall burst of load on the machine near the end made
# every aircraft miss 1-3% of its ticks for 80 vehicle seconds, and aircraft 5 was thrown off its
# orbit inside the settle window. At 3x the same burst covers 48 vehicle seconds with more CPU to spare.
K = 3.0
# Vehicle seconds. Aircraft 4 starts ~40° off its phase and 5 settles behind it: 5 took 119 s in
# one lone run here and 181 s in the next, so 240 s (judged on its last 24 s) was marginal and
# failed now and then; 360 s leaves the settle test (last 36 s) a margin of 140 s or more.
DURATION_S = 360.0
FOLLOWER_TOL = 0.03


def test_mixed_airframes_converge_through_the_full_stack(tmp_path):
    # Arrange
    assert len({v.aircraft for v in load_scenario(CONFIG / "jsbsim_mixed.toml").vehicles}) >= 4
    # Act
    plan, summary, _, _ = fly_jsbsim_swarm("jsbsim_mixed", K, DURATION_S, tmp_path)
    # Assert
    rows = {v["id"]: v for v in summary["vehicles"]}
    assert set(rows) == {1, 2, 3, 4, 5}
    keys = (
        "id",
        "converged",
        "radius_final",
        "radius_expected",
        "turn_rate_final",
        "turn_rate_expected",
        "t_converged",
    )
    assert summary["converged"], [{k: r.get(k) for k in (*keys, "deadlines_met")} for r in rows.values()]
    omega = rows[1]["turn_rate_expected"]
    for vid in (2, 3, 4, 5):
        v = rows[vid]
        assert v["root_leader"] == 1
        assert v["radius_final"] == pytest.approx(v["radius_expected"], rel=FOLLOWER_TOL)
        assert v["turn_rate_final"] == pytest.approx(omega, rel=FOLLOWER_TOL)
