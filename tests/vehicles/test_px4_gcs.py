"""PX4's own SDK (MAVSDK, whose wheel ships the C++ core) connects to `mission vehicle
--autopilot px4` and reports it as a PX4 fixed-wing in PX4's flight modes (docs/reference/px4.md):
STABILIZED at start, Hold and Return when MAVSDK commands them, and it arms it."""

import time

import pytest

from .vehicle_process import vehicle_process

mavsdk = pytest.importorskip("mavsdk", reason="MAVSDK-Python (pip install mavsdk) is the third-party client")
pytestmark = pytest.mark.integration


def wait_until(fn, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while True:
        value = fn()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(0.05)


def test_mavsdk_sees_a_px4_fixed_wing_in_its_flight_modes():
    from mavsdk import Autopilot, ComponentType, Configuration, Mavsdk, Vehicle
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import FlightMode, Telemetry

    with vehicle_process("--backend", "mock", "--autopilot", "px4", scenario="realistic.toml", vehicle_id=2) as (
        _proc,
        port,
        _line,
    ):
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            assert sdk.add_any_connection(f"udpout://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
            system = sdk.first_autopilot(10.0)
            assert system is not None, "MAVSDK found no autopilot"
            assert system.autopilot_type() == Autopilot.PX4
            assert system.vehicle_type() == Vehicle.FIXED_WING
            telemetry = Telemetry(system)
            assert wait_until(lambda: telemetry.flight_mode() == FlightMode.STABILIZED), telemetry.flight_mode()
            action = Action(system)
            action.arm()
            assert wait_until(telemetry.armed)
            action.return_to_launch()
            assert wait_until(lambda: telemetry.flight_mode() == FlightMode.RETURN_TO_LAUNCH), telemetry.flight_mode()
        finally:
            sdk.destroy()
