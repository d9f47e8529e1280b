"""An authenticated swarm bus: a CA, certificates and zenoh configs (mutual TLS + access control).

Who is who (certificate common names; all signed by one swarm CA made here):

- ``aircraft-<id>``: the agent of aircraft ``id``, a zenoh client of its host's router.
- ``router-<id>``: the router on aircraft ``id``'s host. It listens with this certificate (SAN:
  the address it is reached at, plus localhost) and presents the same one when it connects to
  the other routers.
- ``monitor``: any read-only observer (``mission monitor``, a ground station).

What each may do (every router carries the same access-control list; default deny):

- aircraft ``id``: put / delete and declare a liveliness token only under
  ``circumnav/<swarm>/<id>/**``; subscribe (states, liveliness, liveliness queries) to
  ``circumnav/<swarm>/**``; nothing else. Its router drops anything else it sends (silently:
  zenoh's ACL does not tell the sender).
- ``monitor``: subscribe only.
- ``router-*``: anything under ``circumnav/<swarm>/**``. Router-to-router links carry every
  aircraft's traffic, and not only their own aircraft's: with ``--one-router``, or when a link
  between two routers is down and zenoh routes around it through a third, a router forwards
  states it did not get from its own client. zenoh's ACL judges the link a message arrives on,
  not who made it, so a router rule narrower than the swarm would break that forwarding. Each
  router enforces the per-aircraft rules on its own clients at ingress; what stops a router-key
  holder from speaking for an aircraft is the end-to-end signature (:mod:`mission.bus.signing`):
  a router has no aircraft signing key, and receivers drop what is not signed by the aircraft.

Every config is self-contained (certificates and key inline, base64, zenoh's ``*_base64`` keys),
so deploying a host is copying one file. Configs carry TLS and ACL only (plus the mode);
endpoints come from flags (``mission bus --listen``, ``mission start --bus``), layered on top as
:mod:`mission.bus.config` describes.
"""

from __future__ import annotations

import base64
import datetime
import ipaddress
import json
import secrets
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from mission.bus import trust
from mission.bus.files import write_private
from mission.bus.keys import KeySpace, check_aircraft_id
from mission.errors import BusError

CA_NAME = "circumnav swarm CA"
MONITOR_NAME = "monitor"
VALID_DAYS = 365
TLS = "transport/link/tls"


def aircraft_name(aircraft_id: int) -> str:
    return f"aircraft-{aircraft_id}"


def router_name(aircraft_id: int) -> str:
    return f"router-{aircraft_id}"


# -- certificates -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Credential:
    """A PEM certificate and its PEM private key."""

    cert_pem: bytes
    key_pem: bytes


def _key() -> ec.EllipticCurvePrivateKey:
    return ec.generate_private_key(ec.SECP256R1())


def _key_pem(key) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )


def _name(common_name: str) -> x509.Name:
    return x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "circumnav"),
            x509.NameAttribute(NameOID.COMMON_NAME, common_name),
        ]
    )


def make_ca(days: int = VALID_DAYS) -> tuple[Credential, ec.EllipticCurvePrivateKey, x509.Certificate]:
    key = _key()
    now = datetime.datetime.now(datetime.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(CA_NAME))
        .issuer_name(_name(CA_NAME))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(False, False, False, False, False, True, True, False, False), critical=True
        )  # key_cert_sign, crl_sign
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    return Credential(cert.public_bytes(serialization.Encoding.PEM), _key_pem(key)), key, cert


def _san(addresses: Iterable[str]) -> x509.SubjectAlternativeName:
    names: list[x509.GeneralName] = []
    for addr in dict.fromkeys(addresses):  # ordered, unique
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(addr)))
        except ValueError:
            names.append(x509.DNSName(addr))
    return x509.SubjectAlternativeName(names)


def issue(
    ca_key, ca_cert: x509.Certificate, common_name: str, addresses: Iterable[str] = (), days: int = VALID_DAYS
) -> Credential:
    """A leaf certificate for ``common_name``, usable as TLS server and client, with SANs for
    ``addresses`` (IP SAN for an IP literal, DNS SAN otherwise) — a router is verified by the
    address it is reached at."""
    key = _key()
    now = datetime.datetime.now(datetime.UTC)
    builder = (
        x509.CertificateBuilder()
        .subject_name(_name(common_name))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False
        )
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
    )
    # rustls refuses a leaf without any SAN; clients (no listener) get their common name as DNS SAN.
    builder = builder.add_extension(_san(list(addresses) or [common_name]), critical=False)
    cert = builder.sign(ca_key, hashes.SHA256())
    return Credential(cert.public_bytes(serialization.Encoding.PEM), _key_pem(key))


# -- access control -----------------------------------------------------------------------------

