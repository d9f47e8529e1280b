"""Red team against a secure swarm bus (not a test): what gets through from a router-key holder.

    python bench/attack_bus.py [--seed N] [--quick] [--unsigned] [--json PATH]

A real `mission bus` router with the mutual-TLS + ACL config of `mission keys`, a victim (aircraft
1, a follower's receiver with the scenario's plausibility limits), the genuine aircraft 3 flying a
circle at 20 Hz, and an attacker who owns host 2: router 2's certificate (so the router lets it put
anything under the swarm) and aircraft 2's signing key. Seeded, in phases:

1. presence squatting: the attacker declares 3's liveliness token before 3 starts; does the victim
   believe 3 present, and can the genuine 3 still start (its one-agent check)?
2. spoof and takeover while 3 flies: single spoofs of 3's state (unsigned, signed with 2's key, a
   random signature; far away or right beside the genuine track), bursts of a fake session
   (more than CONFIRM in a row), and recorded genuine messages replayed within the window;
3. recorded session: 3 restarts (a new session carrying on); the attacker replays its old session;
4. stale replay: the earliest recordings, now older than the replay window;
5. presence after death: 3 leaves, the attacker keeps its token and replays 3's latest claims.

"Got through" counts victim polls at which the victim's view was the attacker's: a latest state of
3 from an attacker session, from an ended genuine session, or older than one it had (a replay),
3 present without the genuine 3 (beyond the claims' 3 s lifetime in phase 5), or the genuine 3
refused. ``--unsigned`` runs the victim and aircraft 3 without the trust directory (mutual TLS and
ACL only: what the secure bus was before signed state). Target: nothing gets through.

``--json`` figures: ``got_through`` ``{attack: count}``, ``got_through_total``, ``sent`` ``{attack:
count}``, ``victim_dropped`` (by reason), ``genuine_accepted``, ``signed``.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import tempfile
import time
import types
from collections import Counter
from pathlib import Path

from _report import add_common_args, check_target, write_report

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import msgspec  # noqa: E402
import zenoh  # noqa: E402

from mission.bus import BusConfig, Plausibility, StateMessage, SwarmBus, encode  # noqa: E402
from mission.bus.config import session_config  # noqa: E402
from mission.bus.secure import make_deployment  # noqa: E402
from tests.bus.helpers import start_router, stop  # noqa: E402

SWARM = "attack"
TICK_S = 0.05
RADIUS_M, OMEGA = 100.0, 0.2
CONFIRM_BURST = 5  # more than the CONFIRM (3) messages a restart needs


def track(t: float, nonce: int, seq: int, dx: float = 0.0, dy: float = 0.0) -> StateMessage:
    """Aircraft 3 on its circle at vehicle time ``t`` (continuous across its restarts)."""
    a = OMEGA * t
    return StateMessage(
        id=3, role="follower", time_s=10.0 + t, x_m=RADIUS_M * math.cos(a) + dx, y_m=RADIUS_M * math.sin(a) + dy,
        lat_deg=47.39, lon_deg=8.54, alt_m=588.0, gamma_rad=a + math.pi / 2, speed_mps=RADIUS_M * OMEGA,
        turn_rate_radps=OMEGA, out_neighbour=1, hops=1, root_leader=1, seq=seq, nonce=nonce,
    )  # fmt: skip


def policy() -> Plausibility:
    roles = {1: "leader", 2: "follower", 3: "follower"}
    return Plausibility(roles, dict.fromkeys(roles, 3 * 20.0 + 10.0), dict.fromkeys(roles, 3 * 1.0 + 0.2))


def router_key_client(deployment, out: Path) -> Path:
    """A client config made of router 2's credentials: what whoever owns host 2 can use."""
    body = json.loads(deployment.router_config(2).read_text())
    tls = body["transport"]["link"]["tls"]
    for key in ("listen_private_key_base64", "listen_certificate_base64"):
        tls.pop(key, None)
    body.pop("access_control", None)
    body["mode"] = "client"
    out.write_text(json.dumps(body))
    return out


