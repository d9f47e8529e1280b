import json
import os

import pytest

from mission.bus import DEFAULT_ENDPOINT, BusConfig, router_config, session_config
from mission.errors import BusError


def get(conf, key):
    return json.loads(conf.get_json(key))


def write(tmp_path, text):
    path = tmp_path / "zenoh.json5"
    path.write_text(text)
    return path


def test_defaults_are_client_behind_local_router_without_multicast():
    conf = session_config(BusConfig())

    assert get(conf, "mode") == "client"
    assert get(conf, "connect/endpoints") == [DEFAULT_ENDPOINT]
    assert get(conf, "scouting/multicast/enabled") is False


def test_explicit_endpoints_replace_the_default():
    conf = session_config(BusConfig(connect=("tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447")))

    assert get(conf, "connect/endpoints") == ["tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447"]


def test_file_settings_are_kept_where_no_flag_overrides_them(tmp_path):
    path = write(
        tmp_path,
        """{ // json5, as zenoh reads it
          mode: "peer",
          connect: { endpoints: ["tls/router.example:7447"] },
          scouting: { multicast: { enabled: true } },
          transport: { link: { tx: { lease: 1000 } } },
        }""",
    )

    conf = session_config(BusConfig(zenoh_config=path))

    assert get(conf, "mode") == "peer"
    assert get(conf, "connect/endpoints") == ["tls/router.example:7447"]
    assert get(conf, "scouting/multicast/enabled") is True
    assert get(conf, "transport/link/tx/lease") == 1000


def test_flags_override_the_file(tmp_path):
    path = write(tmp_path, '{mode: "peer", connect: {endpoints: ["tcp/10.0.0.9:1"]}}')

    conf = session_config(BusConfig(zenoh_config=path, mode="client", connect=("tcp/127.0.0.1:9",)))

    assert get(conf, "mode") == "client"
    assert get(conf, "connect/endpoints") == ["tcp/127.0.0.1:9"]


def test_security_settings_pass_through_untouched(tmp_path):
    path = write(
        tmp_path,
        """{ transport: { auth: { usrpwd: { user: "uav3", password: "secret" } } },
             access_control: { enabled: true, default_permission: "deny" } }""",
    )

    conf = session_config(BusConfig(zenoh_config=path))

    assert get(conf, "transport/auth/usrpwd/user") == "uav3"
    assert get(conf, "access_control/enabled") is True


@pytest.mark.parametrize(
    ("text", "match"),
    [("{mode: ", "zenoh.json5"), ("{modex: 1}", "unknown field `modex`"), ('{mode: "router"}', "not a session mode")],
)
def test_bad_files_raise_bus_error_naming_the_file(tmp_path, text, match):
    with pytest.raises(BusError, match=match):
        session_config(BusConfig(zenoh_config=write(tmp_path, text)))


def test_missing_file_and_bad_endpoint_raise_bus_error(tmp_path):
    with pytest.raises(BusError, match="no such file"):
        session_config(BusConfig(zenoh_config=tmp_path / "absent.json5"))
    with pytest.raises(BusError, match="Endpoints must be of the form"):
        session_config(BusConfig(connect=("localhost:7447",)))


def test_router_defaults_and_overrides(tmp_path):
    assert get(router_config(), "mode") == "router"
    assert get(router_config(), "listen/endpoints") == [DEFAULT_ENDPOINT]
    assert get(router_config(("tcp/0.0.0.0:9000",)), "listen/endpoints") == ["tcp/0.0.0.0:9000"]
    from_file = router_config(zenoh_config=write(tmp_path, '{listen: {endpoints: ["tcp/127.0.0.1:9001"]}}'))
    assert get(from_file, "listen/endpoints") == ["tcp/127.0.0.1:9001"]


def test_router_refuses_a_client_config(tmp_path):
    with pytest.raises(BusError, match="is a router"):
        router_config(zenoh_config=write(tmp_path, '{mode: "client"}'))


@pytest.mark.parametrize("kwargs", [{"swarm": "a/b"}, {"mode": "router"}, {"state_ring": 0}])
def test_bad_bus_config_is_refused(kwargs):
    with pytest.raises(BusError):
        BusConfig(**kwargs)


def test_one_runtime_thread_is_the_default_and_the_users_zenoh_runtime_wins(monkeypatch):
    from mission.bus.config import ONE_RUNTIME_THREAD, ZENOH_RUNTIME_ENV, use_one_runtime_thread

    monkeypatch.delenv(ZENOH_RUNTIME_ENV, raising=False)
    assert use_one_runtime_thread() == ONE_RUNTIME_THREAD == os.environ[ZENOH_RUNTIME_ENV]
    monkeypatch.setenv(ZENOH_RUNTIME_ENV, "  ")  # empty: zenoh would refuse it, so it counts as unset
    assert use_one_runtime_thread() == ONE_RUNTIME_THREAD
    monkeypatch.setenv(ZENOH_RUNTIME_ENV, "(rx: (worker_threads: 2))")
    assert use_one_runtime_thread() == "(rx: (worker_threads: 2))"


@pytest.mark.integration
def test_a_zenoh_process_on_one_runtime_thread_opens_a_session_and_has_no_other_zenoh_workers(router):
    endpoint = router.endpoint
    # In a child (zenoh reads the variable once per process): the setting is valid RON and zenoh
    # runs every runtime on the "app" workers.
    import ast
    import subprocess
    import sys

    code = (
        "import os, zenoh\n"
        "from mission.bus.config import use_one_runtime_thread\n"
        "use_one_runtime_thread()\n"
        "conf = zenoh.Config()\n"
        "conf.insert_json5('mode', '\"client\"')\n"
        f"conf.insert_json5('connect/endpoints', '[\"{endpoint}\"]')\n"
        "s = zenoh.open(conf)\n"
        "s.put('circumnav/test/x', b'1')\n"
        "names = {open(f'/proc/self/task/{t}/comm').read().strip() for t in os.listdir('/proc/self/task')}\n"
        "s.close()\n"
        "print(sorted(n.split('-')[0] for n in names if '-' in n))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "ZENOH_RUNTIME"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    assert set(ast.literal_eval(out.stdout)) == {"app"}, out.stdout
