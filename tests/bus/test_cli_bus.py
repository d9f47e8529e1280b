"""`mission bus` as a process: readiness line, clean stop by signal, one-line errors."""

import signal

import pytest

from mission.bus import BusConfig, SwarmBus
from tests.bus.helpers import free_port, python_cmd, spawn, start_router, stop

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_router_serves_clients_then_stops_cleanly_on_signal(sig):
    router = start_router()
    try:
        with SwarmBus(BusConfig(swarm="cli", connect=(router.endpoint,)), own_id=1) as bus:
            assert bus.wait_until(lambda b: 1 in b.alive_ids(), 5.0)
    finally:
        code = stop(router.proc, sig)
    assert code == 0


def test_port_in_use_is_one_clear_error_line(router):
    proc = spawn(python_cmd("mission.cli.bus", "--listen", router.endpoint, "--insecure"))
    _out, err = proc.communicate(timeout=30)

    assert proc.returncode == 2
    warning, error = err.strip().splitlines()  # --insecure is said, then the one error line
    assert warning.startswith("mission bus: WARNING: insecure swarm bus (--insecure: no mutual TLS")
    assert "Address already in use" in error and error.startswith("mission bus: error:")


def test_an_open_router_is_refused_without_insecure(tmp_path):
    proc = spawn(python_cmd("mission.cli.bus", "--listen", f"tcp/127.0.0.1:{free_port()}"))
    _out, err = proc.communicate(timeout=30)

    assert proc.returncode == 2
    assert err.strip() == (
        "mission bus: error: refusing an open swarm bus: no mutual TLS, no access-control list "
        "(default deny); make the keys and configs with `mission keys` (docs/reference/bus.md#security), or pass "
        "--insecure to run open anyway"
    )


def test_bad_config_file_is_one_clear_error_line(tmp_path):
    bad = tmp_path / "bad.json5"
    bad.write_text('{mode: "client"}')
    proc = spawn(python_cmd("mission.cli.bus", "--zenoh-config", str(bad)))
    _out, err = proc.communicate(timeout=30)

    assert proc.returncode == 2
    assert err.strip() == f"mission bus: error: zenoh config file {bad}: mode 'client', but `mission bus` is a router"


def test_bus_is_registered_as_a_mission_subcommand():
    import mission.cli

    assert "bus" in mission.cli.SUBCOMMANDS


@pytest.mark.parametrize("command", ["start", "monitor"])
def test_start_and_monitor_refuse_an_open_bus_before_anything_else(command):
    args = ["--scenario", "mission/scenario/builtin.toml"] + (["--id", "1"] if command == "start" else ["--port", "0"])
    proc = spawn(python_cmd(f"mission.cli.{command}", *args, "--bus", "tcp/127.0.0.1:1"))
    out, err = proc.communicate(timeout=60)

    assert proc.returncode == 2 and out == ""
    assert err.strip().splitlines() == [
        f"mission {command}: error: refusing an open swarm bus: no mutual TLS, no signed state (no --bus-keys, no "
        "signers.pem beside --zenoh-config); make the keys and configs with `mission keys` "
        "(docs/reference/bus.md#security), or pass --insecure to run open anyway"
    ]


def test_what_makes_a_bus_secure(tmp_path):
    import types

    from mission.bus.secure import make_deployment
    from mission.bus.security import inspect
    from mission.errors import BusError

    d = make_deployment(types.SimpleNamespace(ids=(1, 2)), tmp_path / "keys", swarm="s")
    assert inspect(d.router_config(1)).secure(router=True)
    agent = inspect(d.agent_config(2))  # the trust files beside it
    assert agent.secure(router=False) and agent.trust_dir == d.host_dir(2)
    assert not inspect(d.agent_config(2)).acl  # (an agent's config has no ACL: its router's has)
    assert inspect(None).missing(router=False)[0] == "no mutual TLS"
    with pytest.raises(BusError, match="no signers.pem there"):
        inspect(d.agent_config(2), tmp_path)
