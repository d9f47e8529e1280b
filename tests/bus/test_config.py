import json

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
