"""A mock vehicle served in a thread on 127.0.0.1 (port 0) and a link to it.

The endpoint and link are the real thing (pymavlink codec, UDP sockets); only the process
boundary is missing here. Process-level tests live in tests/vehicles/test_cli_vehicle.py.
"""

import math

import pytest

from mission.link import EnuFrame, MavlinkVehicleLink
from vehicles.backend import InitialState
from vehicles.endpoint import VehicleEndpoint
from vehicles.mock import MockBackend

ORIGIN = EnuFrame(47.397742, 8.545594, 488.0)
SPEED = 20.0
LEFT_DEG, RIGHT_DEG = 35.0, 12.0
TIME_SCALE = 4.0


def make_initial(east=0.0, north=0.0, up=100.0, yaw=0.0, wind_ne=(0.0, 0.0)) -> InitialState:
    lat, lon, alt = ORIGIN.to_geodetic(east, north, up)
    return InitialState(float(lat), float(lon), float(alt), ORIGIN.alt_m, yaw, SPEED,
                        math.radians(LEFT_DEG), math.radians(RIGHT_DEG), wind_ne)


def start_vehicle(system_id=7, urls=("udpin:127.0.0.1:0",), time_scale=TIME_SCALE, **kwargs) -> VehicleEndpoint:
    initial = kwargs.pop("initial", None) or make_initial()
    backend = MockBackend(initial, roll_rate_dps=kwargs.pop("roll_rate_dps", 90.0))
    endpoint = VehicleEndpoint(backend, system_id=system_id, urls=list(urls),
                               home=(ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m), time_scale=time_scale, **kwargs)
    return endpoint.start()


def port_of(endpoint: VehicleEndpoint, index: int = 0) -> int:
    return int(endpoint.addresses[index].rsplit(":", 1)[1])


@pytest.fixture
def vehicle_factory():
    started = []

    def factory(**kwargs):
        endpoint = start_vehicle(**kwargs)
        started.append(endpoint)
        return endpoint

    yield factory
    for endpoint in started:
        endpoint.stop()


@pytest.fixture
def link_factory():
    opened = []

    def factory(url, system_id=7, **kwargs):
        link = MavlinkVehicleLink(url, system_id, ORIGIN, **kwargs)
        opened.append(link)
        return link

    yield factory
    for link in opened:
        link.close()


@pytest.fixture
def vehicle(vehicle_factory):
    return vehicle_factory()


@pytest.fixture
def link(vehicle, link_factory):
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(timeout_s=5.0)
    return link


@pytest.fixture
def guided_link(link):
    link.prepare_guided(SPEED, 100.0)
    return link
