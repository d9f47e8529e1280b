"""The authenticated bus: certificates, ACL, and a real `mission bus` router enforcing them."""

from __future__ import annotations

import ipaddress
import json
import subprocess
import sys
import types

import pytest
import zenoh
from cryptography import x509
from cryptography.x509.oid import NameOID

from mission.bus import BusConfig, SwarmBus, encode
from mission.bus.config import session_config
from mission.bus.keys import KeySpace
from mission.bus.secure import access_control, make_deployment, parse_hosts
from mission.errors import BusError
from tests.bus.helpers import REPO, follower, leader, start_router, stop
from tests.waiting import wait_for

SWARM = "hbussec"


def _cert(config_path, which: str) -> x509.Certificate:
    import base64

    tls = json.loads(config_path.read_text())["transport"]["link"]["tls"]
    return x509.load_pem_x509_certificate(base64.b64decode(tls[which]))


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    scenario = types.SimpleNamespace(ids=(1, 2, 3))
    return make_deployment(scenario, tmp_path_factory.mktemp("keys"), {2: "127.0.0.2"}, swarm=SWARM)


# -- files ---------------------------------------------------------------------------------------


def test_certificates_name_and_address(deployment):
    router = _cert(deployment.router_config(2), "listen_certificate_base64")
    assert router.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == "router-2"
    san = router.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert ipaddress.ip_address("127.0.0.2") in san.get_values_for_type(x509.IPAddress)
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    agent = _cert(deployment.agent_config(3), "connect_certificate_base64")
    assert agent.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == "aircraft-3"
    ca = x509.load_pem_x509_certificate(deployment.ca_path.read_bytes())
    agent.verify_directly_issued_by(ca)
    router.verify_directly_issued_by(ca)
    assert deployment.monitor_config().stat().st_mode & 0o077 == 0  # holds a private key


def test_acl_gives_each_aircraft_only_its_own_keys():
    acl = access_control(KeySpace("s"), [1, 2])
    rules = {r["id"]: r for r in acl["rules"]}
    assert acl["default_permission"] == "deny"
    assert rules["own-2"]["key_exprs"] == ["circumnav/s/2/**"]
    assert set(rules["own-2"]["messages"]) == {"put", "delete", "liveliness_token"}
    policy = {p["subjects"][0]: p["rules"] for p in acl["policies"]}
    assert policy["aircraft-2"] == ["own-2", "subscribe", "deliver"]
    assert policy["monitors"] == ["subscribe", "deliver"]  # no put rule at all
    assert all("put" not in rules[r]["messages"] or r != "subscribe" for r in rules)


def test_parse_hosts():
    assert parse_hosts(["2=10.0.0.2", "3=uav3.local"]) == {2: "10.0.0.2", 3: "uav3.local"}
    for bad in ["2", "x=1.2.3.4", "2=", "0=1.2.3.4"]:
        with pytest.raises(BusError):
            parse_hosts([bad])


def test_deployment_refuses_unknown_ids(deployment, tmp_path):
    with pytest.raises(BusError, match="not in the scenario"):
        make_deployment(types.SimpleNamespace(ids=(1, 2)), tmp_path, {7: "10.0.0.7"})
    with pytest.raises(BusError, match="not in this deployment"):
        deployment.agent_config(9)


@pytest.mark.integration
def test_cli_keys_makes_a_deployment_once(tmp_path):
    out = tmp_path / "keys"
    cmd = [sys.executable, "-m", "mission.cli.keys", str(REPO / "mission/scenario/builtin.toml"), "--out", str(out)]
    first = subprocess.run([*cmd, "--host", "2=127.0.0.2"], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert first.returncode == 0, first.stderr
    assert (out / "aircraft-2" / "router.json5").is_file() and (out / "monitor" / "monitor.json5").is_file()
    session_config(BusConfig(zenoh_config=out / "aircraft-2" / "agent.json5"))  # zenoh accepts it
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=120)
    assert again.returncode == 2 and "already holds a CA" in again.stderr and "Traceback" not in again.stderr


# -- a secure router -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def secure_router(deployment):
    r = start_router(scheme="tls", zenoh_config=deployment.router_config(1))
    try:
        yield r
    finally:
        stop(r.proc)


def _bus(deployment, endpoint, config, own_id=None, **kw) -> SwarmBus:
    return SwarmBus(BusConfig(swarm=SWARM, connect=(endpoint,), zenoh_config=config), own_id, **kw).open()


def _raw(endpoint, config) -> zenoh.Session:
    return zenoh.open(session_config(BusConfig(swarm=SWARM, connect=(endpoint,), zenoh_config=config)))


