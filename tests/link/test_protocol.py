"""``MavlinkVehicleLink`` has every member of the ``VehicleLink`` protocol, with its signature,
so a ``create_autospec(VehicleLink)`` stand-in (tests/agent/test_runner.py) accepts exactly the
calls the real link does (mypy holds the types to it too: mission/link/mavlink_link.py)."""

import inspect
from unittest.mock import create_autospec

import pytest

from mission.link import MavlinkVehicleLink, VehicleLink

MEMBERS = sorted(
    name
    for name, value in vars(VehicleLink).items()
    if not name.startswith("_") and (callable(value) or isinstance(value, property))
)


def test_the_protocol_names_what_the_start_up_uses():
    # mission.agent.startup calls these four beside the control loop's methods.
    assert {"prepare_guided", "bank_limits_deg", "steering_owner", "counters"} <= set(MEMBERS)


@pytest.mark.parametrize("name", MEMBERS)
def test_the_mavlink_link_has_each_member_with_the_protocols_signature(name):
    wanted, real = vars(VehicleLink)[name], inspect.getattr_static(MavlinkVehicleLink, name)
    assert isinstance(real, property) == isinstance(wanted, property), name
    if isinstance(wanted, property):
        return
    want = inspect.signature(wanted).parameters
    have = inspect.signature(real).parameters
    for param in want.values():  # the real one may take more, never less or differently
        assert param.name in have, f"{name}: no parameter {param.name}"
        got = have[param.name]
        assert (got.kind, got.default) == (param.kind, param.default), f"{name}({param.name})"
    extra = [p for p in have.values() if p.name not in want]
    assert all(p.default is not inspect.Parameter.empty for p in extra), f"{name}: extra required {extra}"


def test_an_autospec_of_the_protocol_takes_the_start_up_calls_and_refuses_others():
    link = create_autospec(VehicleLink, instance=True)
    link.prepare_guided(20.0, 100.0, stream_rates_hz={33: 10.0}, before_arm=lambda: None)
    link.bank_limits_deg(1.0)
    link.steering_owner()
    with pytest.raises(TypeError):
        link.steering_owner(1.0, "extra")
    with pytest.raises(AttributeError):
        link.request_message  # noqa: B018  # the MAVLink link's own, not the protocol's
