"""Every command line `mission swarm` gives a child parses with that child's real parser, and each
value it sets comes back as given: a flag renamed, retyped or removed in a CLI fails here, not
in a running swarm."""

from pathlib import Path

import pytest

from mission.cli import build_parser
from mission.linkemu.__main__ import build_parser as linkemu_parser
from mission.swarm.commands import (
    AgentPlace,
    ChildCommand,
    agent_command,
    monitor_command,
    relay_command,
    router_command,
    to_argv,
    vehicle_command,
)
from mission.swarm.options import SwarmOptions, formation_timeout, stale_timeout, vehicle_rt_priority
from tests.conftest import CONFIG

SCENARIO = CONFIG / "case1.toml"
KEY = Path("/tmp/run/signing.key")


def parse(command: ChildCommand):
    """``command``'s argv through the parser of the module it runs (``python -m MODULE``)."""
    if command.module == "mission.linkemu":
        return linkemu_parser().parse_args(command.argv())
    prefix = "mission.cli."
    assert command.module.startswith(prefix), command.module
    name = command.module.removeprefix(prefix)
    return build_parser(only=name).parse_args([name, *command.argv()])


def assert_round_trip(command: ChildCommand):
    ns = parse(command)
    for dest, value in command.options.items():
        assert hasattr(ns, dest), f"{command.module} has no option with destination {dest!r}"
        if value is None or value is False:
            continue  # left out: the CLI's default
        got = getattr(ns, dest)
        expected = list(value) if isinstance(value, tuple) else value
        assert got == expected and type(got) is type(expected), (command.module, dest, got, expected)
    return ns


def options(**kw) -> SwarmOptions:
    base = dict(scenario_path=SCENARIO, time_scale=2.5, log_dir=Path("/tmp/run"), roll_rate_dps=1000.0)
    return SwarmOptions(**{**base, **kw})


def test_router_command_round_trips():
    command = router_command(Path("/tmp/run/zenoh/router-1.json5"), ["tcp/127.0.0.1:7501"], ["tcp/127.0.0.2:7502"])
    ns = assert_round_trip(command)
    assert ns.peer_router == ["tcp/127.0.0.2:7502"]


@pytest.mark.parametrize("rt", [None, 20])
@pytest.mark.parametrize("ids", [[1], [1, 2, 3]])
def test_vehicle_command_round_trips(ids, rt):
    opts = options(rt_priority=rt, vehicles_per_process=len(ids))
    ns = assert_round_trip(vehicle_command(opts, ids, "127.0.0.1", KEY))
    assert ns.id == ids and ns.hold_until_armed and ns.signing_key == KEY
    assert ns.rt_priority == (None if rt is None else vehicle_rt_priority(rt))


def test_a_jsbsim_vehicle_gets_no_mock_roll_rate_and_an_unsigned_one_no_key():
    ns = assert_round_trip(vehicle_command(options(backend="jsbsim"), [4], "127.0.0.4", None))
    assert ns.backend == "jsbsim" and ns.signing_key is None
    assert (
        ns.roll_rate == build_parser(only="vehicle").parse_args(["vehicle", "--scenario", "s", "--id", "1"]).roll_rate
    )


@pytest.mark.parametrize("rt", [None, 20])
def test_agent_command_round_trips_with_extra_words_after(rt):
    opts = options(rt_priority=rt, extra_agent_args={3: ["--hold-timeout", "4.5"]})
    place = AgentPlace(3, "udpout:127.0.0.1:40123", "tcp/127.0.0.1:7447", Path("/tmp/run/zenoh/agent-3.json5"), "sw1")
    command = agent_command(opts, place, formation_timeout(opts), stale_timeout(opts), KEY)
    ns = assert_round_trip(command)
    assert ns.hold_timeout == 4.5 and ns.skip_preflight and ns.wait_for_swarm > 0
    assert ns.stale_timeout == stale_timeout(opts) and ns.formation_timeout == formation_timeout(opts)


def test_monitor_command_round_trips():
    ns = assert_round_trip(monitor_command("tcp/127.0.0.1:7447", "sw1", 0, SCENARIO, Path("/tmp/run/client.json5")))
    assert ns.port == 0 and ns.bus == ["tcp/127.0.0.1:7447"]
    assert_round_trip(monitor_command("tcp/127.0.0.1:7447", "sw1", 8080, SCENARIO, None))


def test_relay_command_round_trips():
    routes = [{"pair": [1, 2], "proto": "tcp", "listen": "127.0.0.1", "target": ["127.0.0.2", 7502]}]
    ns = assert_round_trip(relay_command("loss=5%,delay=20ms", 2.0, 1234, routes))
    assert ns.seed == 1234


def test_to_argv_spells_the_flag_from_the_destination():
    assert to_argv({"time_scale": 1234567.0, "id": [1, 2], "hold_until_armed": True, "no": False, "x": None}) == [
        "--time-scale",
        "1234567.0",
        "--id",
        "1",
        "--id",
        "2",
        "--hold-until-armed",
    ]