@pytest.mark.integration
def test_no_certificate_cannot_connect(secure_router, deployment, tmp_path):
    with pytest.raises(BusError, match="cannot join"):
        SwarmBus(BusConfig(swarm=SWARM, connect=(secure_router.endpoint,))).open()  # no TLS config at all
    other = make_deployment(types.SimpleNamespace(ids=(1, 2, 3)), tmp_path, swarm=SWARM)  # another CA
    with pytest.raises(BusError, match="cannot join"):
        _bus(deployment, secure_router.endpoint, other.agent_config(2), check_unique=False)
    plain = secure_router.endpoint.replace("tls/", "tcp/")
    with pytest.raises(BusError, match="cannot join"):
        SwarmBus(BusConfig(swarm=SWARM, connect=(plain,), zenoh_config=deployment.agent_config(2))).open()


@pytest.mark.integration
def test_aircraft_2_cannot_publish_as_3_and_a_monitor_cannot_publish(secure_router, deployment):
    ks = KeySpace(SWARM)
    listener = _bus(deployment, secure_router.endpoint, deployment.agent_config(3), own_id=3)
    observer = _bus(deployment, secure_router.endpoint, deployment.monitor_config())
    rogue = _raw(secure_router.endpoint, deployment.agent_config(2))
    monitor = _raw(secure_router.endpoint, deployment.monitor_config())
    try:
        token = rogue.liveliness().declare_token(ks.alive(1))  # presence as 1: denied too
        own_token = rogue.liveliness().declare_token(ks.alive(2))
        assert observer.wait_until(lambda b: 2 in b.alive_ids(), 10.0)
        for seq in range(1, 4):
            rogue.put(ks.state(3), encode(follower(3, out=1, seq=seq)))  # 2's credentials, 3's key
            monitor.put(ks.state(1), encode(leader(1, seq=seq)))  # a monitor publishing
        # A marker after the refused puts, on the same link: once it arrives, anything sent before
        # it on that link has been delivered or dropped.
        rogue.put(ks.state(2), encode(follower(2, out=1, seq=1)))
        for bus in (listener, observer):
            assert bus.wait_until(lambda b: b.latest(2) is not None, 10.0)
            assert bus.latest(3) is None and bus.latest(1) is None
            assert bus.stats.received == 1  # nothing was dropped by the receiver: never delivered
        assert observer.alive_ids() == {2, 3}  # not 1: only 2 and the genuine 3
        token.undeclare()
        own_token.undeclare()
        # The genuine owner of key 3 is delivered.
        listener.publish_state(follower(3, out=1))
        assert observer.wait_until(lambda b: b.latest(3) is not None, 10.0), observer.stats
    finally:
        for s in (rogue, monitor):
            s.close()
        listener.close()
        observer.close()


@pytest.mark.integration
def test_routers_mesh_over_mtls(deployment):
    """Two routers (router certificates) meshed: aircraft 2 on its router reaches 3 on the other."""
    r1 = start_router(scheme="tls", zenoh_config=deployment.router_config(1))
    peer = None
    try:
        peer = _mesh_router(deployment, r1.endpoint)
        a3 = _bus(deployment, r1.endpoint, deployment.agent_config(3), own_id=3)
        a2 = _bus(deployment, peer.endpoint, deployment.agent_config(2), own_id=2)
        try:
            assert a3.wait_until(lambda b: 2 in b.alive_ids(), 15.0)
            wait_for(
                lambda: (a2.publish_state(follower(2, out=1)), a3.poll(), a3.latest(2))[-1] is not None,
                15.0,
                "aircraft 3 hearing aircraft 2 across the meshed routers",
            )
        finally:
            a2.close()
            a3.close()
    finally:
        if peer is not None:
            stop(peer.proc)
        stop(r1.proc)


def _mesh_router(deployment, connect_to: str):
    """Router 2 listening on 127.0.0.2 (its certificate's address), connected to ``connect_to``."""
    from tests.bus.helpers import Router, free_port, python_cmd, read_line, spawn

    for _ in range(5):
        endpoint = f"tls/127.0.0.2:{free_port()}"
        conf = deployment.out_dir / "router-2-mesh.json5"
        body = json.loads(deployment.router_config(2).read_text())
        body["connect"] = {"endpoints": [connect_to]}
        conf.write_text(json.dumps(body))
        proc = spawn(python_cmd("mission.cli.bus", "--listen", endpoint, "--zenoh-config", str(conf)))
        banner = read_line(proc.stdout, 20.0)
        if banner and "listening on" in banner:
            return Router(proc, endpoint, banner)
        stop(proc)
    raise RuntimeError("router 2 did not start")
