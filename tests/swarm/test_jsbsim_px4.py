"""A mixed fleet on JSBSim (config/jsbsim_px4.toml): aircraft 2 is a PX4 c172x, flown OFFBOARD with
attitude + thrust setpoints while the agent holds its speed and height itself; 1 and 3 are
ArduPlanes in GUIDED. Router, three JSBSim vehicle processes, their agents, real zenoh; readiness
from announcements and liveliness. Aircraft 3 starts 30° off its phase, so the swarm converges in
flight. Judged by the summary and the PX4 vehicle's own .tlog (docs/reference/px4.md)."""

import pytest
from pymavlink import mavutil

from mission.agent.flightlog import latest_log, read_flight_log
from tests.swarm.shared import fly_jsbsim_swarm
from tests.swarm.test_px4_swarm import heartbeats
from vehicles.px4 import facts

pytest.importorskip("jsbsim")
pytestmark = [pytest.mark.integration, pytest.mark.slow]

# 10x met only ~50% of the agents' deadlines at load 13 on 2 cores (the PX4 then lost its
# setpoints and fell back to Return, as PX4 would); 4x met 99% at load 21.
K = 4.0
DURATION_S = 200.0  # aircraft 3 settles in ~85 s, the batch simulator says 83 s
PX4_ID = 2


def test_a_px4_c172x_flies_offboard_and_the_mixed_jsbsim_swarm_converges(tmp_path):
    # Arrange, Act
    plan, summary, _, _ = fly_jsbsim_swarm("jsbsim_px4", K, DURATION_S, tmp_path)
    # Assert: the summary's own judgement, and who flew what
    rows = {v["id"]: v for v in summary["vehicles"]}
    why = {i: (r["radius_final"], r["radius_expected"], r["mode"], r["deadlines_met"]) for i, r in rows.items()}
    assert summary["converged"], why
    assert {i: r["autopilot"] for i, r in rows.items()} == {1: "arduplane", 2: "px4", 3: "arduplane"}
    assert {i: r["mode"] for i, r in rows.items()} == {1: "GUIDED", 2: "OFFBOARD", 3: "GUIDED"}
    omega = rows[1]["turn_rate_expected"]
    assert rows[PX4_ID]["turn_rate_final"] == pytest.approx(omega, rel=0.01)
    # The agent's own hold kept the PX4's speed and height over the last half (PX4's TECS is
    # bypassed by an attitude setpoint): before the c172x's airspeed loop was damped, it swung
    # +-2.5 m/s and sat 3 m low.
    spec = plan.scenario.vehicle(PX4_ID)
    _, log, _ = read_flight_log(latest_log(tmp_path, PX4_ID))
    late = [r for r in log if r["t"] > DURATION_S / 2]
    assert max(abs(r["speed"] - spec.speed_mps) for r in late) < 0.5
    assert max(abs(r["z"] - spec.altitude_m) for r in late) < 2.0
    # The vehicle said PX4 and OFFBOARD in every heartbeat once the agent had switched
    beats = heartbeats(tmp_path, PX4_ID)
    assert {a for _, a, _ in beats} == {mavutil.mavlink.MAV_AUTOPILOT_PX4}
    first = next(i for i, (_, _, mode) in enumerate(beats) if mode == facts.OFFBOARD)
    flown = [mode for t, _, mode in beats[first:] if t <= DURATION_S - 5.0]  # then the swarm stops the agents
    assert len(flown) > DURATION_S / 2 and set(flown) == {facts.OFFBOARD}, set(flown)
