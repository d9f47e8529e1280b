"""The swarm's bus topology: one zenoh router per aircraft host, routers meshed, each agent a
client of its own host's router (docs/guides/hosts-and-faults.md). This module only *plans*: addresses, ports, which
router connects to which, the link emulator's routes, and the zenoh config files.

Transport between routers: TCP (``tcp/``), through the link emulator when there is one. What
was measured with eclipse-zenoh 1.10 before choosing (probes of 2 and 5 routers on loopback):
- ``udp/`` links do work router to router, and best-effort publications do travel on them;
- UDP alone: zenoh has no retransmission there, and it also sends declarations (key-expression
  mappings, subscriptions, liveliness tokens) over it; at 30% loss 0 of 20 tokens arrived and
  samples came out under the wrong key: the bus broke for good;
- TCP + UDP per pair (``transport/unicast/max_links: 2``): best-effort states go over UDP as
  wanted, but liveliness tokens went missing in 3 of 5 runs (a race while the two links come
  up: one router never saw another aircraft's presence), even with no loss at all.
So the routers speak TCP and a lossy link means to them what it means to any TCP user: a lost
segment is retransmitted, i.e. it arrives late and holds back what follows (the emulator delays
it by the retransmission timeout). States still go best-effort (``qos/publication``) so that a
congested router drops stale states instead of blocking the publisher.
Gossip is off so that routers only ever use the links given here (never bypass the emulator).

Lease: ``transport/link/tx/lease`` decides how fast a frozen agent's presence ends and how fast
a partition is noticed: 1000 ms (presence gone ~0.8 s after a freeze, docs/reference/bus.md; zenoh's default
is 10 s). It is wall time and is *not* shortened at higher time scales: with 250 ms, links
between routers on this loaded 2-core machine were closed and reopened every few seconds (a
starved process looks dead), and tokens declared meanwhile went missing. At K > 1 the agents'
stale timeout (vehicle seconds) is what drops a frozen neighbour first.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from mission.bus.files import write_private
from mission.hosts import Host
from mission.linkemu import Route
from mission.linkemu.relay import free_port

LEASE_MS = 1000
KEEP_ALIVES_PER_LEASE = 4
NETNS_TCP_PORT = 7447  # a namespace has its own port space: the well-known zenoh port is free
RETRY = {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}


def lease_ms(time_scale: float) -> int:
    """The zenoh lease (wall ms) for a run at ``time_scale``: the same at every scale (see above)."""
    return LEASE_MS


def _merge(base: dict, extra: dict) -> dict:
    """``base`` with ``extra``'s keys added (nested dicts merged; ``extra`` wins on leaves)."""
    out = dict(base)
    for key, value in extra.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


@dataclass
class RouterPlan:
    host: Host
    tcp_port: int
    peers: list[str] = field(default_factory=list)  # endpoints this router connects to
    scheme: str = "tcp"  # "tls" on a secured bus (the link emulator relays its bytes as they are)

    @property
    def client_endpoint(self) -> str:
        return f"{self.scheme}/{self.host.address}:{self.tcp_port}"

    @property
    def listen(self) -> list[str]:
        return [self.client_endpoint]


@dataclass
class MeshPlan:
    routers: dict[int, RouterPlan]
    routes: list[Route]  # link emulator routes (empty: routers connect directly)
    lease_ms: int
    swarm: str
    secure: bool = False

    # -- layout ---------------------------------------------------------------------------------

    @classmethod
    def build(
        cls, hosts, ids, swarm: str, time_scale: float, relay: bool, secure: bool = False, shared: bool = False
    ) -> MeshPlan:
        """``shared``: one router for all the aircraft (``mission swarm --one-router``, all on this
        host): each agent's messages then cross one router instead of two, and no
        router-to-router links exist (N routers meshed is N(N-1)/2 links)."""
        routers = {}
        scheme = "tls" if secure else "tcp"
        if shared:
            h = hosts[ids[0]]
            one = RouterPlan(h, free_port(h.address), scheme=scheme)
            return cls(dict.fromkeys(ids, one), [], lease_ms(time_scale), swarm, secure)
        for i in ids:
            h = hosts[i]
            routers[i] = RouterPlan(h, NETNS_TCP_PORT if h.netns is not None else free_port(h.address), scheme=scheme)
        routes = []
        for k, a in enumerate(ids):
            for b in ids[k + 1 :]:
                target = routers[b]
                if relay:
                    routes.append(Route((a, b), "tcp", hosts.ground_address, (target.host.address, target.tcp_port)))
                else:
                    routers[a].peers.append(target.client_endpoint)
        return cls(routers, routes, lease_ms(time_scale), swarm, secure)

    def connect_through_relay(self, ports: list[int], ground: str) -> None:
        """Point each pair's connecting router at the relay ports (route order of :attr:`routes`)."""
        for route, port in zip(self.routes, ports, strict=True):
            scheme = self.routers[route.pair[0]].scheme
            self.routers[route.pair[0]].peers.append(f"{scheme}/{ground}:{port}")

    @property
    def router_ids(self) -> list[int]:
        """The aircraft whose host runs a router: each router once, by the first aircraft it serves."""
        seen, out = set(), []
        for i, r in self.routers.items():
            if id(r) not in seen:
                seen.add(id(r))
                out.append(i)
        return out

    # -- zenoh configs --------------------------------------------------------------------------

    def _common(self) -> dict:
        return {
            "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
            "transport": {"link": {"tx": {"lease": self.lease_ms, "keep_alive": KEEP_ALIVES_PER_LEASE}}},
            "connect": {"retry": RETRY},
        }

    def router_config(self, i: int) -> dict:
        return self._common()

    def client_config(self) -> dict:
        conf = self._common()
        # States are latest-value data: best effort (dropped, never queued behind, when congested).
        conf["qos"] = {
            "publication": [
                {"key_exprs": [f"circumnav/{self.swarm}/*/state"], "config": {"reliability": "best_effort"}}
            ]
        }
        return conf

    def write_configs(self, out_dir: Path, deployment=None, ground: str = "127.0.0.1"):
        """router-<id>.json5 per router, agent-<id>.json5 per agent and observer.json5, each our
        settings layered on ``deployment``'s (mission.bus.secure: mTLS + ACL) when given.
        Returns (routers, agents, observer) paths."""
        out_dir.mkdir(parents=True, exist_ok=True)

        def write(name: str, base: dict, ours: dict) -> Path:
            # May hold a private key: 0600, never through a symlink, replaced atomically.
            return write_private(out_dir / name, json.dumps(_merge(base, ours), indent=2).encode(), replace=True)

        def load(path) -> dict:
            return {} if path is None else json.loads(Path(path).read_text())

        routers, agents = {}, {}
        for i in self.routers:
            agents[i] = write(f"agent-{i}.json5", load(deployment and deployment.agent_config(i)), self.client_config())
        for i in self.router_ids:
            ours = self.router_config(i)
            if deployment is not None and self.routes and ground not in ("127.0.0.1", "localhost"):
                # Routers reach each other at the emulator's address, which no router certificate
                # names; the peer is still authenticated (its certificate must chain to the swarm
                # CA and its name is an ACL subject), only the host-name check is off.
                ours = _merge(ours, {"transport": {"link": {"tls": {"verify_name_on_connect": False}}}})
            routers[i] = write(f"router-{i}.json5", load(deployment and deployment.router_config(i)), ours)
        observer = write("observer.json5", load(deployment and deployment.monitor_config()), self.client_config())
        return routers, agents, observer