SUBSCRIBE = ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query"]
# What a router sends to a client: the samples, liveliness tokens, query replies, and the
# subscriptions of others (a zenoh publisher sends only when it knows of a matching subscriber).
DELIVER = ["put", "delete", "liveliness_token", "reply", "declare_subscriber", "declare_liveliness_subscriber"]
EVERYTHING = [
    "put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
    "liveliness_token", "liveliness_query", "declare_liveliness_subscriber",
]  # fmt: skip


def access_control(keys: KeySpace, ids: Iterable[int]) -> dict:
    """The ``access_control`` block every router carries (default deny)."""
    swarm = f"{keys.prefix}/**"
    rules = [
        {"id": "subscribe", "messages": SUBSCRIBE, "flows": ["ingress"], "permission": "allow", "key_exprs": [swarm]},
        {"id": "deliver", "messages": DELIVER, "flows": ["egress"], "permission": "allow", "key_exprs": [swarm]},
        {"id": "routers", "messages": EVERYTHING, "flows": ["ingress", "egress"], "permission": "allow", "key_exprs": [swarm]},
    ]  # fmt: skip
    subjects = [
        {"id": "routers", "cert_common_names": [router_name(i) for i in ids]},
        {"id": "monitors", "cert_common_names": [MONITOR_NAME]},
    ]
    policies = [
        {"rules": ["routers"], "subjects": ["routers"]},
        {"rules": ["subscribe", "deliver"], "subjects": ["monitors"]},
    ]
    for i in ids:
        own = f"{keys.prefix}/{i}/**"
        rules.append(
            {
                "id": f"own-{i}",
                "messages": ["put", "delete", "liveliness_token"],
                "flows": ["ingress"],
                "permission": "allow",
                "key_exprs": [own],
            }
        )
        subjects.append({"id": aircraft_name(i), "cert_common_names": [aircraft_name(i)]})
        policies.append({"rules": [f"own-{i}", "subscribe", "deliver"], "subjects": [aircraft_name(i)]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies}


# -- zenoh configs ------------------------------------------------------------------------------


def _b64(pem: bytes) -> str:
    return base64.b64encode(pem).decode("ascii")


def _tls(ca_pem: bytes, listen: Credential | None, connect: Credential) -> dict:
    tls = {
        "root_ca_certificate_base64": _b64(ca_pem),
        "enable_mtls": True,
        "verify_name_on_connect": True,
        "connect_private_key_base64": _b64(connect.key_pem),
        "connect_certificate_base64": _b64(connect.cert_pem),
    }
    if listen is not None:
        tls["listen_private_key_base64"] = _b64(listen.key_pem)
        tls["listen_certificate_base64"] = _b64(listen.cert_pem)
    return {"transport": {"link": {"tls": tls}}}


def router_config_dict(ca_pem: bytes, router: Credential, acl: dict) -> dict:
    return {"mode": "router", **_tls(ca_pem, router, router), "access_control": acl}


def client_config_dict(ca_pem: bytes, client: Credential) -> dict:
    return {"mode": "client", **_tls(ca_pem, None, client)}


def _write_json(path: Path, obj: dict) -> Path:
    return write_private(path, (json.dumps(obj, indent=2) + "\n").encode())


# -- the deployment -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Deployment:
    """The files of one swarm's authenticated bus, under ``out_dir``:

    - ``ca.pem`` (public: every host), ``ca.key`` (keep offline: only to issue more certificates;
      not written at all with ``keep_ca_key=False``), ``signers.pem`` (every aircraft's
      state-signing certificate, public);
    - ``aircraft-<id>/``: ``router.json5``, ``agent.json5``, ``mavlink-signing.key`` and the trust
      files of :mod:`mission.bus.trust` (``ca.pem``, ``signers.pem``, ``state-signing.key``);
    - ``monitor/``: ``monitor.json5``, ``ca.pem``, ``signers.pem``.
    """

    out_dir: Path
    swarm: str
    ids: tuple[int, ...]
    host_addr: Mapping[int, str]

    @property
    def ca_path(self) -> Path:
        return self.out_dir / "ca.pem"

    def host_dir(self, aircraft_id: int) -> Path:
        return self.out_dir / aircraft_name(self._known(aircraft_id))

    def router_config(self, aircraft_id: int) -> Path:
        return self.host_dir(aircraft_id) / "router.json5"

    def agent_config(self, aircraft_id: int) -> Path:
        return self.host_dir(aircraft_id) / "agent.json5"

    def signing_passphrase_file(self, aircraft_id: int) -> Path:
        return self.host_dir(aircraft_id) / "mavlink-signing.key"

    def monitor_config(self) -> Path:
        return self.monitor_dir / "monitor.json5"

    @property
    def monitor_dir(self) -> Path:
        return self.out_dir / "monitor"

    def files(self) -> list[Path]:
        """Every file :func:`make_deployment` writes (``ca.key`` included)."""
        trust_files = (trust.CA_FILE, trust.SIGNERS_FILE)
        out = [self.out_dir / n for n in ("ca.pem", "ca.key", trust.SIGNERS_FILE)]
        for i in self.ids:
            host = self.host_dir(i)
            out += [self.router_config(i), self.agent_config(i), self.signing_passphrase_file(i)]
            out += [host / n for n in (*trust_files, trust.OWN_KEY_FILE)]
        return [*out, self.monitor_config(), *(self.monitor_dir / n for n in trust_files)]

    def _known(self, aircraft_id: int) -> int:
        if aircraft_id not in self.ids:
            raise BusError(f"aircraft {aircraft_id} is not in this deployment (ids {list(self.ids)})")
        return aircraft_id


def make_deployment(
    scenario,
    out_dir: Path,
    host_addr: Mapping[int, str] | None = None,
    swarm: str = "default",
    days: int = VALID_DAYS,
    keep_ca_key: bool = True,
) -> Deployment:
    """Make the CA, the certificates and the zenoh configs of ``scenario``'s swarm in ``out_dir``.

    ``host_addr``: the address (IP or DNS name) each aircraft's router is reached at; it goes in
    the router certificate's SAN, with ``localhost`` and ``127.0.0.1`` (its own agent connects
    locally). Missing ids get only the local names. ``scenario`` is anything with ``.ids``.
    ``keep_ca_key``: write ``ca.key`` (``mission keys``: to issue more later); False keeps it in
    memory only (``mission swarm``: no CA key left in a log directory). Every file is created
    afresh (BusError if one exists), private ones with mode 0600.
    """
    ids = tuple(int(i) for i in scenario.ids)
    for i in ids:
        check_aircraft_id(i)
    host_addr = dict(host_addr or {})
    unknown = sorted(set(host_addr) - set(ids))
    if unknown:
        raise BusError(f"--host for aircraft {unknown}: not in the scenario (ids {list(ids)})")
    keys = KeySpace(swarm)
    out_dir = Path(out_dir).resolve()
    deployment = Deployment(out_dir, swarm, ids, host_addr)
    taken = [p for p in deployment.files() if p.exists() or p.is_symlink()]
    if taken:  # refused before anything is written: never a half-replaced deployment
        raise BusError(f"{taken[0]}: already exists; refusing to overwrite a key file ({len(taken)} in {out_dir})")
    out_dir.mkdir(mode=0o700, parents=True, exist_ok=True)
    ca, ca_key, ca_cert = make_ca(days)
    write_private(out_dir / "ca.pem", ca.cert_pem)
    if keep_ca_key:
        write_private(out_dir / "ca.key", ca.key_pem)
    signing = {i: trust.issue_signer(ca_key, ca_cert, i, days) for i in ids}
    signers_pem = b"".join(cert for _, cert in signing.values())
    write_private(out_dir / trust.SIGNERS_FILE, signers_pem)
    acl = access_control(keys, ids)
    for i in ids:
        trust.write_trust_dir(deployment.host_dir(i), ca.cert_pem, signers_pem, signing[i][0])
        addresses = [a for a in (host_addr.get(i), "localhost", "127.0.0.1") if a]
        router = issue(ca_key, ca_cert, router_name(i), addresses, days)
        agent = issue(ca_key, ca_cert, aircraft_name(i), (), days)
        _write_json(deployment.router_config(i), router_config_dict(ca.cert_pem, router, acl))
        _write_json(deployment.agent_config(i), client_config_dict(ca.cert_pem, agent))
        write_private(deployment.signing_passphrase_file(i), (secrets.token_hex(32) + "\n").encode())
    trust.write_trust_dir(deployment.monitor_dir, ca.cert_pem, signers_pem, None)
    monitor = issue(ca_key, ca_cert, MONITOR_NAME, (), days)
    _write_json(deployment.monitor_config(), client_config_dict(ca.cert_pem, monitor))
    return deployment


def parse_hosts(items: Iterable[str]) -> dict[int, str]:
    """``["2=10.0.0.2", ...]`` (``--host ID=ADDR``) as ``{2: "10.0.0.2"}``; BusError on a bad item."""
    hosts: dict[int, str] = {}
    for item in items:
        ident, sep, addr = item.partition("=")
        if not sep or not ident.strip().isdigit() or not addr.strip():
            raise BusError(f"--host {item!r}: expected ID=ADDRESS, e.g. 2=10.0.0.2")
        hosts[check_aircraft_id(int(ident), "--host aircraft id")] = addr.strip()
    return hosts
