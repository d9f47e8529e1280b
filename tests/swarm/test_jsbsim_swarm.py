"""Full stack on JSBSim: router, three c172x vehicle processes and their agents, real zenoh.

A short CI run of config/jsbsim_pair.toml at 10x (beyond that a 2-core host stall trips the
timeouts): the leader starts on its orbit and the followers on theirs, so what is tested is that
real dynamics (roll lag, speed and altitude loops, the turn-rate trim) *hold* the formation the
guidance law asks for. Readiness comes from announcements and liveliness, never a sleep.
"""

import numpy as np
import pytest

from tests.swarm.shared import fly_jsbsim_swarm

pytest.importorskip("jsbsim")
pytestmark = [pytest.mark.integration, pytest.mark.slow]

K = 10.0
DURATION_S = 150.0  # vehicle seconds under agent control
LEADER_RADIUS_TOL = 0.01
FOLLOWER_TOL = 0.03  # "a few percent" of v_i/|omega| and omega


def test_jsbsim_swarm_holds_the_leader_orbit_and_the_followers_approach_their_radii(tmp_path):
    # Arrange, Act
    plan, summary, tracks, _ = fly_jsbsim_swarm("jsbsim_pair", K, DURATION_S, tmp_path)
    # Assert
    rows = {v["id"]: v for v in summary["vehicles"]}
    assert set(rows) == {1, 2, 3}
    leader = rows[1]
    omega = leader["turn_rate_expected"]
    assert omega == pytest.approx(32.0 / 280.0, abs=1e-4)  # the summary rounds to 4 decimals
    assert leader["radius_final"] == pytest.approx(280.0, rel=LEADER_RADIUS_TOL)
    # held all along the last half, not only at the end
    tr = tracks[1]
    late = tr.t - tr.t[0] > DURATION_S / 2
    assert np.max(np.abs(np.hypot(tr.x[late], tr.y[late]) / 280.0 - 1.0)) < LEADER_RADIUS_TOL
    for vid, speed in ((2, 30.0), (3, 34.0)):
        v = rows[vid]
        assert (v["out_neighbour"], v["root_leader"]) == (plan.vehicle(vid).out_neighbour, 1)
        assert v["radius_expected"] == pytest.approx(speed * 280.0 / 32.0, rel=1e-3)
        assert v["radius_final"] == pytest.approx(v["radius_expected"], rel=FOLLOWER_TOL)
        assert v["turn_rate_final"] == pytest.approx(omega, rel=FOLLOWER_TOL)
    assert summary["backend"] == "swarm-jsbsim" and summary["duration"] >= DURATION_S
