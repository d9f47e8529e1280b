"""A MAVLink client we did not write (MAVSDK, whose wheel ships the C++ core) sees a sane
fixed-wing on the mock and can fly it by hand: arm, mode change."""

import math
import time

import pytest

from mission.link.frames import EnuFrame
from mission.scenario import load_scenario
from tests.conftest import CONFIG

from .vehicle_process import vehicle_process

mavsdk = pytest.importorskip("mavsdk", reason="MAVSDK-Python (pip install mavsdk) is the third-party client")
pytestmark = pytest.mark.integration


def wait_until(fn, timeout_s=10.0):
    """MAVSDK's getters return the latest value; poll until it satisfies the check."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = fn()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(0.05)


@pytest.mark.parametrize(
    "scenario_name, backend",
    [
        ("case1.toml", "mock"),
        pytest.param("jsbsim_realistic.toml", "jsbsim", marks=pytest.mark.slow),
    ],
)
def test_mavsdk_reads_a_fixed_wing_with_a_sane_position_and_can_arm_it(scenario_name, backend):
    from mavsdk import Autopilot, ComponentType, Configuration, Mavsdk, Vehicle
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import Telemetry

    scenario = load_scenario(CONFIG / scenario_name)
    spec = scenario.vehicle(3)
    frame = EnuFrame.from_origin(scenario.world.origin)
    with vehicle_process("--backend", backend, scenario=scenario_name, vehicle_id=3) as (_proc, port, _line):
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            assert sdk.add_any_connection(f"udpout://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
            system = sdk.first_autopilot(10.0)
            assert system is not None, "MAVSDK found no autopilot"
            assert system.get_system_id() == 3
            assert system.autopilot_type() == Autopilot.ARDUPILOT
            assert system.vehicle_type() == Vehicle.FIXED_WING
            telemetry = Telemetry(system)
            position = wait_until(lambda: (p := telemetry.position()) and math.isfinite(p.latitude_deg) and p)
            east, north, up = frame.to_enu(position.latitude_deg, position.longitude_deg, position.absolute_altitude_m)
            assert abs(east - spec.position_m[0]) < 5 * spec.speed_mps  # within seconds of flight of its start
            assert abs(north - spec.position_m[1]) < 5 * spec.speed_mps
            assert position.relative_altitude_m == pytest.approx(spec.altitude_m, abs=0.5)
            assert telemetry.heading().heading_deg == pytest.approx(spec.course_deg, abs=0.5)
            # ...and it flies: the ground station sees it move at its airspeed.
            v = wait_until(lambda: (n := telemetry.velocity_ned()) and math.hypot(n.north_m_s, n.east_m_s) > 1 and n)
            assert math.hypot(v.north_m_s, v.east_m_s) == pytest.approx(spec.speed_mps, abs=2.0)
            start = (position.latitude_deg, position.longitude_deg)
            moved = wait_until(lambda: (p := telemetry.position()) and (p.latitude_deg, p.longitude_deg) != start)
            assert moved
            Action(system).arm()
            assert wait_until(telemetry.armed)
            Action(system).return_to_launch()
            assert wait_until(lambda: telemetry.flight_mode() == 5)  # MAVSDK FlightMode.RETURN_TO_LAUNCH
        finally:
            sdk.destroy()
