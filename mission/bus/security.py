"""Secure by default: how secure a bus configuration is, and refusing an open one unless asked.

A bus is *secure* for a router when its zenoh config turns on mutual TLS and the access-control
list (what ``mission keys`` writes); for an aircraft or a monitor session when its zenoh config
turns on mutual TLS and it has the swarm's trust directory (``--bus-keys``, by default the
directory of ``--zenoh-config`` when it holds ``signers.pem``), so every state is signed and
verified end to end. Anything less is refused by ``mission bus``, ``mission start`` and
``mission monitor`` unless they are given ``--insecure``; then they warn on every start.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from mission.bus.trust import SIGNERS_FILE
from mission.errors import BusError

HOW_TO = "make the keys and configs with `mission keys` (docs/reference/bus.md#security)"


@dataclass(frozen=True)
class BusSecurity:
    """What a configuration gives: ``mtls`` (mutual TLS), ``acl`` (access control on, default
    deny; a router's concern), ``trust_dir`` (end-to-end signing material), and what is missing."""

    mtls: bool
    acl: bool
    trust_dir: Path | None

    def secure(self, router: bool) -> bool:
        return self.mtls and (self.acl if router else self.trust_dir is not None)

    def missing(self, router: bool) -> list[str]:
        out = [] if self.mtls else ["no mutual TLS"]
        if router and not self.acl:
            out.append("no access-control list (default deny)")
        if not router and self.trust_dir is None:
            out.append(f"no signed state (no --bus-keys, no {SIGNERS_FILE} beside --zenoh-config)")
        return out

    def describe(self, router: bool = False) -> str:
        if self.secure(router):
            return "secure: mutual TLS + " + ("access control" if router else f"signed state ({self.trust_dir})")
        return f"OPEN ({', '.join(self.missing(router))})"


def inspect(zenoh_config: Path | None, bus_keys: Path | None = None) -> BusSecurity:
    """The security of a zenoh config file (None: none at all) and a trust directory."""
    mtls = acl = False
    if zenoh_config is not None:
        from mission.bus.config import load_config_file

        conf = load_config_file(zenoh_config)
        tls = json.loads(conf.get_json("transport/link/tls"))
        # (zenoh hides the *_base64 keys from get_json; without a CA it refuses mTLS at open anyway)
        mtls = tls.get("enable_mtls") is True
        control = json.loads(conf.get_json("access_control"))
        acl = bool(control.get("enabled")) and control.get("default_permission") == "deny"
    trust_dir = bus_keys
    if trust_dir is None and zenoh_config is not None and (Path(zenoh_config).parent / SIGNERS_FILE).is_file():
        trust_dir = Path(zenoh_config).parent
    if trust_dir is not None and not (Path(trust_dir) / SIGNERS_FILE).is_file():
        raise BusError(f"--bus-keys {trust_dir}: no {SIGNERS_FILE} there; {HOW_TO}")
    return BusSecurity(mtls, acl, None if trust_dir is None else Path(trust_dir))


def require(security: BusSecurity, insecure: bool, who: str, router: bool, warn) -> None:
    """Refuse (BusError) a bus that is not secure unless ``insecure``; then ``warn`` one line."""
    if security.secure(router):
        return
    missing = ", ".join(security.missing(router))
    if not insecure:
        raise BusError(f"refusing an open swarm bus: {missing}; {HOW_TO}, or pass --insecure to run open anyway")
    warn(
        f"{who}: WARNING: insecure swarm bus (--insecure: {missing}): anyone who can reach it can "
        "speak for any aircraft"
    )
