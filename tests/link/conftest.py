"""A simulated vehicle served in a thread on 127.0.0.1 (port 0) and a link to it.

The endpoint and link are the real thing (pymavlink codec, UDP sockets); only the process
boundary is missing here. Process-level tests live in tests/vehicles/test_cli_vehicle.py.

The physics backend is the ``backend`` fixture: "mock" unless a test parametrises it over
:data:`BACKENDS`, which adds the JSBSim c172x (marked ``slow``). Each backend has a
:class:`Profile`: its airspeed and how long (vehicle seconds) a commanded bank takes to settle.
The c172x settles slower than the ideal mock (roll at 20 deg/s, a turn-rate trim integral), so
it gets more simulated time on a faster clock, never looser tolerances on the physics.
"""

import importlib.util
import math
from dataclasses import dataclass

import pytest

from mission.link import EnuFrame, MavlinkVehicleLink
from vehicles.backend import InitialState
from vehicles.endpoint import VehicleEndpoint
from vehicles.registry import make_backend

ORIGIN = EnuFrame(47.397742, 8.545594, 488.0)
LEFT_DEG, RIGHT_DEG = 35.0, 12.0  # a damaged right aileron (config/jsbsim_realistic.toml, aircraft 3)


@dataclass(frozen=True)
class Profile:
    """How a backend is flown by these tests (vehicle seconds unless said otherwise)."""

    backend: str
    speed_mps: float  # true airspeed it starts and is held at
    time_scale: float  # vehicle seconds per wall second
    roll_in_s: float  # from a new bank command until the turn rate is steady
    measure_s: float  # how long a steady turn rate is measured
    bank_tol_rad: float  # held bank vs the command (the c172x trims its bank for the turn rate)
    level_rate_tol_radps: float  # |turn rate| wings level (FBWA)
    options: tuple = ()  # backend constructor options

    @property
    def kwargs(self) -> dict:
        return dict(self.options)


PROFILES = {
    "mock": Profile("mock", 20.0, 4.0, 1.0, 3.0, 1e-3, 1e-6, (("roll_rate_dps", 90.0),)),
    # c172x at 33 m/s TAS, 1.3x stall margin at 35 deg of bank; turn rate within 1% after ~10 s.
    "jsbsim": Profile("jsbsim", 33.0, 10.0, 14.0, 6.0, math.radians(3.0), 0.01),
}
_HAVE_JSBSIM = importlib.util.find_spec("jsbsim") is not None
BACKENDS = [
    "mock",
    pytest.param(
        "jsbsim", marks=[pytest.mark.slow, pytest.mark.skipif(not _HAVE_JSBSIM, reason="jsbsim not installed")]
    ),
]


def make_initial(east=0.0, north=0.0, up=100.0, yaw=0.0, wind_ne=(0.0, 0.0), speed_mps=None) -> InitialState:
    lat, lon, alt = ORIGIN.to_geodetic(east, north, up)
    return InitialState(
        float(lat),
        float(lon),
        float(alt),
        ORIGIN.alt_m,
        yaw,
        speed_mps or PROFILES["mock"].speed_mps,
        math.radians(LEFT_DEG),
        math.radians(RIGHT_DEG),
        wind_ne,
    )


def start_vehicle(system_id=7, urls=("udpin:127.0.0.1:0",), backend="mock", **kwargs) -> VehicleEndpoint:
    return make_vehicle(system_id, urls, backend, **kwargs).start()


def make_vehicle(system_id=7, urls=("udpin:127.0.0.1:0",), backend="mock", **kwargs) -> VehicleEndpoint:
    """A vehicle not yet served (``start()`` it, or serve it with others: ``serve_many``)."""
    profile = PROFILES[backend]
    initial = kwargs.pop("initial", None) or make_initial(speed_mps=profile.speed_mps)
    options = profile.kwargs
    if "roll_rate_dps" in kwargs:
        options["roll_rate_dps"] = kwargs.pop("roll_rate_dps")
    return VehicleEndpoint(
        make_backend(backend, initial, **options),
        system_id=system_id,
        urls=list(urls),
        home=(ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m),
        time_scale=kwargs.pop("time_scale", profile.time_scale),
        **kwargs,
    )


def port_of(endpoint: VehicleEndpoint, index: int = 0) -> int:
    return int(endpoint.addresses[index].rsplit(":", 1)[1])


def bank_limits_rad(endpoint: VehicleEndpoint) -> tuple[float, float]:
    """``(left, right)`` physical bank limits the backend applies now (both positive)."""
    b = endpoint.backend
    if hasattr(b, "bank_limits"):  # JSBSim
        return b.bank_limits.left_rad, b.bank_limits.right_rad
    return b.limits.bank_left_rad, b.limits.bank_right_rad


@pytest.fixture
def backend():
    return "mock"


@pytest.fixture
def profile(backend) -> Profile:
    return PROFILES[backend]


@pytest.fixture
def speed(profile) -> float:
    return profile.speed_mps


@pytest.fixture
def vehicle_factory(backend):
    started = []

    def factory(**kwargs):
        kwargs.setdefault("backend", backend)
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
def guided_link(link, speed):
    link.prepare_guided(speed, 100.0)
    return link
