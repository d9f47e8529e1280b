"""The agent against a vehicle with ArduPlane's parameters only (the `strict` profile, as a real
ArduPlane): what exists is read in one PARAM_REQUEST_LIST, with no wait per parameter it lacks;
its one symmetric ROLL_LIMIT_DEG is used, and the agent keeps the scenario's asymmetric limits
itself; the DO_REPOSITION hold target is set in GUIDED."""

import math
import time

import pytest

from mission.agent.vehicle_limits import steering_limits

from .conftest import LEFT_DEG, ORIGIN, RIGHT_DEG, port_of

pytestmark = pytest.mark.integration  # real sockets, wall-clock waits


@pytest.fixture
def strict_link(vehicle_factory, link_factory):
    vehicle = vehicle_factory(profile="strict")
    link = link_factory(f"udpout:127.0.0.1:{port_of(vehicle)}")
    link.connect(5.0)
    return vehicle, link


def test_one_parameter_list_tells_what_exists_and_nothing_waits_for_missing_names(strict_link):
    vehicle, link = strict_link
    sent = []
    real = link.send

    def counting(msg):
        sent.append(msg.get_type())
        real(msg)

    link.send = counting
    t0 = time.monotonic()
    limits = link.bank_limits_deg()
    owner = link.steering_owner()
    elapsed = time.monotonic() - t0
    assert limits == ((LEFT_DEG, LEFT_DEG), "ROLL_LIMIT_DEG")  # its larger physical limit, both ways
    assert owner is None  # a real ArduPlane has no CN_STEER_OWNER: known from the list
    assert elapsed < 1.0, elapsed  # no 1 s wait per name a vehicle lacks
    assert sent.count("PARAM_REQUEST_LIST") == 1 and "PARAM_REQUEST_READ" not in sent, sent
    assert not any(name.startswith("CN_") for name in vehicle.params.order)


def test_the_agent_keeps_the_asymmetric_limits_itself_on_a_symmetric_roll_limit(strict_link):
    _vehicle, link = strict_link
    (vehicle_left, vehicle_right), _names = link.bank_limits_deg()
    limits = steering_limits(7, (LEFT_DEG, RIGHT_DEG), (vehicle_left, vehicle_right), 20.0, "ROLL_LIMIT_DEG")
    assert limits.bank_deg == pytest.approx((LEFT_DEG, RIGHT_DEG))  # the scenario's damaged right side stays


def test_a_lost_parameter_value_is_asked_for_again_by_index(strict_link, monkeypatch):
    vehicle, link = strict_link
    from vehicles.endpoint import messages

    real = messages.HANDLERS["PARAM_REQUEST_LIST"]

    def lossy(v, lk, msg, peer):  # the vehicle's answer loses every fifth PARAM_VALUE
        for i, name in enumerate(v.params.order):
            if i % 5 != 2:
                lk.channel.send(v.params.value_message(name))

    monkeypatch.setitem(messages.HANDLERS, "PARAM_REQUEST_LIST", lossy)
    values = link.list_params(timeout_s=5.0)
    assert set(values) == set(vehicle.params.order)
    monkeypatch.setitem(messages.HANDLERS, "PARAM_REQUEST_LIST", real)


def test_reposition_sets_the_guided_target_with_the_agents_orbit(strict_link, speed):
    vehicle, link = strict_link
    link.prepare_guided(speed, 100.0)
    link.reposition(0.0, 0.0, 120.0, 300.0, True)
    lat, lon, alt, radius, ccw = vehicle.guided_target
    east, north, _ = ORIGIN.to_enu(lat, lon, alt)
    assert math.hypot(east, north) < 0.05 and alt == pytest.approx(ORIGIN.alt_m + 120.0)
    assert (radius, ccw) == (300.0, True)
    assert vehicle.counters["commands_refused"] == 0 and vehicle.mode_name == "GUIDED"