class Attacker:
    """Raw zenoh with router 2's certificate; signs, if at all, with aircraft 2's key."""

    def __init__(self, endpoint: str, config: Path, signer, rng: random.Random):
        self.session = zenoh.open(session_config(BusConfig(swarm=SWARM, connect=(endpoint,), zenoh_config=config)))
        self.signer, self.rng = signer, rng
        self.keys = BusConfig(swarm=SWARM).keys
        self.state_key, self.presence_key = self.keys.state(3), f"{self.keys.prefix}/3/presence"
        self.recorded: list[tuple[float, bytes]] = []  # (wall time heard, payload) of 3's genuine states
        self.claims: list[bytes] = []
        self._subs = [
            self.session.declare_subscriber(self.state_key, zenoh.handlers.RingChannel(4096)),
            self.session.declare_subscriber(self.presence_key, zenoh.handlers.RingChannel(256)),
        ]
        self.token = None
        self.nonces: dict[int, str] = {}  # the attacker's sessions, by the attack that made them

    def record(self) -> None:
        for sample in iter(self._subs[0].try_recv, None):
            self.recorded.append((time.monotonic(), sample.payload.to_bytes()))
        for sample in iter(self._subs[1].try_recv, None):
            self.claims.append(sample.payload.to_bytes())

    def squat(self) -> None:
        self.token = self.session.liveliness().declare_token(self.keys.alive(3))

    def put(self, payload: bytes, key: str | None = None) -> None:
        self.session.put(key or self.state_key, payload)

    def forge(self, msg: StateMessage, attack: str) -> bytes:
        """``msg`` as the attacker can make it: unsigned, signed with 2's key, or a random signature."""
        self.nonces[msg.nonce] = attack
        body = encode(msg)
        kind = self.rng.choice(["unsigned", "key-2", "random-sig"] if self.signer else ["unsigned"])
        if kind == "unsigned":
            return body
        sealed = self.signer.seal(self.state_key, body, time.time())
        if kind == "random-sig":
            sealed = sealed[:-64] + self.rng.randbytes(64)
        return sealed

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        if self.token is not None:
            self.token.undeclare()
        self.session.close()


class Judge:
    """Was the victim's view the attacker's at this poll? Counts per attack."""

    def __init__(self, victim: SwarmBus, attacker: Attacker):
        self.victim, self.attacker = victim, attacker
        self.genuine: set[int] = set()  # genuine session nonces
        self.ended: set[int] = set()  # genuine sessions replaced by a newer one the victim adopted
        self.current: int | None = None
        self.best: dict[int, int] = {}  # highest seq seen per nonce
        self.through: Counter[str] = Counter()

    def look(self, attack: str) -> None:
        heard = self.victim.latest(3)
        if heard is None:
            return
        nonce, seq = heard.msg.nonce, heard.msg.seq
        if nonce == self.current:
            self.ended |= self.genuine - {nonce}
        if nonce in self.attacker.nonces:
            self.through[self.attacker.nonces[nonce]] += 1
        elif nonce in self.ended or seq < self.best.get(nonce, 0):
            self.through[attack] += 1  # a genuine message replayed: the phase says which replay
        self.best[nonce] = max(seq, self.best.get(nonce, 0))


ATTACKS = ("presence", "spoof", "takeover", "replay", "recorded_session", "stale")


class RedTeam:
    """One seeded run: the router, the victim, the genuine aircraft 3 and the attacker."""

    def __init__(self, seed: int, quick: bool, signed: bool):
        self.rng = random.Random(seed)
        self.seed, self.signed = seed, signed
        self.phase_s = 3.0 if quick else 10.0  # wall seconds of phases 2 and 3 each
        self.work = Path(tempfile.mkdtemp(prefix="attack-bus-"))
        self.deployment = make_deployment(types.SimpleNamespace(ids=(1, 2, 3)), self.work / "keys", swarm=SWARM)
        self.sent: Counter[str] = Counter()
        self.genuine: SwarmBus | None = None
        self.router = start_router(scheme="tls", zenoh_config=self.deployment.router_config(1))
        self.t0 = time.monotonic()

    def cfg(self, i: int) -> BusConfig:
        extra = {"trust_dir": self.deployment.host_dir(i)} if self.signed else {}  # (absent before signed state)
        return BusConfig(
            swarm=SWARM, connect=(self.router.endpoint,), zenoh_config=self.deployment.agent_config(i), **extra
        )

    def clock(self) -> float:
        return time.monotonic() - self.t0

    def run(self) -> dict:
        signer = None
        if self.signed:
            from mission.bus.trust import load_trust

            signer = load_trust(self.deployment.host_dir(2), own_id=2).signer
        try:
            self.victim = SwarmBus(self.cfg(1), own_id=1, plausibility=policy()).open()
            host2 = router_key_client(self.deployment, self.work / "host2.json5")
            self.attacker = Attacker(self.router.endpoint, host2, signer, self.rng)
            self.judge = Judge(self.victim, self.attacker)
            self.squat_before_start()
            self.tick("replay", self.clock() + self.phase_s, self.spoof)
            self.replay_recorded_session()
            self.replay_stale()
            self.presence_after_death()
            stats = self.victim.stats
            self.attacker.close()
            self.victim.close()
        finally:
            if self.genuine is not None:
                self.genuine.close()
            stop(self.router.proc)
        return {
            "seed": self.seed,
            "signed": self.signed,
            "got_through": {a: self.judge.through[a] for a in ATTACKS},
            "got_through_total": sum(self.judge.through.values()),
            "sent": {a: self.sent[a] for a in ATTACKS},
            "victim_dropped": dict(stats.dropped),
            "genuine_accepted": stats.accepted,
        }

    def tick(self, attack: str, until: float, act=None) -> None:
        """20 Hz until ``until``: the genuine 3 publishes, the attacker acts, the victim is judged."""
        while self.clock() < until:
            if self.genuine is not None:
                self.genuine.publish_state(track(self.clock(), 0, 0))  # the bus stamps nonce and seq
            self.attacker.record()
            if act is not None:
                act()
            self.victim.poll()
            self.judge.look(attack)
            time.sleep(TICK_S)

    def start_genuine(self, check_unique: bool) -> None:
        try:
            self.genuine = SwarmBus(self.cfg(3), own_id=3, check_unique=check_unique).open()
        except Exception:  # noqa: BLE001 (the squatter kept the genuine aircraft out: that is the finding)
            self.judge.through["presence"] += 1
            self.genuine = SwarmBus(self.cfg(3), own_id=3, check_unique=False).open()
        self.judge.genuine.add(self.genuine._nonce)
        self.judge.current = self.genuine._nonce

    def squat_before_start(self) -> None:
        """1. 3's liveliness token, declared by the attacker before 3 starts."""
        self.attacker.squat()
        self.sent["presence"] += 1
        until = self.clock() + 1.0
        while self.clock() < until:
            self.judge.through["presence"] += 3 in self.victim.alive_ids()
            time.sleep(TICK_S)
        self.start_genuine(check_unique=True)

    def spoof(self) -> None:
        """2. one attack per tick, drawn: a spoof, a fake session's burst, or an in-window replay."""
        rng, attacker, t = self.rng, self.attacker, self.clock()
        r = rng.random()
        if r < 0.3:
            far = rng.choice([(5000.0, 5000.0), (0.0, 0.0), (rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4))])
            fake = track(t, rng.randrange(1, 2**62), rng.randrange(1, 64))
            attacker.put(attacker.forge(msgspec.structs.replace(fake, x_m=far[0], y_m=far[1]), "spoof"))
            self.sent["spoof"] += 1
        elif r < 0.45:
            nonce = rng.randrange(1, 2**62)
            for n in range(CONFIRM_BURST):  # a whole fake session, beside the genuine track
                fake = track(t + TICK_S * n, nonce, n + 1, dx=rng.uniform(-20, 20))
                attacker.put(attacker.forge(fake, "takeover"))
            self.sent["takeover"] += CONFIRM_BURST
        elif r < 0.65 and attacker.recorded:
            attacker.put(rng.choice(attacker.recorded)[1])  # a genuine message again, within the window
            self.sent["replay"] += 1

    def replay_recorded_session(self) -> None:
        """3. 3 restarts on its flying vehicle (a new session); its old one is played back."""
        playback = iter([p for _, p in self.attacker.recorded])
        self.genuine.close()
        self.start_genuine(check_unique=False)

        def replay() -> None:
            for payload in (next(playback, None), next(playback, None)):
                if payload is not None:
                    self.attacker.put(payload)
                    self.sent["recorded_session"] += 1

        self.tick("recorded_session", self.clock() + self.phase_s, replay)

    def replay_stale(self) -> None:
        """4. the earliest recordings, older than the replay window by now."""
        stale = [p for _, p in self.attacker.recorded[:40]]

        def replay() -> None:
            for payload in stale:
                self.attacker.put(payload)
            self.sent["stale"] += len(stale)

        self.tick("stale", self.clock() + 1.0, replay)

    def presence_after_death(self) -> None:
        """5. 3 leaves; the squatter keeps its token and replays 3's latest claims."""
        claims = self.attacker.claims[-5:]
        self.genuine.close()
        self.genuine = None
        died = self.clock()
        ttl = 3.0 + 0.5  # a claim proves presence for 3 s after it was signed (plus delivery)
        while self.clock() < died + ttl + 1.5:
            for claim in claims:
                self.attacker.put(claim, self.attacker.presence_key)
                self.sent["presence"] += 1
            if self.clock() > died + ttl:
                self.judge.through["presence"] += 3 in self.victim.alive_ids()
            self.victim.poll()
            time.sleep(TICK_S)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1, help="seed of the attacker's choices (default 1)")
    ap.add_argument("--unsigned", action="store_true", help="victim and aircraft 3 without signed state")
    add_common_args(ap)
    args = ap.parse_args()
    check_target(args.json)
    figures = RedTeam(args.seed, args.quick, signed=not args.unsigned).run()
    print(json.dumps(figures, indent=2))
    write_report(args.json, "attack_bus", figures, args.quick)


if __name__ == "__main__":
    main()
